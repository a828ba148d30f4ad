add_library(ahrs_calibration
  src/sensor_model.cpp
  src/calibration_file.cpp
)
add_library(ahrs::calibration ALIAS ahrs_calibration)
target_include_directories(ahrs_calibration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_calibration PUBLIC ahrs::core PRIVATE ahrs_warnings)
