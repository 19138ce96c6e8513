// Online tracking of a moving orientation target (the mirror: the model
// follows a sensor on a student's arm). Not a plan per sample: each control
// tick moves every joint one step of a second-order, limit-respecting
// tracking law towards the current IK solution of the target.
//
// 1. Continuous IK (track_ik). The target's joint angles nearest the
//    previous solution (sum of squared joint moves, each angle modulo 2 pi
//    within its limits). Near a singular pose of the mechanism (the moved
//    third axis within kNearSingularSin of the first: the Y-X-Y gimbal
//    with the arm near hanging or near straight up), the closed-form
//    solutions turn the aligned joints by up to 180 deg for a small change
//    of the target; there the solution is instead a damped least-squares
//    step from the previous one (Nakamura and Hanafusa, "Inverse kinematics
//    solutions with singularity robustness for robot manipulator control",
//    J. Dyn. Sys. Meas. Control 108(3), 1986; the damping grows as the
//    pose nears the singularity), which uses the singular family's freedom
//    to stay close to the current joints and accepts a small orientation
//    error there instead (reported as distance_rad). The family's freedom
//    also serves the other way: once the target is clearly off the
//    singular pose (more than 2 deg: below, its direction is taken as
//    noise), the step first turns the aligned joints together along the
//    family (the motion that leaves the singular pose itself unchanged)
//    by a share of the way to the closed form's, the share growing from 0
//    at 2 deg to 1 at 10 deg; so a movement that leaves the singular pose
//    in a new plane (a flexion from hanging with the model's plane of
//    elevation at 0) turns them early, while the turn costs least, instead
//    of all at once at 10 deg. Out of reach, the
//    nearest reachable pose: a bounded projected descent from the previous
//    solution (so a clamped target slides along the limits, continuously)
//    and from the clamped closed-form solutions.
//
// 2. Target speed. The IK solutions of successive samples, differenced and
//    low-pass filtered (velocity_filter_s), give each joint's target speed
//    (clamped to its speed limit); between samples the target is
//    extrapolated along it for at most max_extrapolation_s, so the
//    position target does not stand still while the speed says it moves.
//
// 3. The tracking law, per joint, each period dt: with e = target - x,
//    the desired speed is the target's speed plus a correction
//    sign(e) * c(|e|): c is linear near the target (|e| / settle_time_s,
//    T) and, beyond |e| = ab T^2, the braking parabola
//    sqrt(2 ab (|e| - ab T^2 / 2)) joined to it with the same slope, with
//    ab = brake_fraction times the acceleration limit; so the deceleration
//    the correction asks for is at most ab everywhere (the margin up to
//    the limit is for the steps of dt and the target's own changes of
//    speed). The desired speed is limited to the speed limit and to
//    c(distance to the end of the range), so the joint can always brake
//    before its range ends. The joint's speed moves towards it by at most
//    the acceleration limit times dt, and the position by the mean of the
//    old and new speed times dt. So every command differs from the last by
//    at most max_speed * dt, and the commands' second differences stay
//    within max_accel * dt^2: the limits hold on every sample by
//    construction. With the target's speed fed forward, a target moving at
//    a steady speed is followed without a steady lag of the law itself.
//
// Hold (stale or lost sensor): the target becomes the point where the joint
// stops braking at brake_fraction of its limit, with zero speed: the model
// comes to rest within its limits instead of stopping dead.
//
// Everything here is noexcept and allocation-free (real-time safe).
#pragma once

#include "swingspin/core/kinematics.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/core/rotation.hpp"

namespace swingspin {

/// |moved axis 3 x axis 1| under which track_ik damps (sin 10 deg).
inline constexpr double kNearSingularSin = 0.17364817766693033;

struct TrackIk {
  JointAngles angles_rad{};
  /// The orientation is reachable within the limits (within kReachTolerance).
  bool reachable = true;
  /// Angle from the solution's orientation to the target: the clamp
  /// distance out of reach, the damped step's residual near a singular pose.
  double distance_rad = 0.0;
  bool damped = false;  ///< the damped least-squares step was used
};

/// The target's joint angles, continuous from `previous_rad` (see the top).
TrackIk track_ik(const RigDescription& rig, const Mechanism& m, const Rotation& target,
                 const JointAngles& previous_rad) noexcept;

struct TrackingOptions {
  double period_s = 0.01;  ///< the control tick
  /// Share of each joint's acceleration limit the law brakes with; the rest
  /// is the margin for following changes of the target's speed.
  double brake_fraction = 0.8;
  /// Time constant of the correction near the target (at least 2 periods).
  double settle_time_s = 0.02;
  /// Time constant of the low-pass filter on the target's joint speeds.
  double velocity_filter_s = 0.02;
  /// How long the target is extrapolated along its speed after a sample.
  double max_extrapolation_s = 0.05;
  /// The target is led by this time along its speed (to make up for a
  /// known delay of the servos; 0: none).
  double lead_s = 0.0;
};

class OrientationTracker {
 public:
  /// `rig` must outlive the tracker (a checked rig; options as above).
  OrientationTracker(const RigDescription& rig, const TrackingOptions& options) noexcept;

  /// Stands at `at_rad` (within the limits), at rest, with no target.
  void reset(const JointAngles& at_rad) noexcept;
  /// A new target sample, `dt_since_last_s` after the previous one (the
  /// speed estimate restarts when it is not in (0, 0.2] s, or after a
  /// hold). Returns its IK (track_ik from the previous solution).
  const TrackIk& set_target(const Rotation& target, double dt_since_last_s) noexcept;
  /// Brakes to rest within the limits and forgets the target's speed.
  void hold() noexcept;
  /// One period of the law: the new command.
  const JointAngles& step() noexcept;

  [[nodiscard]] const JointAngles& position_rad() const noexcept { return x_; }
  [[nodiscard]] const JointAngles& speed_rad_s() const noexcept { return v_; }
  [[nodiscard]] const JointAngles& target_rad() const noexcept { return r_; }
  [[nodiscard]] const JointAngles& target_speed_rad_s() const noexcept { return rv_; }
  [[nodiscard]] const TrackIk& ik() const noexcept { return ik_; }
  [[nodiscard]] bool has_target() const noexcept { return has_target_; }
  [[nodiscard]] const TrackingOptions& options() const noexcept { return options_; }

 private:
  const RigDescription& rig_;
  Mechanism mechanism_;
  TrackingOptions options_;
  JointAngles x_{};   ///< the command
  JointAngles v_{};   ///< its speed
  JointAngles r_{};   ///< the (extrapolated) target
  JointAngles rv_{};  ///< the target's filtered speed
  TrackIk ik_;
  bool has_target_ = false;
  bool has_speed_ = false;  ///< rv_ is estimated from two samples
  double extrapolated_s_ = 0.0;
};

}  // namespace swingspin
