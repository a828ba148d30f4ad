// ahrs sim -o LOG.csv: write a simulated log with ground truth.
#include <spdlog/spdlog.h>

#include "ahrs/drivers/log_io.hpp"
#include "ahrs/drivers/sim_imu.hpp"
#include "app_config.hpp"
#include "commands.hpp"

namespace ahrs::app {

namespace {
void register_sim(CLI::App& app) {
  struct Opts {
    std::string out, config;
    double duration_s = -1.0, rate_hz = -1.0;
    long long seed = -1;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand("sim", "Write a simulated IMU log (with ground truth) to a file");
  cmd->add_option("-o,--output", o->out, "output log (project CSV format)")->required();
  cmd->add_option("--config", o->config, "configuration YAML; its `sim` section sets the model");
  cmd->add_option("--duration", o->duration_s, "length [s] (overrides sim.duration_s)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--rate", o->rate_hz, "sample rate [Hz] (overrides sim.rate_hz)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", o->seed, "random seed (overrides sim.seed)")
      ->check(CLI::NonNegativeNumber);
  cmd->callback([o] {
    AppConfig cfg = load_app_config(o->config);
    if (o->duration_s > 0) cfg.sim.duration_s = o->duration_s;
    if (o->rate_hz > 0) cfg.sim.rate_hz = o->rate_hz;
    if (o->seed >= 0) cfg.sim.seed = static_cast<std::uint64_t>(o->seed);
    if (cfg.sim.duration_s <= 0) throw Error("ahrs sim needs a finite duration (--duration)");
    drivers::SimImu sim(cfg.sim);
    drivers::CsvLogWriter writer(o->out, true);
    ImuSample s;
    while (sim.next(s)) writer.write(s);
    writer.flush();
    spdlog::info("{}: wrote {} samples ({} s at {} Hz)", o->out, sim.count(), cfg.sim.duration_s,
                 cfg.sim.rate_hz);
  });
}

}  // namespace

AHRS_REGISTER_COMMAND(60, register_sim);

}  // namespace ahrs::app
