// The rotation vector of a rotation (an internal header of sim/src, shared
// by the simulated sensors' finite differences).
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "swingspin/core/rotation.hpp"

namespace swingspin::sim::detail {

/// Axis times angle, the angle in [0, pi] (q and -q give the same).
inline Eigen::Vector3d rotation_vector(const Rotation& r) noexcept {
  Eigen::Vector3d v(r.x(), r.y(), r.z());
  double w = r.w();
  if (w < 0.0) {
    v = -v;
    w = -w;
  }
  const double s = v.norm();
  if (s < 1e-12) {
    return 2.0 * v;  // angle = 2 asin(s) = 2 s to within s^3
  }
  return v * (2.0 * std::atan2(s, w) / s);
}

}  // namespace swingspin::sim::detail
