# swingspin::drivers: the OS and hardware side: the real-time loop and the
# system clock now; the serial, HID and GPIO drivers arrive with the drivers
# issue (their libraries are found at the top level and linked here).
add_library(swingspin_drivers
  src/rt_loop.cpp)
add_library(swingspin::drivers ALIAS swingspin_drivers)
target_include_directories(swingspin_drivers PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(swingspin_drivers
  PUBLIC swingspin::core
  PRIVATE PkgConfig::LIBSERIALPORT PkgConfig::HIDAPI PkgConfig::LIBGPIODCXX gpiod)
swingspin_target_defaults(swingspin_drivers)
