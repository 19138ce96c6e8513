# swingspin::firmware_sim: the firmware bridge in the loop on Debian's
# libsimavr (1.6): AvrBoard (the ELF on a simulated ATmega), Mpu6050Sim (an
# I2C slave), FirmwareRig (board + shoulder model), FirmwareStream /
# FirmwareClock (the UART as a ByteStream in simulated time) and the pty
# server for `swingspin sim --firmware`.
#
# simavr is found with pkg-config when its .pc resolves (it needs libelf's
# .pc, from libelf-dev), else by its header and library directly (the
# shared library carries its libelf dependency itself). Without simavr the
# target is not defined and the in-the-loop tests say why they skip.

pkg_check_modules(SWINGSPIN_SIMAVR QUIET IMPORTED_TARGET simavr)
# The installed package's config file finds it again the same way.
set_property(GLOBAL PROPERTY SWINGSPIN_SIMAVR_BY_PKGCONFIG ${SWINGSPIN_SIMAVR_FOUND})
if(SWINGSPIN_SIMAVR_FOUND)
  set(_simavr_target PkgConfig::SWINGSPIN_SIMAVR)
else()
  find_path(SWINGSPIN_SIMAVR_INCLUDE_DIR sim_avr.h PATH_SUFFIXES simavr)
  find_library(SWINGSPIN_SIMAVR_LIBRARY simavr)
  if(NOT (SWINGSPIN_SIMAVR_INCLUDE_DIR AND SWINGSPIN_SIMAVR_LIBRARY))
    message(WARNING "sim/firmware: libsimavr not found (install libsimavr-dev): "
                    "the firmware-in-the-loop harness is not built")
    return()
  endif()
  # The library by its path: the installed package's export names the
  # same file (a target here would have to be defined again there).
  set(_simavr_target ${SWINGSPIN_SIMAVR_LIBRARY})
endif()

add_library(swingspin_firmware_sim STATIC
  src/avr_board.cpp
  src/mpu6050_sim.cpp
  src/firmware_rig.cpp
  src/firmware_stream.cpp
  src/firmware_pty.cpp)
add_library(swingspin::firmware_sim ALIAS swingspin_firmware_sim)
# The ByteStream seam is header-only: its include directory is enough (the
# harness does not need the drivers library itself).
target_include_directories(swingspin_firmware_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/drivers/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(swingspin_firmware_sim
  PUBLIC swingspin::sim swingspin::bridge_protocol
  PRIVATE ${_simavr_target})
target_compile_features(swingspin_firmware_sim PUBLIC cxx_std_20)
if(NOT SWINGSPIN_SIMAVR_FOUND)
  target_include_directories(swingspin_firmware_sim SYSTEM PRIVATE ${SWINGSPIN_SIMAVR_INCLUDE_DIR})
endif()
swingspin_target_defaults(swingspin_firmware_sim)
