# `swingspin readout`, `replay` and `calibrate` (apps/swingspin/sensor_source,
# readout_cmd, calibrate_cmd): in process against the simulated rig's ground
# truth and a simulated BNO055 set up from a rig file's [devices.sensor]
# (rig_sensor_test.cpp), and the real binary end to end (readout_e2e.sh).
swingspin_gtest(readout_app_tests
  readout_app_test.cpp
  calibrate_app_test.cpp
  rig_sensor_test.cpp)
target_link_libraries(readout_app_tests PRIVATE swingspin::readout_cli)
target_compile_definitions(readout_app_tests PRIVATE SWINGSPIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The binary as a user runs it: live readout on the simulated rig (JSON, text,
# a pseudo-terminal), record and replay, calibrate, and the errors.
add_test(NAME readout_app_e2e
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/readout_e2e.sh $<TARGET_FILE:swingspin>
          ${PROJECT_SOURCE_DIR})
set_tests_properties(readout_app_e2e PROPERTIES TIMEOUT 300)
