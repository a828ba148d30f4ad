# Every src/*.cpp (and src/*/*.cpp) is part of the library.
file(GLOB_RECURSE ahrs_core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(ahrs_core ${ahrs_core_sources})
add_library(ahrs::core ALIAS ahrs_core)
target_include_directories(ahrs_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_core
  PUBLIC Eigen3::Eigen yaml-cpp spdlog::spdlog Threads::Threads
  PRIVATE ahrs_warnings)
