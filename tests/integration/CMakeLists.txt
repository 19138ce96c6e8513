# End to end over the wire: the real drivers, through libserialport (the
# test-only pty interposer lets it open pseudo-terminals), against the
# simulated devices of sim/wire behind real ptys, driving the one physical
# shoulder model: the Codman sequence via the Maestro and via the Dynamixel
# driver, faults on the line, a disconnect mid-motion, a frozen sensor.
swingspin_gtest(integration_tests
  session_power_test.cpp
  wire_loop_test.cpp
  wire_faults_test.cpp
  bno055_wire_test.cpp)
target_link_libraries(integration_tests PRIVATE
  swingspin::rig swingspin::sim swingspin::drivers swingspin::rigfile swingspin::sequence
  swingspin_pty_interposer)
target_compile_definitions(integration_tests PRIVATE SWINGSPIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
