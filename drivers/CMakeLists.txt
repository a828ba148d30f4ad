# Every src/*.cpp (and src/*/*.cpp) is part of the library.
file(GLOB_RECURSE ahrs_drivers_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(ahrs_drivers ${ahrs_drivers_sources})
add_library(ahrs::drivers ALIAS ahrs_drivers)
target_include_directories(ahrs_drivers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_drivers
  PUBLIC ahrs::core fastrtps fastcdr
  PRIVATE ahrs_warnings)
