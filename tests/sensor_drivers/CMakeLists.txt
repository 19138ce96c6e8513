# Orientation sensor drivers (drivers/bno055.hpp, hid_*.hpp, sensor_reader.hpp)
# with no hardware: the protocols against byte vectors from the datasheet and
# the HID specifications, the drivers against scripted devices on in-memory
# streams and recorded HID reports, and the simulated BNO055 (sim/wire)
# byte for byte, alone and with the real driver connected to it in memory.
swingspin_gtest(sensor_driver_tests
  sensor_reader_test.cpp
  bno055_protocol_test.cpp
  bno055_sensor_test.cpp
  hid_descriptor_test.cpp
  hid_sensor_test.cpp)
target_include_directories(sensor_driver_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(sensor_driver_tests PRIVATE swingspin::drivers swingspin_allocation_counter)

swingspin_gtest(bno055_device_tests
  bno055_device_test.cpp
  bno055_data_test.cpp
  bno055_loop_test.cpp)
target_include_directories(bno055_device_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(bno055_device_tests PRIVATE swingspin::sim swingspin::drivers)
