add_executable(ahrs
  src/main.cpp
  src/app_config.cpp
  src/runner.cpp
  src/cmd_config.cpp
  src/cmd_run.cpp
  src/cmd_replay.cpp
  src/cmd_sim.cpp
  src/cmd_bench.cpp
  src/json_out.cpp
)
target_include_directories(ahrs PRIVATE src)
target_link_libraries(ahrs PRIVATE ahrs::drivers ahrs::calibration ahrs::fusion CLI11::CLI11 nlohmann_json::nlohmann_json
  ahrs_warnings)
