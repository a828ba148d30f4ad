# Every src/*.cpp is part of the program; subcommands register themselves (commands.hpp).
file(GLOB ahrs_app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_executable(ahrs ${ahrs_app_sources})
target_include_directories(ahrs PRIVATE src)
target_link_libraries(ahrs PRIVATE ahrs::drivers ahrs::calibration ahrs::fusion CLI11::CLI11
  nlohmann_json::nlohmann_json ahrs_warnings)
