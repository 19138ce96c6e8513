#include "swingspin/core/swing_spin.hpp"

#include <cmath>
#include "swingspin/core/angles.hpp"

#include "numeric.hpp"
#include "swingspin/core/swing_spin_detail.hpp"

namespace swingspin {

std::string_view to_string(RotationKind kind) noexcept {
  switch (kind) {
    case RotationKind::identity:
      return "identity";
    case RotationKind::pure_spin:
      return "pure_spin";
    case RotationKind::pure_swing:
      return "pure_swing";
    case RotationKind::conical:
      return "conical";
  }
  return "unknown";
}

namespace detail {

SwingSpin make_swing_spin(const Rotation& swing, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                          double spin_angle_rad) noexcept {
  // Wrap into (-pi, pi].
  const double s = wrap_angle_rad(spin_angle_rad);
  const Rotation sw = swing.canonical();
  return SwingSpin{
      sw, Rotation::from_unit_axis_angle(b, s).canonical(), a, b, sw.angle_rad(), sw.axis(), s};
}

}  // namespace detail

Result<SwingSpin> decompose(const Rotation& r, const Eigen::Vector3d& axis) {
  if (!axis.allFinite()) {
    return Error{ErrorCode::non_finite, "axis is not finite"};
  }
  const double n = detail::safe_norm(axis);
  if (n == 0.0) {
    return Error{ErrorCode::zero_length, "axis is the zero vector"};
  }
  const Eigen::Vector3d a = axis / n;
  const Eigen::Quaterniond& q = r.eigen();
  const double p = q.vec().dot(a);
  const double twist_norm = std::hypot(q.w(), p);
  if (twist_norm <= kHalfTurnSwingTolerance) {
    // R reverses a: R is a half-turn about an axis perpendicular to a; that
    // half-turn is the swing, and there is no spin.
    return detail::make_swing_spin(r, a, -a, 0.0);
  }
  // Swing-twist: twist about a, swing = q * twist^-1 (vector part _|_ a).
  const Eigen::Quaterniond twist(q.w() / twist_norm, p / twist_norm * a.x(), p / twist_norm * a.y(),
                                 p / twist_norm * a.z());
  const Rotation swing = Rotation::from_unit((q * twist.conjugate()).normalized());
  const Eigen::Vector3d b = swing.apply(a).normalized();
  // spin = swing * twist * swing^-1: about b by the twist's angle.
  const double spin_angle = 2.0 * std::atan2(p, q.w());
  return detail::make_swing_spin(swing, a, b, spin_angle);
}

RotationKind classify(const SwingSpin& s, double tolerance_rad) noexcept {
  const bool no_swing = s.swing_angle_rad <= tolerance_rad;
  const bool no_spin = std::abs(s.spin_angle_rad) <= tolerance_rad;
  if (no_swing && no_spin) {
    return RotationKind::identity;
  }
  if (no_swing) {
    return RotationKind::pure_spin;
  }
  if (no_spin) {
    return RotationKind::pure_swing;
  }
  return RotationKind::conical;
}

double cone_half_angle_rad(const Eigen::Vector3d& rotation_axis,
                           const Eigen::Vector3d& vector) noexcept {
  return std::atan2(rotation_axis.cross(vector).norm(), std::abs(rotation_axis.dot(vector)));
}

}  // namespace swingspin
