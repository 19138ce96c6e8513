// Small helpers shared by the core's property tests: naming a seeded case
// in failure messages, and turning reference quaternions into Rotations.
// (The reference math itself is in reference.hpp and does not use the
// library.)
#pragma once

#include <algorithm>
#include <cmath>
#include <string>

#include "core/reference.hpp"
#include "swingspin/core/rotation.hpp"

namespace swingspin::test {

/// "case N of seed S: ", so a failure can be reproduced.
inline std::string at(int i) {
  return "case " + std::to_string(i) + " of seed " + std::to_string(ref::kSeed) + ": ";
}

/// A unit reference quaternion [w, x, y, z] as a Rotation.
inline Rotation rotation_of(const ref::Wxyz& q) {
  return Rotation::from_wxyz(q[0], q[1], q[2], q[3]).value();
}

inline ref::Wxyz negated(const ref::Wxyz& q) {
  return {-q[0], -q[1], -q[2], -q[3]};
}

inline double max_abs_diff4(const ref::Wxyz& p, const ref::Wxyz& q) {
  double d = 0.0;
  for (std::size_t k = 0; k < 4; ++k) {
    d = std::max(d, std::abs(p[k] - q[k]));
  }
  return d;
}

}  // namespace swingspin::test
