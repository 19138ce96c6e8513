# swingspin::sim: the in-process simulated rig (clock, servo bus, shoulder
# model, IMU) behind the seams of core/include/swingspin/core/seams.hpp, and
# the simulated devices on the wire.
find_package(Threads REQUIRED)
add_library(swingspin_sim STATIC
  src/shoulder_model.cpp
  src/sim_clock.cpp
  src/sim_imu.cpp
  # The simulated raw IMU (accelerometer, gyroscope, magnetometer) on the
  # shoulder model.
  src/sim_raw_imu.cpp
  src/sim_rig.cpp
  src/sim_servo_bus.cpp
  # Simulated devices on the wire: pseudo-terminal pairs, the wire server
  # (wire time, fault injection), the Maestro and Dynamixel devices and
  # the BNO055 on its UART.
  src/wire/pty.cpp
  src/wire/faults.cpp
  src/wire/wire_server.cpp
  src/wire/maestro_device.cpp
  src/wire/dynamixel_table.cpp
  src/wire/dynamixel_framing.cpp
  src/wire/dynamixel_device.cpp
  src/wire/dynamixel_instructions.cpp
  src/wire/bno055_device.cpp)
add_library(swingspin::sim ALIAS swingspin_sim)
target_include_directories(swingspin_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(swingspin_sim PUBLIC swingspin::core Threads::Threads)
target_compile_features(swingspin_sim PUBLIC cxx_std_20)
swingspin_target_defaults(swingspin_sim)

# The firmware bridge in the loop on libsimavr (swingspin::firmware_sim).
add_subdirectory(firmware)
