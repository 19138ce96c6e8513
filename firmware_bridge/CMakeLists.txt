# firmware_bridge: the AVR firmware of the microcontroller bridge and the
# wire protocol it shares with the host.
#
#  - swingspin::bridge_protocol: the protocol (protocol/*.h, *.cpp) built for
#    the host; the driver (drivers/) and the simavr harness
#    (sim/firmware) link it.
#  - swingspin_firmware (in ALL): bridge_328p.{elf,hex} and
#    bridge_2560.{elf,hex} built with avr-gcc when it is installed (tools/setup
#    installs it; CI has it), with a size report. Without avr-gcc the host
#    build goes on and says so.
#
# For later directories (tests/firmware) the global properties
# SWINGSPIN_FIRMWARE_AVAILABLE (TRUE/FALSE), SWINGSPIN_FIRMWARE_ELF_328P and
# SWINGSPIN_FIRMWARE_ELF_2560 say whether and where the images are.

add_library(swingspin_bridge_protocol STATIC protocol/bridge_protocol.cpp)
add_library(swingspin::bridge_protocol ALIAS swingspin_bridge_protocol)
target_include_directories(swingspin_bridge_protocol PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/protocol>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/swingspin/bridge_protocol>)
target_compile_features(swingspin_bridge_protocol PUBLIC cxx_std_20)
swingspin_target_defaults(swingspin_bridge_protocol)

# --- the firmware images (avr-gcc) -------------------------------------------

option(SWINGSPIN_BUILD_FIRMWARE "Build the AVR firmware images (needs avr-gcc)" ON)

find_program(SWINGSPIN_AVR_GCC avr-gcc)
find_program(SWINGSPIN_AVR_GXX avr-g++)
find_program(SWINGSPIN_AVR_OBJCOPY avr-objcopy)
find_program(SWINGSPIN_AVR_SIZE avr-size)

set_property(GLOBAL PROPERTY SWINGSPIN_FIRMWARE_AVAILABLE FALSE)
if(NOT SWINGSPIN_BUILD_FIRMWARE)
  message(STATUS "firmware_bridge: SWINGSPIN_BUILD_FIRMWARE is OFF: the AVR firmware is not "
                 "built and its in-the-loop tests are skipped")
  return()
endif()
if(NOT (SWINGSPIN_AVR_GCC AND SWINGSPIN_AVR_GXX AND SWINGSPIN_AVR_OBJCOPY AND SWINGSPIN_AVR_SIZE))
  message(STATUS "firmware_bridge: avr-gcc/avr-g++/avr-objcopy/avr-size not found: "
                 "the AVR firmware is not built and its in-the-loop tests are skipped "
                 "(install gcc-avr binutils-avr avr-libc, see tools/setup)")
  return()
endif()

# The simavr MCU tag header (pkg-config simavr-avr); without it the images
# carry no .mmcu section (the harness sets the frequency itself anyway).
pkg_check_modules(SWINGSPIN_SIMAVR_AVR QUIET simavr-avr)
find_path(SWINGSPIN_AVR_MCU_SECTION_DIR avr_mcu_section.h
  HINTS ${SWINGSPIN_SIMAVR_AVR_INCLUDE_DIRS} PATH_SUFFIXES simavr/avr)

set(_fw_dir ${CMAKE_CURRENT_SOURCE_DIR})
set(_fw_sources
  ${_fw_dir}/src/main.cpp
  ${_fw_dir}/src/bridge.cpp
  ${_fw_dir}/src/timer1.cpp
  ${_fw_dir}/src/uart.cpp
  ${_fw_dir}/src/twi.cpp
  ${_fw_dir}/src/mpu6050.cpp
  ${_fw_dir}/protocol/bridge_protocol.cpp)
set(_fw_headers
  ${_fw_dir}/src/board.h
  ${_fw_dir}/src/bridge.h
  ${_fw_dir}/src/timer1.h
  ${_fw_dir}/src/uart.h
  ${_fw_dir}/src/twi.h
  ${_fw_dir}/src/mpu6050.h
  ${_fw_dir}/protocol/bridge_protocol.h
  ${_fw_dir}/protocol/bridge_pins.h)
set(_fw_common_flags
  -DF_CPU=16000000UL -Os -Wall -Wextra -Wshadow -Werror
  -ffunction-sections -fdata-sections)
set(_fw_cxx_flags
  -std=gnu++14 -fno-exceptions -fno-rtti -fno-threadsafe-statics
  -I${_fw_dir}/src -I${_fw_dir}/protocol)

# swingspin_avr_image(<short name> <-mmcu name>): <short>.elf, .hex, .map.
function(swingspin_avr_image short mcu)
  set(elf ${CMAKE_CURRENT_BINARY_DIR}/bridge_${short}.elf)
  set(hex ${CMAKE_CURRENT_BINARY_DIR}/bridge_${short}.hex)
  set(map ${CMAKE_CURRENT_BINARY_DIR}/bridge_${short}.map)
  set(objects)
  set(tag_cmd)
  set(link_tag)
  if(SWINGSPIN_AVR_MCU_SECTION_DIR)
    set(tag_obj ${CMAKE_CURRENT_BINARY_DIR}/bridge_${short}_mcu_tag.o)
    set(tag_cmd COMMAND ${SWINGSPIN_AVR_GCC} -mmcu=${mcu} ${_fw_common_flags} -std=gnu11
                        -I${SWINGSPIN_AVR_MCU_SECTION_DIR} -c ${_fw_dir}/src/mcu_tag.c -o ${tag_obj})
    set(objects ${tag_obj})
    set(link_tag -Wl,--undefined=_mmcu,--section-start=.mmcu=0x910000)
  endif()
  add_custom_command(
    OUTPUT ${elf} ${map}
    ${tag_cmd}
    COMMAND ${SWINGSPIN_AVR_GXX} -mmcu=${mcu} ${_fw_common_flags} ${_fw_cxx_flags}
            -Wl,--gc-sections -Wl,-Map=${map} ${link_tag}
            ${_fw_sources} ${objects} -o ${elf}
    DEPENDS ${_fw_sources} ${_fw_headers} ${_fw_dir}/src/mcu_tag.c
    COMMENT "avr-g++: firmware bridge for ${mcu} (bridge_${short}.elf)"
    VERBATIM)
  # The .hex holds what goes into flash: .text and .data (not .mmcu).
  add_custom_command(
    OUTPUT ${hex}
    COMMAND ${SWINGSPIN_AVR_OBJCOPY} -O ihex -j .text -j .data ${elf} ${hex}
    COMMAND ${SWINGSPIN_AVR_SIZE} -C --mcu=${mcu} ${elf}
    DEPENDS ${elf}
    COMMENT "avr-objcopy: bridge_${short}.hex; size report"
    VERBATIM)
  set(SWINGSPIN_FIRMWARE_OUTPUTS ${SWINGSPIN_FIRMWARE_OUTPUTS} ${elf} ${hex} PARENT_SCOPE)
endfunction()

set(SWINGSPIN_FIRMWARE_OUTPUTS)
swingspin_avr_image(328p atmega328p)
swingspin_avr_image(2560 atmega2560)
add_custom_target(swingspin_firmware ALL DEPENDS ${SWINGSPIN_FIRMWARE_OUTPUTS})

set_property(GLOBAL PROPERTY SWINGSPIN_FIRMWARE_AVAILABLE TRUE)
set_property(GLOBAL PROPERTY SWINGSPIN_FIRMWARE_ELF_328P ${CMAKE_CURRENT_BINARY_DIR}/bridge_328p.elf)
set_property(GLOBAL PROPERTY SWINGSPIN_FIRMWARE_ELF_2560 ${CMAKE_CURRENT_BINARY_DIR}/bridge_2560.elf)
message(STATUS "firmware_bridge: building bridge_328p and bridge_2560 with ${SWINGSPIN_AVR_GXX}")
