// ShoulderModel: where the simulated rig's humerus really is. It reads the
// servos' true positions from a SimServoBus, turns them into joint angles
// by the inverse of each joint's servo mapping (ServoMapping::to_angle_rad),
// and the humerus orientation by the mechanism's forward kinematics
// (core's forward_kinematics: q_thorax_humerus = R(w1, t1) R(w2, t2)
// R(w3, t3) q_thorax_humerus_zero).
//
// The thorax stands still: thorax coordinates are the model's world.
//
// Threading and execution context: as the bus it reads (single-threaded;
// every member noexcept, allocation-free, real-time safe). Lifetime: the
// bus must outlive the model; the rig is the bus's (SimServoBus::rig()).
#pragma once

#include "swingspin/core/framed_vector.hpp"
#include "swingspin/core/kinematics.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/core/rotation.hpp"
#include "swingspin/sim/sim_servo_bus.hpp"

namespace swingspin::sim {

class ShoulderModel {
 public:
  /// Precondition: the bus was made by SimServoBus::create (its rig is
  /// checked).
  explicit ShoulderModel(const SimServoBus& bus) noexcept;

  /// The true joint angles now, radians, from the thorax outwards.
  [[nodiscard]] JointAngles joint_angles_rad() const noexcept;
  /// The humerus orientation now: humerus coordinates -> thorax.
  [[nodiscard]] Rotation q_thorax_humerus() const noexcept;
  /// The humerus now as a framed vector in thorax coordinates: L = 0 at the
  /// glenohumeral centre, E from the centre to the elbow (the humerus's -Y
  /// times humerus_length_m), frame F1, F2, F3 = the humerus X, Y, Z axes.
  [[nodiscard]] FramedVector humerus() const noexcept;

  /// The same at an earlier time (see SimServoBus::actual_units_at for the
  /// range that can be looked back on).
  [[nodiscard]] JointAngles joint_angles_rad_at(double t_s) const noexcept;
  [[nodiscard]] Rotation q_thorax_humerus_at(double t_s) const noexcept;
  [[nodiscard]] FramedVector humerus_at(double t_s) const noexcept;

  [[nodiscard]] const Mechanism& mechanism() const noexcept { return mechanism_; }
  [[nodiscard]] const RigDescription& rig() const noexcept { return bus_.rig(); }
  [[nodiscard]] const SimServoBus& bus() const noexcept { return bus_; }

 private:
  [[nodiscard]] JointAngles angles_of(const ServoBus::Units& units) const noexcept;
  [[nodiscard]] FramedVector framed(const Rotation& q_thorax_humerus) const noexcept;

  const SimServoBus& bus_;
  Mechanism mechanism_;
};

}  // namespace swingspin::sim
