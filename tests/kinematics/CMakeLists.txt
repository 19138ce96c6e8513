# Kinematics, IK within limits, ISB angles and the motion planner, on the
# reference Y-X-Y gimbal and a second Z-X-Y rig built in test_rigs.hpp.
swingspin_gtest(kinematics_tests
  kinematics_test.cpp
  isb_test.cpp
  reach_test.cpp
  planner_test.cpp)
target_link_libraries(kinematics_tests PRIVATE swingspin::core)

# Property: every plan keeps every limit, and no move is refused by the
# planner's own final check, over random moves on the shipped rig files.
swingspin_gtest(planner_property_tests planner_property_test.cpp)
target_link_libraries(planner_property_tests PRIVATE swingspin::core swingspin::rigfile)
target_compile_definitions(planner_property_tests PRIVATE
  SWINGSPIN_TEST_RIGS_DIR="${PROJECT_SOURCE_DIR}/rigs")
