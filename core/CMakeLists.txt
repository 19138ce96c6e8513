# swingspin::core: the quaternion analysis of the essay, pure math, Eigen only;
# with the readout (AHRS, sensor-to-segment calibration, anatomical readouts).
add_library(swingspin_core STATIC
  src/ahrs.cpp
  src/box.cpp
  src/controller.cpp
  src/error.cpp
  src/frame_solve.cpp
  src/framed_vector.cpp
  src/isb.cpp
  src/kinematics.cpp
  src/planner.cpp
  src/quaternion.cpp
  src/readout.cpp
  src/reach.cpp
  src/rig.cpp
  src/rotation.cpp
  src/seams.cpp
  src/segment_calibration.cpp
  src/swing_spin.cpp
  src/tracking.cpp)
add_library(swingspin::core ALIAS swingspin_core)
target_include_directories(swingspin_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(swingspin_core PUBLIC Eigen3::Eigen)
target_compile_features(swingspin_core PUBLIC cxx_std_20)
swingspin_target_defaults(swingspin_core)

