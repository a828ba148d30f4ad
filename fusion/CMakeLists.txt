add_library(ahrs_fusion
  src/complementary.cpp
  src/factory.cpp
)
add_library(ahrs::fusion ALIAS ahrs_fusion)
target_include_directories(ahrs_fusion PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_fusion PUBLIC ahrs::core PRIVATE ahrs_warnings)
