// Seeded inputs shared by the benchmarks. Both sides of a comparison read
// the same kInputCount pre-generated cases, cycled through in order, so
// they see identical numbers and no random generator runs in a timed loop.
// Generated with Eigen only (no swingspin code), from a fixed seed, so a
// run is repeatable.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <random>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace swingspin::bench {

/// Cases per input set; a power of two so the cursor wraps with a mask.
inline constexpr std::size_t kInputCount = 1024;
inline constexpr std::uint64_t kSeed = 20240915;

/// Walks 0, 1, ..., kInputCount - 1, 0, 1, ...
class Cursor {
 public:
  std::size_t next() noexcept {
    const std::size_t i = i_;
    i_ = (i_ + 1) & (kInputCount - 1);
    return i;
  }

 private:
  std::size_t i_ = 0;
};

/// A uniformly distributed rotation: a normalised 4-D Gaussian.
inline Eigen::Quaterniond random_unit_quaternion(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  for (;;) {
    const Eigen::Vector4d v(normal(rng), normal(rng), normal(rng), normal(rng));
    if (v.norm() > 1e-3) {
      const Eigen::Vector4d u = v.normalized();
      return {u(0), u(1), u(2), u(3)};  // w first
    }
  }
}

/// Components uniform in [-scale, scale].
inline Eigen::Vector3d random_vector(std::mt19937_64& rng, double scale) {
  std::uniform_real_distribution<double> uniform(-scale, scale);
  return {uniform(rng), uniform(rng), uniform(rng)};
}

/// A right-handed frame [F1 F2 F3] (the columns): lengths in [0.5, 2], in
/// general not perpendicular, |F1.(F2xF3)| / (|F1||F2||F3|) >= 0.3, far from
/// anything check_frame rejects.
inline Eigen::Matrix3d random_frame(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> length(0.5, 2.0);
  for (;;) {
    Eigen::Matrix3d m;
    for (Eigen::Index c = 0; c < 3; ++c) {
      Eigen::Vector3d v = random_vector(rng, 1.0);
      if (v.norm() < 1e-3) {
        v = Eigen::Vector3d::UnitX();
      }
      m.col(c) = length(rng) * v.normalized();
    }
    const double lengths = m.col(0).norm() * m.col(1).norm() * m.col(2).norm();
    const double triple = m.determinant();
    if (std::abs(triple) / lengths >= 0.3) {
      if (triple < 0.0) {
        m.col(2) = -m.col(2);
      }
      return m;
    }
  }
}

/// Angle in [0, pi] of the rotation between two unit quaternions (q and -q
/// are the same rotation).
inline double angle_between_rad(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b);
}

}  // namespace swingspin::bench
