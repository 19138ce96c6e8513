#include "swingspin/core/isb.hpp"

#include <cmath>

#include "swingspin/core/angles.hpp"

namespace swingspin {

Rotation rotation_from_isb(double plane_rad, double elevation_rad, double axial_rad) noexcept {
  const Eigen::Vector3d y = Eigen::Vector3d::UnitY();
  return Rotation::from_unit_axis_angle(y, plane_rad) *
         Rotation::from_unit_axis_angle(Eigen::Vector3d::UnitX(), -elevation_rad) *
         Rotation::from_unit_axis_angle(y, axial_rad);
}

IsbAngles isb_from_rotation(const Rotation& q_thorax_humerus) noexcept {
  // For R = Ry(a) Rx(b) Ry(c): R11 = cos b, R01 = sin a sin b,
  // R21 = cos a sin b, R10 = sin b sin c, R12 = -sin b cos c.
  const Eigen::Matrix3d r = q_thorax_humerus.matrix();
  IsbAngles out;
  const double sin_b = std::hypot(r(0, 1), r(2, 1));
  // The branch with elevation = -b in [0, pi].
  out.elevation_rad = std::atan2(sin_b, r(1, 1));
  if (sin_b <= std::sin(kIsbSingularTolerance)) {
    out.singular = true;
    out.plane_rad = 0.0;
    // At the side R = Ry(a + c); overhead Ry(a) Rx(pi) Ry(c) = Rx(pi) Ry(c - a),
    // and Rx(pi) leaves row 0 alone: either way the remaining Y rotation is
    // read from row 0.
    out.axial_rad = std::atan2(r(0, 2), r(0, 0));
    return out;
  }
  // With b = -elevation: sin b = -sin_b.
  out.plane_rad = std::atan2(-r(0, 1), -r(2, 1));
  out.axial_rad = std::atan2(-r(1, 0), r(1, 2));
  out.plane_rad = wrap_angle_rad(out.plane_rad);
  out.axial_rad = wrap_angle_rad(out.axial_rad);
  return out;
}

}  // namespace swingspin
