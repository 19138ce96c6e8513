# swingspin::readout_io: calibration files (TOML, toml++) and CSV recordings
# of sensor samples, for `swingspin readout --record`, `replay` and
# `calibrate`. File I/O lives here, outside core.
find_package(tomlplusplus REQUIRED)

add_library(swingspin_readout_io STATIC
  src/calibration_file.cpp
  src/recording.cpp
  src/recording_export.cpp)
add_library(swingspin::readout_io ALIAS swingspin_readout_io)
target_include_directories(swingspin_readout_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The located TOML reads (file:line: key: what) are the rig-file parser's
# (apps/rigfile/src/toml_fields.hpp), shared so both files report alike.
target_include_directories(swingspin_readout_io PRIVATE ${PROJECT_SOURCE_DIR}/apps/rigfile/src)
target_link_libraries(swingspin_readout_io
  PUBLIC swingspin::core
  PRIVATE swingspin::rigfile tomlplusplus::tomlplusplus)
swingspin_target_defaults(swingspin_readout_io)
