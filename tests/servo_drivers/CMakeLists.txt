# Servo drivers: the Maestro and Dynamixel protocols against the manuals'
# byte vectors, and both buses against stand-in devices on in-memory
# streams (exact bytes, lifecycle, retries, faults, allocation-free ticks).
# The drivers against the simulated devices over ptys are in integration/.
swingspin_gtest(servo_driver_tests
  maestro_protocol_test.cpp
  dynamixel_protocol_test.cpp
  maestro_bus_test.cpp
  dynamixel_bus_test.cpp
  allocation_test.cpp)
target_include_directories(servo_driver_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(servo_driver_tests PRIVATE swingspin::drivers swingspin_allocation_counter)
