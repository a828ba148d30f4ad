add_library(ahrs_drivers
  src/sim_imu.cpp
  src/log_io.cpp
)
add_library(ahrs::drivers ALIAS ahrs_drivers)
target_include_directories(ahrs_drivers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_drivers
  PUBLIC ahrs::core fastrtps fastcdr
  PRIVATE ahrs_warnings)
