// The description of a physical shoulder model (what a rig file holds, as
// checked data): the mechanism's joints with their limits and servos, the
// humerus at the zero pose, and where the limb sensor is mounted.
//
// Units are in the names; angles are radians here (rig files are in
// degrees, converted at the edge).
#pragma once

#include <array>
#include <string>

#include <Eigen/Core>

#include "swingspin/core/kinematics.hpp"
#include "swingspin/core/result.hpp"
#include "swingspin/core/rotation.hpp"

namespace swingspin {

/// How a joint's servo is reached.
enum class BusKind : std::uint8_t {
  bridge_pwm = 1,  ///< hobby servo on the firmware bridge (pulse microseconds)
  maestro = 2,     ///< Pololu Maestro channel (pulse microseconds)
  dynamixel = 3,   ///< Dynamixel Protocol 2.0 id (position counts)
};
std::string_view to_string(BusKind kind) noexcept;

/// Joint angle <-> servo units: units = zero_units + direction *
/// units_per_rad * angle_rad, valid only within [min_units, max_units].
struct ServoMapping {
  BusKind bus = BusKind::bridge_pwm;
  int channel = 0;  ///< channel (PWM, Maestro) or id (Dynamixel)
  double units_per_rad = 0.0;
  double zero_units = 0.0;
  int direction = 1;  ///< +1 or -1
  double min_units = 0.0;
  double max_units = 0.0;

  [[nodiscard]] double to_units(double angle_rad) const noexcept {
    return zero_units + static_cast<double>(direction) * units_per_rad * angle_rad;
  }
  [[nodiscard]] double to_angle_rad(double units) const noexcept {
    return (units - zero_units) / (static_cast<double>(direction) * units_per_rad);
  }
};

struct JointSpec {
  std::string name;
  Eigen::Vector3d axis_thorax = Eigen::Vector3d::UnitY();
  double min_rad = 0.0;
  double max_rad = 0.0;
  double max_speed_rad_s = 0.0;
  double max_accel_rad_s2 = 0.0;
  ServoMapping servo;
};

struct RigDescription {
  std::string name;
  std::array<JointSpec, 3> joints;
  /// The humerus frame (ISB: Y up the arm, X forward, Z right) in thorax
  /// coordinates at the zero pose.
  Rotation q_thorax_humerus_zero = Rotation::identity();
  double humerus_length_m = 0.3;
  /// The limb sensor's orientation on the humerus (maps sensor coordinates
  /// into humerus coordinates) and its location along the humerus.
  Rotation q_humerus_imu = Rotation::identity();
  Eigen::Vector3d p_humerus_imu_m = Eigen::Vector3d::Zero();
};

/// Validates a description (finite values, min < max limits within
/// (-2 pi, 2 pi), positive speeds and accelerations, a servo mapping whose unit
/// range covers the joint range, direction +-1, a valid mechanism). The
/// message names the joint and the field.
Status check_rig(const RigDescription& rig);

/// The mechanism of a (checked) rig.
Mechanism mechanism_of(const RigDescription& rig) noexcept;

/// True when every angle lies within its joint's limits (within 1e-12 rad).
bool within_limits(const RigDescription& rig, const JointAngles& angles_rad) noexcept;

}  // namespace swingspin

namespace swingspin {

/// The nearest pose within the limits to an orientation the rig cannot
/// reach, found by projected descent from the clamped IK solutions (a local
/// optimum: it is the true nearest when the limits cut the solution set in
/// one piece, as for gimbals).
struct NearestReachable {
  JointAngles angles_rad{};
  Rotation q_thorax_humerus = Rotation::identity();
  double distance_rad = 0.0;  ///< angle from it to the target
};

/// Orientations this close (rad) to a reachable one count as reachable.
inline constexpr double kReachTolerance = 1e-6;

/// Joint angles that reach `q_thorax_humerus` within the rig's limits,
/// nearest to `current_rad` (sum of squared joint moves; each angle may be
/// taken modulo 2 pi to fit its limits). At a singular pose the free joint
/// is chosen to minimise the same cost. unreachable otherwise, naming the
/// joint limit that stops it and the nearest reachable orientation with its
/// angular distance.
Result<JointAngles> solve_ik_within_limits(const RigDescription& rig,
                                           const Rotation& q_thorax_humerus,
                                           const JointAngles& current_rad);

/// See NearestReachable.
NearestReachable nearest_reachable(const RigDescription& rig, const Rotation& q_thorax_humerus,
                                   const JointAngles& seed_rad) noexcept;

}  // namespace swingspin
