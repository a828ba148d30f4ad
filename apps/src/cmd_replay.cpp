// ahrs replay LOG -o EST.csv: a log through calibration and filter, as fast as possible.
#include <spdlog/spdlog.h>

#include "ahrs/core/time.hpp"
#include "commands.hpp"
#include "json_out.hpp"
#include "runner.hpp"

namespace ahrs::app {

namespace {
void register_replay(CLI::App& app) {
  struct Opts {
    std::string log, out, config, calibration, filter, frame;
    bool no_mag = false, json = false, extended = false;
    RawOptions raw;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd =
      app.add_subcommand("replay", "Run a recorded log through the filter, as fast as possible");
  cmd->add_option("log", o->log, "input log (project CSV, BROAD CSV, or headerless raw CSV)")
      ->required();
  cmd->add_option("-o,--output", o->out, "estimate CSV: t,w,x,y,z for every input row");
  cmd->add_option("--config", o->config, "configuration YAML (defaults: `ahrs config --defaults`)");
  cmd->add_option("--calibration", o->calibration, "calibration YAML (overrides the config)");
  cmd->add_option("--filter", o->filter, "filter name (overrides fusion.filter)");
  cmd->add_flag("--no-mag", o->no_mag, "6D: ignore the magnetometer");
  cmd->add_option("--frame", o->frame, "output earth frame: enu or ned (overrides output.frame)")
      ->check(CLI::IsMember({"enu", "ned"}));
  cmd->add_flag("--extended", o->extended, "also write bias, uncertainty and flags columns");
  cmd->add_flag("--json", o->json, "print the result as one JSON object on stdout");
  o->raw.add_to(*cmd);
  cmd->callback([o] {
    AppConfig cfg = load_app_config(o->config);
    if (!o->filter.empty()) cfg.fusion.filter = o->filter;
    if (o->no_mag) cfg.fusion.use_mag = false;
    if (!o->frame.empty()) cfg.output.frame = o->frame;
    if (!o->calibration.empty()) cfg.calibration.file = o->calibration;
    const auto cal = load_calibration_or_identity(cfg.calibration.file);
    auto filter = fusion::make_filter(cfg.fusion);
    auto log = drivers::open_log(o->log, o->raw.to_read_options());
    std::unique_ptr<drivers::EstimateCsvWriter> writer;
    if (!o->out.empty()) writer = std::make_unique<drivers::EstimateCsvWriter>(o->out, o->extended);
    const TimeNs t0 = monotonic_now_ns();
    const ReplayStats st =
        replay_log(*log, cal, *filter, writer.get(), parse_earth_frame(cfg.output.frame));
    const double wall_s = seconds_from_ns(monotonic_now_ns() - t0);
    spdlog::info("{}: {} samples in {:.3f} s ({:.2f} M samples/s), {} skipped, {} bad lines",
                 o->log, st.samples, wall_s, st.samples / wall_s * 1e-6, st.skipped,
                 st.bad_records);
    if (st.rmse_movement.count() > 0) {
      spdlog::info(
          "BROAD RMSE over the movement phase: total {:.3f} deg, heading {:.3f} deg, "
          "inclination {:.3f} deg",
          st.rmse_movement.total_deg(), st.rmse_movement.heading_deg(),
          st.rmse_movement.inclination_deg());
    } else if (st.rmse_all.count() > 0) {
      spdlog::info(
          "RMSE against truth: total {:.3f} deg, heading {:.3f} deg, inclination {:.3f} deg",
          st.rmse_all.total_deg(), st.rmse_all.heading_deg(), st.rmse_all.inclination_deg());
    }
    if (o->json) {
      Json j{{"log", o->log},
             {"filter", std::string(filter->name())},
             {"mode", cfg.fusion.use_mag ? "9D" : "6D"},
             {"samples", st.samples},
             {"skipped", st.skipped},
             {"bad_lines", st.bad_records},
             {"wall_s", wall_s}};
      if (st.rmse_movement.count() > 0) j["rmse_movement"] = rmse_json(st.rmse_movement);
      if (st.rmse_all.count() > 0) j["rmse_all"] = rmse_json(st.rmse_all);
      print_json(j);
    }
  });
}

}  // namespace

AHRS_REGISTER_COMMAND(20, register_replay);

}  // namespace ahrs::app
