#include "swingspin/core/rig.hpp"

#include <cmath>
#include <numbers>
#include <string>

namespace swingspin {

std::string_view to_string(BusKind kind) noexcept {
  switch (kind) {
    case BusKind::bridge_pwm:
      return "bridge_pwm";
    case BusKind::maestro:
      return "maestro";
    case BusKind::dynamixel:
      return "dynamixel";
  }
  return "unknown";
}

namespace {

Error joint_error(ErrorCode code, const JointSpec& j, std::size_t index, const std::string& what) {
  return Error{code, "joint " + std::to_string(index + 1) + " (" + j.name + "): " + what};
}

}  // namespace

Status check_rig(const RigDescription& rig) {
  for (std::size_t i = 0; i < rig.joints.size(); ++i) {
    const JointSpec& j = rig.joints[i];
    const double values[] = {j.min_rad,
                             j.max_rad,
                             j.max_speed_rad_s,
                             j.max_accel_rad_s2,
                             j.servo.units_per_rad,
                             j.servo.zero_units,
                             j.servo.min_units,
                             j.servo.max_units};
    for (const double v : values) {
      if (!std::isfinite(v)) {
        return joint_error(ErrorCode::non_finite, j, i, "a limit or servo value is not finite");
      }
    }
    if (!(j.min_rad < j.max_rad)) {
      return joint_error(ErrorCode::out_of_range, j, i, "min_deg must be below max_deg");
    }
    if (j.min_rad <= -2.0 * std::numbers::pi || j.max_rad >= 2.0 * std::numbers::pi) {
      return joint_error(ErrorCode::out_of_range, j, i, "limits must lie within -360..360 deg");
    }
    if (!(j.max_speed_rad_s > 0.0) || !(j.max_accel_rad_s2 > 0.0)) {
      return joint_error(ErrorCode::out_of_range, j, i,
                         "max_speed_deg_s and max_accel_deg_s2 must be positive");
    }
    if (j.servo.direction != 1 && j.servo.direction != -1) {
      return joint_error(ErrorCode::out_of_range, j, i, "servo direction must be +1 or -1");
    }
    if (!(j.servo.units_per_rad > 0.0)) {
      return joint_error(ErrorCode::out_of_range, j, i, "servo units per degree must be positive");
    }
    if (!(j.servo.min_units < j.servo.max_units)) {
      return joint_error(ErrorCode::out_of_range, j, i, "servo min must be below servo max");
    }
    const double a = j.servo.to_units(j.min_rad);
    const double b = j.servo.to_units(j.max_rad);
    if (std::min(a, b) < j.servo.min_units - 1e-9 || std::max(a, b) > j.servo.max_units + 1e-9) {
      return joint_error(ErrorCode::out_of_range, j, i,
                         "the joint limits map to servo units " + std::to_string(std::min(a, b)) +
                             ".." + std::to_string(std::max(a, b)) + ", outside the servo range " +
                             std::to_string(j.servo.min_units) + ".." +
                             std::to_string(j.servo.max_units));
    }
  }
  if (!std::isfinite(rig.humerus_length_m) || !(rig.humerus_length_m > 0.0)) {
    return Error{ErrorCode::out_of_range, "humerus length must be positive"};
  }
  if (!rig.p_humerus_imu_m.allFinite()) {
    return Error{ErrorCode::non_finite, "sensor location is not finite"};
  }
  auto m = make_mechanism(
      {rig.joints[0].axis_thorax, rig.joints[1].axis_thorax, rig.joints[2].axis_thorax},
      rig.q_thorax_humerus_zero);
  if (!m) {
    return m.error();
  }
  return {};
}

Mechanism mechanism_of(const RigDescription& rig) noexcept {
  Mechanism m{{rig.joints[0].axis_thorax.normalized(), rig.joints[1].axis_thorax.normalized(),
               rig.joints[2].axis_thorax.normalized()},
              rig.q_thorax_humerus_zero};
  return m;
}

bool within_limits(const RigDescription& rig, const JointAngles& angles_rad) noexcept {
  for (std::size_t i = 0; i < 3; ++i) {
    if (!(angles_rad[i] >= rig.joints[i].min_rad - 1e-12 &&
          angles_rad[i] <= rig.joints[i].max_rad + 1e-12)) {
      return false;
    }
  }
  return true;
}

}  // namespace swingspin
