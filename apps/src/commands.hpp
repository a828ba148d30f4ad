#pragma once
// Subcommand registration. Each subcommand lives in its own cmd_*.cpp: thin wiring only.
#include <CLI/CLI.hpp>

namespace ahrs::app {

struct GlobalOptions {
  std::string log_level = "info";
};

void register_config(CLI::App& app);
void register_run(CLI::App& app);
void register_replay(CLI::App& app);
void register_sim(CLI::App& app);
void register_bench(CLI::App& app);

}  // namespace ahrs::app
