# The serial transport over real pseudo-terminals, the serial port list and
# USB identities, and GPIO (the e-stop debouncer; opening lines).
#
# transport_tests links the test-only pty interposer (tests/support), so the
# behaviour suite runs through libserialport itself as well as through the
# posix-tty backend; transport_posix_tests does not, and shows that the
# automatic choice falls back to posix-tty on a pty as shipped.
set(transport_test_includes ${PROJECT_SOURCE_DIR}/tests)

swingspin_gtest(transport_tests
  serial_behaviour_test.cpp
  interposed_test.cpp
  serial_errors_test.cpp
  port_list_test.cpp)
target_include_directories(transport_tests PRIVATE ${transport_test_includes})
target_link_libraries(transport_tests PRIVATE
  swingspin::drivers swingspin::sim swingspin_pty_interposer swingspin_allocation_counter)

swingspin_gtest(transport_posix_tests
  serial_behaviour_test.cpp
  posix_fallback_test.cpp)
target_include_directories(transport_posix_tests PRIVATE ${transport_test_includes})
target_link_libraries(transport_posix_tests PRIVATE
  swingspin::drivers swingspin::sim swingspin_allocation_counter)

swingspin_gtest(gpio_tests debouncer_test.cpp gpio_open_test.cpp)
target_link_libraries(gpio_tests PRIVATE swingspin::drivers)
