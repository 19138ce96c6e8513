# The firmware bridge: its wire protocol natively (unit tests and a seeded
# fuzz test), the host driver against an in-memory device, and the real
# firmware images in the loop on simavr.

swingspin_gtest(bridge_protocol_tests
  protocol_test.cpp
  protocol_fuzz_test.cpp)
target_link_libraries(bridge_protocol_tests PRIVATE swingspin::bridge_protocol)

# The host driver (BridgeBus, BridgeImu) against a stand-in firmware on an
# in-memory stream: exact bytes, lifecycle, faults, allocation-free ticks.
swingspin_gtest(bridge_driver_tests
  bridge_bus_test.cpp)
target_include_directories(bridge_driver_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(bridge_driver_tests PRIVATE
  swingspin::drivers swingspin::bridge_protocol swingspin_allocation_counter)

get_property(_fw_available GLOBAL PROPERTY SWINGSPIN_FIRMWARE_AVAILABLE)
if(_fw_available AND TARGET swingspin::firmware_sim)
  get_property(_elf_328p GLOBAL PROPERTY SWINGSPIN_FIRMWARE_ELF_328P)
  get_property(_elf_2560 GLOBAL PROPERTY SWINGSPIN_FIRMWARE_ELF_2560)
  swingspin_gtest(firmware_tests
    firmware_fixture.cpp
    servo_test.cpp
    imu_test.cpp
    failsafe_test.cpp
    robustness_test.cpp
    protocol_rules_test.cpp
    bridge_e2e_test.cpp
    pty_test.cpp)
  target_link_libraries(firmware_tests PRIVATE
    swingspin::firmware_sim swingspin::bridge_protocol swingspin::core swingspin::sim
    swingspin::drivers swingspin::rigfile swingspin::sequence)
  target_compile_definitions(firmware_tests PRIVATE
    SWINGSPIN_FIRMWARE_ELF_328P="${_elf_328p}"
    SWINGSPIN_FIRMWARE_ELF_2560="${_elf_2560}"
    SWINGSPIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(firmware_tests swingspin_firmware)
  # `swingspin sim --firmware` and `drive --port` through it, as a user runs them.
  add_test(NAME sim_firmware_e2e
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sim_firmware_e2e.sh $<TARGET_FILE:swingspin>
            ${PROJECT_SOURCE_DIR})
  # Alone: the board is simulated in real time on this machine's cores, and
  # a test that takes both (the browser test's software WebGL) can starve
  # it past the driver's 250 ms Ack budget.
  set_tests_properties(sim_firmware_e2e PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
else()
  if(NOT _fw_available)
    set(_why "the firmware images were not built (avr-gcc not found at configure time, or SWINGSPIN_BUILD_FIRMWARE=OFF)")
  else()
    set(_why "libsimavr was not found at configure time: the harness was not built")
  endif()
  swingspin_gtest(firmware_tests skipped_test.cpp)
  target_compile_definitions(firmware_tests PRIVATE SWINGSPIN_FIRMWARE_SKIP_REASON="${_why}")
endif()
