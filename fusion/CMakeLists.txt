# Every src/*.cpp (and src/*/*.cpp) is part of the library.
file(GLOB_RECURSE ahrs_fusion_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(ahrs_fusion ${ahrs_fusion_sources})
add_library(ahrs::fusion ALIAS ahrs_fusion)
target_include_directories(ahrs_fusion PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_fusion PUBLIC ahrs::core PRIVATE ahrs_warnings)
# The filters' per-sample path is small numeric helpers (quaternion products and rotations, the
# gyro exponential, low-passes) that -O2 leaves as calls: -O3 inlines them (bench_fusion: ahrs 9D
# 143 -> 115 ns on the 2-core machine). Debug and sanitizer builds keep their own flags.
target_compile_options(ahrs_fusion PRIVATE $<$<CONFIG:RelWithDebInfo,Release>:-O3>)
