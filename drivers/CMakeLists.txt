# swingspin::drivers: the hardware seams' real implementations. The
# libraries are found now (top-level CMakeLists.txt) so the set-up is
# complete; the drivers themselves arrive with the drivers issue.
add_library(swingspin_drivers INTERFACE)
add_library(swingspin::drivers ALIAS swingspin_drivers)
target_link_libraries(swingspin_drivers INTERFACE
  swingspin::core
  PkgConfig::LIBSERIALPORT
  PkgConfig::HIDAPI
  PkgConfig::LIBGPIODCXX
  gpiod)
