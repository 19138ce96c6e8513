# The in-process simulated rig (sim/): servo physics, shoulder model, IMU,
# SimRig; against hand-computed and matrix references.
swingspin_gtest(sim_tests
  allocation_test.cpp
  servo_bus_test.cpp
  shoulder_model_test.cpp
  sim_imu_test.cpp
  sim_rig_test.cpp)
target_link_libraries(sim_tests PRIVATE swingspin::sim)
