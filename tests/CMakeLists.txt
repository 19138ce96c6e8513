include(GoogleTest)

# One GoogleTest binary per area; each test case is its own CTest test.
function(swingspin_gtest name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main GTest::gmock)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests)
  swingspin_target_defaults(${name})
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST TEST_PREFIX "${name}.")
endfunction()

# The essay's worked examples, one named test each.
swingspin_gtest(core_essay_tests core/essay_examples_test.cpp)
target_link_libraries(core_essay_tests PRIVATE swingspin::core)

# Unit tests of the quaternion algebra, rotations, framed vectors and boxes.
swingspin_gtest(core_unit_tests
  core/quaternion_test.cpp
  core/rotation_test.cpp
  core/framed_vector_test.cpp
  core/box_test.cpp
  core/fast_atan_test.cpp)
target_link_libraries(core_unit_tests PRIVATE swingspin::core)

# Seeded property tests against independent matrix references.
swingspin_gtest(core_property_tests
  core/property_test.cpp
  core/swing_spin_test.cpp
  core/frame_solve_test.cpp)
target_link_libraries(core_property_tests PRIVATE swingspin::core)

add_subdirectory(support)     # shared test support: the allocation counter, the pty interposer
add_subdirectory(control)     # controller tick, loop, the chain on the simulated rig
add_subdirectory(kinematics)  # kinematics, ISB angles, planner
add_subdirectory(rigfile)
add_subdirectory(sequence)
add_subdirectory(sim)
add_subdirectory(json)        # the JSON encoder of the core's types
add_subdirectory(rig)         # the rig layer: sessions, sources, the loop, calibration
add_subdirectory(apps)        # the command line in process, and the binary end to end
add_subdirectory(transport)       # serial transport, GPIO
add_subdirectory(servo_drivers)   # Maestro, Dynamixel
add_subdirectory(sensor_drivers)  # BNO055, HID
add_subdirectory(sim_wire)        # the simulated devices on pseudo-terminals
add_subdirectory(firmware)        # the firmware bridge in the loop (simavr)
add_subdirectory(readout)
add_subdirectory(web)
add_subdirectory(mqtt)        # stations on a real mosquitto broker
add_subdirectory(integration)
add_subdirectory(file_formats)
add_subdirectory(fuzz)
add_subdirectory(python)      # unittest with Debian's python3: replay's exports, the module

# The installed package used by a program outside the build (tests/consumer):
# cmake --install into a staging prefix, a consumer project built against it
# with find_package(swingspin) and with pkg-config, run to an ISB target.
set(_consumer_flags "")
if(SWINGSPIN_SANITIZE)
  # The installed libraries are instrumented: the consumer links the runtime.
  set(_consumer_flags "-fsanitize=address,undefined")
endif()
add_test(NAME install_consumer
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer/install_consumer_test.sh
          ${CMAKE_COMMAND} ${CMAKE_GENERATOR} ${CMAKE_CXX_COMPILER} "${SWINGSPIN_CCACHE}"
          ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/consumer "${_consumer_flags}")
# It compiles (two builds of one file): alone, so it does not fight the
# other tests for the two cores.
set_tests_properties(install_consumer PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)

if(SWINGSPIN_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

if(SWINGSPIN_LINT_TESTS)
  add_test(NAME lint.format COMMAND ${PROJECT_SOURCE_DIR}/tools/format-check
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  # clang-tidy over the whole tree takes over 20 minutes on two cores, too
  # long for the test suite: run `tools/tidy-check build` before a commit
  # (each new file was checked when it was written).
endif()
