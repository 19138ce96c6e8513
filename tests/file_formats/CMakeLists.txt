# Every file the program reads: size and key-depth bounds before the
# parsers (file_limits_test), and every file it writes read back as written
# over random content (roundtrip_test).
find_package(tomlplusplus REQUIRED)
swingspin_gtest(file_format_tests file_limits_test.cpp roundtrip_test.cpp)
target_link_libraries(file_format_tests PRIVATE
  swingspin::rigfile swingspin::readout_io swingspin::drivers tomlplusplus::tomlplusplus)
target_compile_definitions(file_format_tests PRIVATE
  SWINGSPIN_TEST_RIGS_DIR="${PROJECT_SOURCE_DIR}/rigs")

# The binary given hostile files (deep keys, 2 MiB, /dev/zero): clear errors.
add_test(NAME hostile_files_e2e
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/hostile_files_e2e.sh $<TARGET_FILE:swingspin>)
