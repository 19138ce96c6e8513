# swingspin::rig: the rig as a library, for the command line and for any
# other program (mirror mode, the Python bindings, a network stream): a
# session on a rig (simulated in process, the simulated devices on
# pseudo-terminals, hardware) opened from a rig file, with the device
# assembly and the power and e-stop order; the sample sources (the
# simulated rig, BNO055, HID, the firmware bridge, a recording) behind one
# interface; the sample loop; the calibration procedure; the simulated
# devices `swingspin sim` serves.
add_library(swingspin_rig STATIC
  src/backend.cpp
  src/bno055_source.cpp
  src/bridge_source.cpp
  src/calibration.cpp
  src/data.cpp
  src/device_common.cpp
  src/hid_source.cpp
  src/lesson.cpp
  src/mirror.cpp
  src/mirror_loop.cpp
  src/motions.cpp
  src/playback.cpp
  src/readout.cpp
  src/replay_source.cpp
  src/sample_loop.cpp
  src/session.cpp
  src/session_jog.cpp
  src/sim_devices.cpp
  src/simulated_source.cpp
  src/source.cpp
  src/paired_source.cpp
  src/source_options.cpp
  src/text.cpp)
add_library(swingspin::rig ALIAS swingspin_rig)
target_include_directories(swingspin_rig PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(swingspin_rig PUBLIC
  swingspin::core swingspin::sim swingspin::drivers swingspin::rigfile swingspin::sequence
  swingspin::readout_io swingspin::json)
# The shipped data (data.hpp): installed beside the program, else the
# source tree's folders and the build tree's firmware images.
target_compile_definitions(swingspin_rig PRIVATE
  SWINGSPIN_DATA_FROM_BIN="${SWINGSPIN_DATA_FROM_BIN}"
  SWINGSPIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SWINGSPIN_FIRMWARE_BUILD_DIR="${PROJECT_BINARY_DIR}/firmware_bridge")
# `swingspin sim --firmware`: the firmware bridge on simavr, when built
# (sim/firmware: libsimavr). The images are firmware_bridge's outputs.
if(TARGET swingspin::firmware_sim)
  target_link_libraries(swingspin_rig PRIVATE swingspin::firmware_sim)
  target_compile_definitions(swingspin_rig PRIVATE SWINGSPIN_HAVE_FIRMWARE_SIM=1)
else()
  target_compile_definitions(swingspin_rig PRIVATE SWINGSPIN_HAVE_FIRMWARE_SIM=0)
endif()
swingspin_target_defaults(swingspin_rig)
