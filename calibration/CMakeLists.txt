# Every src/*.cpp (and src/*/*.cpp) is part of the library.
file(GLOB_RECURSE ahrs_calibration_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(ahrs_calibration ${ahrs_calibration_sources})
add_library(ahrs::calibration ALIAS ahrs_calibration)
target_include_directories(ahrs_calibration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_calibration PUBLIC ahrs::core PRIVATE ahrs_warnings)
# The fits' inner loops (per-point residuals and Jacobians, the normal matrix) are small fixed-size
# Eigen expressions that -O3 inlines and unrolls (bench_calibration best 10k: about 8 -> 7.5 ms).
target_compile_options(ahrs_calibration PRIVATE $<$<CONFIG:RelWithDebInfo,Release>:-O3>)
