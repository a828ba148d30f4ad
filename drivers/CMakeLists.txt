# CRC-32 of the binary log blocks: libdeflate (Debian libdeflate-dev) computes zlib's CRC-32 with
# carry-less multiplication, several GB/s faster than zlib 1.2 (docs/pipeline.md).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
# Every src/*.cpp (and src/*/*.cpp) is part of the library.
file(GLOB_RECURSE ahrs_drivers_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(ahrs_drivers ${ahrs_drivers_sources})
add_library(ahrs::drivers ALIAS ahrs_drivers)
target_include_directories(ahrs_drivers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_drivers
  PUBLIC ahrs::core fastrtps fastcdr
  PRIVATE PkgConfig::LIBDEFLATE  # CRC-32 of the binary log blocks
  PRIVATE ahrs_warnings)

# DDS: the shipped QoS profiles (config/dds/ahrs_qos.xml) are compiled in as the default, so the
# program needs no file at run time (drivers/src/dds/participant.cpp).
set(ahrs_dds_qos_xml ${CMAKE_SOURCE_DIR}/config/dds/ahrs_qos.xml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${ahrs_dds_qos_xml})
file(READ ${ahrs_dds_qos_xml} AHRS_DDS_QOS_XML)
configure_file(src/dds/default_qos.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/ahrs_dds_default_qos.hpp
  @ONLY)
target_include_directories(ahrs_drivers PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
