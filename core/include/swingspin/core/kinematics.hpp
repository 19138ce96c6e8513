// Kinematics of a shoulder mechanism: three revolute joints whose axes meet
// at the glenohumeral centre (a spherical wrist-like chain).
//
// Conventions. The axes are given in thorax coordinates at the zero pose,
// in order from the thorax outwards, as unit vectors through the centre.
// Forward kinematics is the product of exponentials (R. M. Murray, Z. Li,
// S. S. Sastry, "A Mathematical Introduction to Robotic Manipulation", CRC
// 1994, sec. 3.2):
//   q_thorax_humerus = R(w1, t1) * R(w2, t2) * R(w3, t3) * q_thorax_humerus_zero
// with R(w, t) the rotation through t about w (right-handed).
//
// Inverse kinematics in closed form by the Paden-Kahan subproblems (Murray
// et al., sec. 3.3.2): with G = q_target * q_zero^-1, the third axis is
// fixed by R3, so R1 R2 w3 = G w3 is subproblem 2 (two rotations about
// intersecting axes carrying one vector onto another: zero, one or two
// solutions), and t3 then follows from subproblem 1. Up to two solutions
// (plus 2 pi wraps).
//
// Singular poses: when the moved third axis R2 w3 lies along the first
// axis (the Y-X-Y gimbal with the arm hanging or straight up), only
// t1 + s t3 is defined (s = +1 when R2 w3 = +w1, -1 when -w1): IK returns
// that family, and the caller chooses t1.
//
// All functions are noexcept and allocation-free (real-time safe).
#pragma once

#include <array>
#include <cstddef>
#include <optional>

#include <Eigen/Core>

#include "swingspin/core/angles.hpp"
#include "swingspin/core/result.hpp"
#include "swingspin/core/rotation.hpp"

namespace swingspin {

/// Joint angles in radians, from the thorax outwards.
using JointAngles = std::array<double, 3>;

struct Mechanism {
  /// Unit joint axes in thorax coordinates at the zero pose.
  std::array<Eigen::Vector3d, 3> axes_thorax;
  /// The humerus orientation at the zero pose (all joint angles 0).
  Rotation q_thorax_humerus_zero = Rotation::identity();
};

/// Checks a mechanism: finite, non-zero axes (normalised on return),
/// adjacent axes not parallel (within 1e-6 rad), so subproblem 2 applies.
Result<Mechanism> make_mechanism(const std::array<Eigen::Vector3d, 3>& axes_thorax,
                                 const Rotation& q_thorax_humerus_zero);

/// q_thorax_humerus for the given joint angles.
Rotation forward_kinematics(const Mechanism& m, const JointAngles& angles_rad) noexcept;

/// At a singular pose: every t1 gives the same orientation with
/// t3 = t3_at_zero - sign * t1 and t2 fixed.
struct SingularFamily {
  double theta2_rad = 0.0;
  double theta3_at_theta1_zero_rad = 0.0;
  double sign = 1.0;  ///< +1: t1 + t3 is fixed; -1: t1 - t3 is fixed
  /// The member of the family with the given t1.
  [[nodiscard]] JointAngles at(double theta1_rad) const noexcept {
    return {theta1_rad, theta2_rad, theta3_at_theta1_zero_rad - sign * theta1_rad};
  }
};

struct IkSolutions {
  /// Isolated solutions, angles in (-pi, pi]; count is 0, 1 or 2. Empty
  /// when the orientation is not reachable by the axes at all (whatever the
  /// limits), or when singular is set.
  std::array<JointAngles, 2> solutions{};
  std::size_t count = 0;
  /// Set at a singular pose (then every member of the family is a solution).
  std::optional<SingularFamily> singular;
};

/// Tolerance on |R2 w3 x w1| under which a pose is treated as singular.
inline constexpr double kSingularTolerance = 1e-12;

/// Every solution of forward_kinematics(m, t) = q_thorax_humerus.
IkSolutions inverse_kinematics(const Mechanism& m, const Rotation& q_thorax_humerus) noexcept;

/// Paden-Kahan subproblem 1: the angle t in (-pi, pi] with R(w, t) u = v,
/// for unit w, in the least-squares sense (the components along w are
/// ignored). Returns nullopt when u or v lies along w (t undefined).
std::optional<double> pk_subproblem1(const Eigen::Vector3d& w, const Eigen::Vector3d& u,
                                     const Eigen::Vector3d& v) noexcept;

/// Paden-Kahan subproblem 2: all (t1, t2) with R(w1, t1) R(w2, t2) p = q for
/// unit, non-parallel w1, w2 through the origin. Returns the number of
/// solutions written (0, 1 or 2); a solution whose t1 is undefined (the
/// intermediate vector lies along w1) is reported with t1 = nan.
std::size_t pk_subproblem2(const Eigen::Vector3d& w1, const Eigen::Vector3d& w2,
                           const Eigen::Vector3d& p, const Eigen::Vector3d& q,
                           std::array<std::array<double, 2>, 2>& out) noexcept;

}  // namespace swingspin
