# swingspin::drivers: the OS and hardware side.
find_package(Threads REQUIRED)
add_library(swingspin_drivers STATIC
  # The real-time loop and the system clock.
  src/rt_loop.cpp
  # The serial transport (libserialport, and POSIX termios for
  # pseudo-terminals), the serial port list for `swingspin devices`, and
  # GPIO (libgpiod) for the e-stop input and the servo power output.
  src/serial_port.cpp
  src/posix_tty.cpp
  src/port_list.cpp
  src/gpio.cpp
  # Servo drivers behind the ServoBus seam: the Pololu Maestro and
  # Dynamixel Protocol 2.0 (protocol encode/decode as pure functions, and
  # the buses on a ByteStream), with the retry/fault/lifecycle helper they
  # share.
  src/servo_link.cpp
  src/maestro_protocol.cpp
  src/maestro.cpp
  src/dynamixel_protocol.cpp
  src/dynamixel.cpp
  # Orientation sensor drivers: the BNO055 over UART and HID orientation
  # sensors through hidapi, with the reader-thread hand-off they share.
  src/sensor_reader.cpp
  src/threaded_sensor.cpp
  src/bno055_protocol.cpp
  src/bno055_calibration.cpp
  src/bno055_sensor.cpp
  src/hid_descriptor.cpp
  src/hid_sensor.cpp
  src/hid_hidapi.cpp
  # The firmware bridge's host side: BridgeBus (ServoBus), its frame layer,
  # and BridgeImu (its raw IMU stream) on the wire protocol shared with the
  # firmware (swingspin::bridge_protocol, defined in firmware_bridge/).
  src/bridge_link.cpp
  src/bridge_imu.cpp
  src/bridge_bus.cpp)
add_library(swingspin::drivers ALIAS swingspin_drivers)
target_include_directories(swingspin_drivers PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(swingspin_drivers
  PUBLIC swingspin::core swingspin::bridge_protocol Threads::Threads
  PRIVATE PkgConfig::LIBSERIALPORT PkgConfig::HIDAPI PkgConfig::LIBGPIODCXX gpiod)
swingspin_target_defaults(swingspin_drivers)
