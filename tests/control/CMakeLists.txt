# The control layer: the controller's tick (real-time safety, command
# checks, e-stop), the fixed-rate loop, and the whole chain (rig file,
# sequence, planner, controller, loop, simulated rig) measured on the sim's
# own forward kinematics.
swingspin_gtest(control_tests
  tick_allocation_test.cpp
  command_check_test.cpp
  estop_test.cpp
  lifecycle_test.cpp
  rt_loop_test.cpp
  chain_test.cpp)
target_link_libraries(control_tests PRIVATE
  swingspin::rig swingspin::core swingspin::sim swingspin::drivers swingspin::rigfile
  swingspin::sequence swingspin_allocation_counter)
target_compile_definitions(control_tests PRIVATE SWINGSPIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
