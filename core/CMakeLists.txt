add_library(ahrs_core
  src/frames.cpp
  src/config.cpp
  src/logging.cpp
  src/attitude_error.cpp
)
add_library(ahrs::core ALIAS ahrs_core)
target_include_directories(ahrs_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_core
  PUBLIC Eigen3::Eigen yaml-cpp spdlog::spdlog Threads::Threads
  PRIVATE ahrs_warnings)
