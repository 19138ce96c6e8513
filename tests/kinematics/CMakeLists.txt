# Kinematics, IK within limits, ISB angles and the motion planner, on the
# reference Y-X-Y gimbal and a second Z-X-Y rig built in test_rigs.hpp.
swingspin_gtest(kinematics_tests
  kinematics_test.cpp
  isb_test.cpp
  reach_test.cpp
  planner_test.cpp)
target_link_libraries(kinematics_tests PRIVATE swingspin::core)
