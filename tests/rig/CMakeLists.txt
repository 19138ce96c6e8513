# The rig layer (apps/rig, swingspin::rig): the session's stepwise moves and
# its allocation-free tick, the sample sources (the simulated rig against its
# ground truth, a simulated BNO055 on a pseudo-terminal through the real
# driver, the rig file's [devices.sensor]), the scripted motions, the sample
# loop, the calibration procedure, and `swingspin sim`'s devices.
swingspin_gtest(rig_tests
  calibration_test.cpp
  device_sources_test.cpp
  lesson_test.cpp
  mirror_test.cpp
  motions_test.cpp
  playback_test.cpp
  readout_test.cpp
  rig_sensor_test.cpp
  sample_loop_test.cpp
  session_test.cpp
  sim_devices_test.cpp
  simulated_source_test.cpp)
target_link_libraries(rig_tests PRIVATE swingspin::rig swingspin_allocation_counter)
target_compile_definitions(rig_tests PRIVATE SWINGSPIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
