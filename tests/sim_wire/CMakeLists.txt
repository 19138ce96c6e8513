# Simulated devices on the wire (sim/wire): the Maestro and Dynamixel
# protocols driven directly on simulated time, and end to end over real
# pseudo-terminals behind the wire server (plain POSIX on the host side).
swingspin_gtest(sim_wire_tests
  faults_test.cpp
  maestro_device_test.cpp
  dynamixel_device_test.cpp
  dynamixel_instructions_test.cpp
  wire_server_test.cpp)
target_link_libraries(sim_wire_tests PRIVATE swingspin::sim)
