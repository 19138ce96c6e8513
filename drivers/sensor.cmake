# Orientation sensor drivers: the BNO055 over UART and HID orientation
# sensors through hidapi, with the reader-thread hand-off they share.
find_package(Threads REQUIRED)
target_sources(swingspin_drivers PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/src/sensor_reader.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/threaded_sensor.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/bno055_protocol.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/bno055_calibration.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/bno055_sensor.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/hid_descriptor.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/hid_sensor.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/hid_hidapi.cpp)
target_link_libraries(swingspin_drivers PUBLIC Threads::Threads)
