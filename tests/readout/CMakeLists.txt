# The readout: the simulated raw IMU, the AHRS, segment calibration,
# anatomical readouts (core) and calibration files and recordings
# (apps/readout), against hand-computed physics, matrix references and the
# simulated rig's ground truth.
swingspin_gtest(readout_tests
  sim_raw_imu_test.cpp
  ahrs_test.cpp
  calibration_test.cpp
  anatomical_test.cpp
  readout_io_test.cpp)
target_link_libraries(readout_tests PRIVATE
  swingspin::core swingspin::sim swingspin::rigfile swingspin::readout_io
  swingspin_allocation_counter)
target_compile_definitions(readout_tests PRIVATE SWINGSPIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# "readout/..." and "support/allocation_counter.hpp" from the tests/ root.
target_include_directories(readout_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
