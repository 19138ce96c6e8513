#include "swingspin/core/kinematics.hpp"

#include <cmath>
#include <limits>
#include <numbers>

namespace swingspin {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

}  // namespace

Result<Mechanism> make_mechanism(const std::array<Eigen::Vector3d, 3>& axes_thorax,
                                 const Rotation& q_thorax_humerus_zero) {
  Mechanism m{axes_thorax, q_thorax_humerus_zero};
  for (std::size_t i = 0; i < 3; ++i) {
    const Eigen::Vector3d& a = axes_thorax[i];
    if (!a.allFinite()) {
      return Error{ErrorCode::non_finite, "joint " + std::to_string(i + 1) + " axis is not finite"};
    }
    const double n = a.norm();
    if (n == 0.0) {
      return Error{ErrorCode::zero_length,
                   "joint " + std::to_string(i + 1) + " axis is the zero vector"};
    }
    m.axes_thorax[i] = a / n;
  }
  for (std::size_t i = 0; i < 2; ++i) {
    const double s = m.axes_thorax[i].cross(m.axes_thorax[i + 1]).norm();
    if (s < 1e-6) {
      return Error{ErrorCode::coplanar_frame, "joint " + std::to_string(i + 1) + " and joint " +
                                                  std::to_string(i + 2) +
                                                  " axes are parallel: the mechanism has only "
                                                  "two independent rotations"};
    }
  }
  return m;
}

Rotation forward_kinematics(const Mechanism& m, const JointAngles& angles_rad) noexcept {
  Rotation r = m.q_thorax_humerus_zero;
  for (std::size_t i = 3; i-- > 0;) {
    r = Rotation::from_unit_axis_angle(m.axes_thorax[i], angles_rad[i]) * r;
  }
  return r;
}

std::optional<double> pk_subproblem1(const Eigen::Vector3d& w, const Eigen::Vector3d& u,
                                     const Eigen::Vector3d& v) noexcept {
  const Eigen::Vector3d u_p = u - w.dot(u) * w;
  const Eigen::Vector3d v_p = v - w.dot(v) * w;
  const double scale = std::max(u.norm(), v.norm());
  if (u_p.norm() <= kSingularTolerance * scale || v_p.norm() <= kSingularTolerance * scale) {
    return std::nullopt;
  }
  return std::atan2(w.dot(u_p.cross(v_p)), u_p.dot(v_p));
}

std::size_t pk_subproblem2(const Eigen::Vector3d& w1, const Eigen::Vector3d& w2,
                           const Eigen::Vector3d& p, const Eigen::Vector3d& q,
                           std::array<std::array<double, 2>, 2>& out) noexcept {
  // The intermediate vector c = R(w2, t2) p = R(w1, -t1) q keeps its
  // component along w2 from p and along w1 from q, and the length of p:
  // c = alpha w1 + beta w2 + gamma (w1 x w2).
  const double d = w1.dot(w2);
  const double denom = d * d - 1.0;  // < 0 for non-parallel axes
  const double alpha = (d * w2.dot(p) - w1.dot(q)) / denom;
  const double beta = (d * w1.dot(q) - w2.dot(p)) / denom;
  const Eigen::Vector3d w12 = w1.cross(w2);
  const double w12_sq = w12.squaredNorm();
  // |p| = |q| is needed for any solution.
  const double scale = std::max(1.0, p.norm());
  if (std::abs(p.norm() - q.norm()) > 1e-9 * scale) {
    return 0;
  }
  // The part of c across w1 has the length of q's (a turn about w1 keeps
  // it), and is beta (w2 - d w1) + gamma w12, so
  //   gamma^2 = |w1 x q|^2 / |w12|^2 - beta^2.
  // Taken from |w1 x q| rather than from |p|^2 - |alpha w1 + beta w2|^2, it
  // keeps its digits where gamma is small: near the singular poses, where
  // the difference form would lose half of them (an error of 1e-8 rad).
  const double q_across = w1.cross(q).norm();
  double gamma_sq = q_across * q_across / w12_sq - beta * beta;
  const double tol = 1e-24 * scale * scale;
  if (gamma_sq < -1e-12 * scale * scale) {
    return 0;
  }
  gamma_sq = std::max(gamma_sq, 0.0);
  const double gamma = std::sqrt(gamma_sq);
  const std::size_t count = gamma_sq <= tol ? 1 : 2;
  for (std::size_t k = 0; k < count; ++k) {
    const double g = k == 0 ? gamma : -gamma;
    const Eigen::Vector3d c = alpha * w1 + beta * w2 + g * w12;
    const std::optional<double> t2 = pk_subproblem1(w2, p, c);
    const std::optional<double> t1 = pk_subproblem1(w1, c, q);
    out[k] = {t1.value_or(kNan), t2.value_or(0.0)};
  }
  return count;
}

IkSolutions inverse_kinematics(const Mechanism& m, const Rotation& q_thorax_humerus) noexcept {
  IkSolutions result;
  const Rotation g = q_thorax_humerus * m.q_thorax_humerus_zero.inverse();
  const Eigen::Vector3d& w1 = m.axes_thorax[0];
  const Eigen::Vector3d& w2 = m.axes_thorax[1];
  const Eigen::Vector3d& w3 = m.axes_thorax[2];
  std::array<std::array<double, 2>, 2> sp2{};
  const std::size_t n = pk_subproblem2(w1, w2, w3, g.apply(w3), sp2);
  // A vector across w3 fixes t3 once t1 and t2 are known.
  const Eigen::Vector3d u = any_perpendicular(w3);
  const Eigen::Vector3d g_u = g.apply(u);
  for (std::size_t k = 0; k < n; ++k) {
    const double t2 = sp2[k][1];
    const Rotation r2 = Rotation::from_unit_axis_angle(w2, t2);
    const Eigen::Vector3d moved_w3 = r2.apply(w3);
    if (std::isnan(sp2[k][0]) || moved_w3.cross(w1).norm() <= kSingularTolerance) {
      // The moved third axis lies along the first: a one-parameter family.
      // t1 = 0: R1 R2 = R2.
      const double t3 = pk_subproblem1(w3, u, r2.inverse().apply(g_u)).value_or(0.0);
      result.singular = SingularFamily{wrap_angle_rad(t2), wrap_angle_rad(t3),
                                       moved_w3.dot(w1) > 0.0 ? 1.0 : -1.0};
      result.count = 0;
      return result;
    }
    const double t1 = sp2[k][0];
    const Rotation r12 = Rotation::from_unit_axis_angle(w1, t1) * r2;
    const double t3 = pk_subproblem1(w3, u, r12.inverse().apply(g_u)).value_or(0.0);
    result.solutions[result.count++] = {wrap_angle_rad(t1), wrap_angle_rad(t2), wrap_angle_rad(t3)};
  }
  return result;
}

}  // namespace swingspin
