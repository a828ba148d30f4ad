// ahrs run: live attitude from a source (simulated IMU by default, or a replayed log), paced
// in real time, printing the attitude a few times a second and, with ground truth, the error.
#include <cmath>
#include <numbers>
#include <thread>

#include <spdlog/spdlog.h>

#include "ahrs/drivers/sim_imu.hpp"
#include "commands.hpp"
#include "json_out.hpp"
#include "runner.hpp"

namespace ahrs::app {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// A source of samples: the simulated IMU or a log.
class Source {
 public:
  explicit Source(const AppConfig& cfg, const RawOptions& raw) {
    if (cfg.run.driver == "sim") {
      sim_ = std::make_unique<drivers::SimImu>(cfg.sim);
    } else {
      if (cfg.run.log.empty()) throw Error("run.driver is 'replay' but run.log is empty (--log)");
      log_ = drivers::open_log(cfg.run.log, raw.to_read_options());
    }
  }
  bool next(ImuSample& s) { return sim_ ? sim_->next(s) : log_->next(s); }

 private:
  std::unique_ptr<drivers::SimImu> sim_;
  std::unique_ptr<drivers::LogReader> log_;
};

}  // namespace

namespace {
void register_run(CLI::App& app) {
  struct Opts {
    std::string config, driver, log, speed, calibration, filter;
    double duration_s = -1.0;
    bool no_mag = false, json = false;
    RawOptions raw;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand(
      "run", "Run the AHRS live (default: the embedded simulated IMU for run.duration_s)");
  cmd->add_option("--config", o->config, "configuration YAML (defaults: `ahrs config --defaults`)");
  cmd->add_option("--driver", o->driver, "sample source (overrides run.driver)")
      ->check(CLI::IsMember({"sim", "replay"}));
  cmd->add_option("--log", o->log, "log file for --driver replay (overrides run.log)");
  cmd->add_option("--speed", o->speed, "pace: 1 live, N times faster, max as fast as possible");
  cmd->add_option("--duration", o->duration_s,
                  "stop after this much sensor time [s], 0 = at the end")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--calibration", o->calibration, "calibration YAML (overrides calibration.file)");
  cmd->add_option("--filter", o->filter, "filter name (overrides fusion.filter)");
  cmd->add_flag("--no-mag", o->no_mag, "6D: ignore the magnetometer");
  cmd->add_flag("--json", o->json, "print a summary JSON object on stdout at the end");
  o->raw.add_to(*cmd);
  cmd->callback([o] {
    AppConfig cfg = load_app_config(o->config);
    if (!o->driver.empty()) cfg.run.driver = o->driver;
    if (!o->log.empty()) cfg.run.log = o->log;
    if (!o->log.empty() && o->driver.empty()) cfg.run.driver = "replay";
    if (!o->speed.empty()) {
      if (o->speed == "max") {
        cfg.run.speed = 0.0;
      } else {
        try {
          cfg.run.speed = std::stod(o->speed);
        } catch (const std::exception&) {
          throw Error("--speed: expected a number or 'max', got '" + o->speed + "'");
        }
        if (!(cfg.run.speed > 0.0)) throw Error("--speed: must be positive or 'max'");
      }
    }
    if (o->duration_s >= 0.0) cfg.run.duration_s = o->duration_s;
    if (!o->calibration.empty()) cfg.calibration.file = o->calibration;
    if (!o->filter.empty()) cfg.fusion.filter = o->filter;
    if (o->no_mag) cfg.fusion.use_mag = false;

    const auto cal = load_calibration_or_identity(cfg.calibration.file);
    auto filter = fusion::make_filter(cfg.fusion);
    Source source(cfg, o->raw);
    const EarthFrame frame = parse_earth_frame(cfg.output.frame);
    spdlog::info("ahrs run: driver {}, filter {} ({}), speed {}, output {}", cfg.run.driver,
                 filter->name(), cfg.fusion.use_mag ? "9D" : "6D",
                 cfg.run.speed == 0.0 ? std::string("max") : fmt::format("{}x", cfg.run.speed),
                 cfg.output.frame);

    ImuSample s;
    AttitudeRmse rmse;
    std::uint64_t n = 0;
    TimeNs t_first = 0, next_print_ns = 0;
    const TimeNs print_every_ns =
        cfg.run.print_rate_hz > 0 ? ns_from_seconds(1.0 / cfg.run.print_rate_hz) : 0;
    const TimeNs wall0 = monotonic_now_ns();
    while (source.next(s)) {
      if (n == 0) t_first = next_print_ns = s.t_ns;
      const TimeNs t_rel = s.t_ns - t_first;
      if (cfg.run.duration_s > 0.0 && seconds_from_ns(t_rel) > cfg.run.duration_s) break;
      if (cfg.run.speed > 0.0) {
        const TimeNs due = wall0 + static_cast<TimeNs>(static_cast<double>(t_rel) / cfg.run.speed);
        const TimeNs now = monotonic_now_ns();
        if (due > now) std::this_thread::sleep_for(std::chrono::nanoseconds(due - now));
      }
      const ImuSample raw = s;
      cal.apply(s);
      filter->update(s);
      ++n;
      const AttitudeRecord r = filter->estimate();
      const Quat q_enu = quat_from_wxyz(r.q_wxyz);
      double err_deg = std::nan("");
      if (raw.has(sample_flags::kHasTruth)) {
        const Quat q_true = quat_from_wxyz(raw.truth_q_wxyz);
        rmse.add(q_enu, q_true);
        err_deg = attitude_error(q_enu, q_true).total * kRadToDeg;
      }
      if (print_every_ns > 0 && s.t_ns >= next_print_ns) {
        next_print_ns += print_every_ns;
        const Quat q_out = frame == EarthFrame::kNed ? enu_to_ned(q_enu) : q_enu;
        const EulerZyx e = euler_from_quat(q_out);
        std::string line = fmt::format(
            "t={:8.3f}s q=({:+.4f},{:+.4f},{:+.4f},{:+.4f}) roll={:+7.2f} pitch={:+7.2f} "
            "yaw={:+7.2f} deg",
            seconds_from_ns(t_rel), q_out.w(), q_out.x(), q_out.y(), q_out.z(),
            e.roll_rad * kRadToDeg, e.pitch_rad * kRadToDeg, e.yaw_rad * kRadToDeg);
        if (std::isfinite(err_deg))
          line += fmt::format("  error={:.2f} deg (rms {:.2f})", err_deg, rmse.total_deg());
        std::fprintf(stderr, "%s\n", line.c_str());
      }
    }
    spdlog::info("ahrs run: {} samples, {:.1f} s of sensor time", n,
                 n ? seconds_from_ns(s.t_ns - t_first) : 0.0);
    if (rmse.count() > 0)
      spdlog::info(
          "attitude error against truth: rms total {:.3f} deg, heading {:.3f} deg, "
          "inclination {:.3f} deg",
          rmse.total_deg(), rmse.heading_deg(), rmse.inclination_deg());
    if (o->json) {
      Json j{{"driver", cfg.run.driver}, {"filter", std::string(filter->name())}, {"samples", n}};
      if (rmse.count() > 0) j["rmse"] = rmse_json(rmse);
      print_json(j);
    }
  });
}

}  // namespace

AHRS_REGISTER_COMMAND(10, register_run);

}  // namespace ahrs::app
