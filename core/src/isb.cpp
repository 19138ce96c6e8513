#include "swingspin/core/isb.hpp"

#include <charconv>
#include <cmath>
#include <string>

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

namespace {

/// The shortest text that reads back as `v` (180.0000001 stays itself,
/// never rounded to a limit it is beyond); nan and inf as words.
std::string degrees_text(double v) {
  if (!std::isfinite(v)) {
    return std::isnan(v) ? "nan" : (v > 0.0 ? "inf" : "-inf");
  }
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return {buf, r.ptr};
}

Status check_finite_deg(double v, std::string_view what) {
  if (!std::isfinite(v)) {
    return Error{ErrorCode::non_finite,
                 std::string(what) + " " + degrees_text(v) + " deg is not a finite number"};
  }
  return {};
}

Status check_within(double v, std::string_view what, double max_deg) {
  if (auto s = check_finite_deg(v, what); !s) {
    return s;
  }
  if (std::abs(v) > max_deg) {
    const std::string limit = degrees_text(max_deg);
    return Error{
        ErrorCode::out_of_range,
        std::string(what) + " " + degrees_text(v) + " deg is beyond " +
            (max_deg == kMaxTargetAngle_deg ? std::string("a full turn") : limit + " deg") +
            ": give it within -" + limit + ".." + limit + " deg"};
  }
  return {};
}

Status check_within_a_turn(double v, std::string_view what) {
  return check_within(v, what, kMaxTargetAngle_deg);
}

}  // namespace

Status check_isb_deg(double plane_deg, double elevation_deg, double axial_deg) {
  if (auto s = check_within_a_turn(plane_deg, "ISB plane of elevation"); !s) {
    return s;
  }
  if (auto s = check_finite_deg(elevation_deg, "ISB elevation"); !s) {
    return s;
  }
  if (elevation_deg < 0.0 || elevation_deg > 180.0) {
    return Error{ErrorCode::out_of_range,
                 "ISB elevation " + degrees_text(elevation_deg) +
                     " deg is outside 0..180 deg (0 = arm hanging, 180 = straight up); to move "
                     "the arm backwards use plane of elevation -90 with a positive elevation"};
  }
  return check_within_a_turn(axial_deg, "ISB axial rotation");
}

Status check_rotation_angle_deg(double angle_deg, std::string_view what, double max_deg) {
  return check_within(angle_deg, std::string(what) + ": the angle", max_deg);
}

}  // namespace swingspin
