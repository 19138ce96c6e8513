// The BNO055's earth frame as the tests state it, from datasheet
// BST-BNO055-DS000 rev 1.4 alone: the fused orientation is relative to the
// earth (section 3.6.5), Z up against gravity, heading from magnetic north
// and increasing clockwise seen from above (Table 3-13); heading 0 has the
// chip's +Y to the north in the default placement (section 3.4). So X is
// east, Y north, Z up.
//
// The simulator's world is Y up. The simulated chip's default
// world_x_heading_deg, 90, puts the world's +X to the east: world X = east,
// world Y = up, world Z (= X x Y) = south. These matrices are written out
// from those statements, not computed the way the device does.
#pragma once

#include <Eigen/Geometry>

#include "swingspin/core/rotation.hpp"

namespace swingspin::bno055_test {

/// Columns: the world's X, Y, Z axes in earth coordinates (world +X east).
inline Rotation q_earth_world_east() {
  Eigen::Matrix3d m;
  m.col(0) = Eigen::Vector3d(1.0, 0.0, 0.0);   // east
  m.col(1) = Eigen::Vector3d(0.0, 0.0, 1.0);   // up
  m.col(2) = Eigen::Vector3d(0.0, -1.0, 0.0);  // south
  return Rotation::from_unit(Eigen::Quaterniond(m));
}

/// A chip lying flat with its +Y to magnetic north, in that world (chip ->
/// world): chip X east = world X, chip Y north = world -Z, chip Z up =
/// world Y. The chip reads the identity here (heading, roll, pitch 0).
inline Rotation q_world_chip_flat_north() {
  Eigen::Matrix3d m;
  m.col(0) = Eigen::Vector3d(1.0, 0.0, 0.0);
  m.col(1) = Eigen::Vector3d(0.0, 0.0, -1.0);
  m.col(2) = Eigen::Vector3d(0.0, 1.0, 0.0);
  return Rotation::from_unit(Eigen::Quaterniond(m));
}

}  // namespace swingspin::bno055_test
