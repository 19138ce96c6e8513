// Independent reference math for the simulated-rig tests, written from the
// textbook formulas with plain 3x3 matrices (never through swingspin's
// Rotation or forward_kinematics):
//  - rodrigues(): R = I + sin(t) K + (1 - cos(t)) K^2, K the cross-product
//    matrix of the unit axis (right-handed);
//  - quaternion_matrix(): the matrix of v -> q v q^-1 for a unit
//    q = w + x i + y j + z k (w first);
//  - chain_matrix(): the product of exponentials R1(t1) R2(t2) R3(t3) R0;
//  - rotation_vector(): the axis times the angle of a rotation matrix (its
//    logarithm), from the trace and the skew part.
#pragma once

#include <array>
#include <cmath>

#include <Eigen/Core>

#include "swingspin/core/rig.hpp"
#include "swingspin/core/rotation.hpp"

namespace swingspin::sim_test {

inline Eigen::Matrix3d cross_matrix(const Eigen::Vector3d& k) {
  Eigen::Matrix3d m;
  m << 0.0, -k.z(), k.y(),  //
      k.z(), 0.0, -k.x(),   //
      -k.y(), k.x(), 0.0;
  return m;
}

inline Eigen::Matrix3d rodrigues(const Eigen::Vector3d& axis, double angle_rad) {
  const Eigen::Matrix3d k = cross_matrix(axis.normalized());
  return Eigen::Matrix3d::Identity() + std::sin(angle_rad) * k +
         (1.0 - std::cos(angle_rad)) * (k * k);
}

inline Eigen::Matrix3d quaternion_matrix(const std::array<double, 4>& wxyz) {
  const double w = wxyz[0];
  const double x = wxyz[1];
  const double y = wxyz[2];
  const double z = wxyz[3];
  Eigen::Matrix3d m;
  m << 1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y),  //
      2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x),   //
      2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y);
  return m;
}

inline Eigen::Matrix3d matrix_of(const Rotation& r) {
  return quaternion_matrix(r.wxyz());
}

/// q_thorax_humerus of a rig at the given joint angles, as matrices.
inline Eigen::Matrix3d chain_matrix(const RigDescription& rig,
                                    const std::array<double, 3>& angles_rad) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  for (std::size_t i = 0; i < 3; ++i) {
    m = m * rodrigues(rig.joints[i].axis_thorax, angles_rad[i]);
  }
  return m * matrix_of(rig.q_thorax_humerus_zero);
}

/// log(R) as a vector (angle in [0, pi) times the unit axis); for the small
/// rotations the noise tests look at.
inline Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& r) {
  const Eigen::Vector3d skew(r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1));
  const double s = 0.5 * skew.norm();
  const double c = 0.5 * (r.trace() - 1.0);
  const double angle = std::atan2(s, c);
  if (s == 0.0) {
    return Eigen::Vector3d::Zero();
  }
  return (angle / (2.0 * s)) * skew;
}

inline double max_abs_diff(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

}  // namespace swingspin::sim_test
