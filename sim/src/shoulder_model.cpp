#include "swingspin/sim/shoulder_model.hpp"

namespace swingspin::sim {

ShoulderModel::ShoulderModel(const SimServoBus& bus) noexcept
    : bus_(bus), mechanism_(mechanism_of(bus.rig())) {}

JointAngles ShoulderModel::angles_of(const ServoBus::Units& units) const noexcept {
  const RigDescription& rig = bus_.rig();
  JointAngles angles{};
  for (std::size_t i = 0; i < 3; ++i) {
    angles[i] = rig.joints[i].servo.to_angle_rad(units[i]);
  }
  return angles;
}

FramedVector ShoulderModel::framed(const Rotation& q_thorax_humerus) const noexcept {
  const Eigen::Matrix3d m = q_thorax_humerus.matrix();
  FramedVector fv;
  fv.L = Eigen::Vector3d::Zero();
  fv.E = -bus_.rig().humerus_length_m * m.col(1);
  fv.F = Frame{m.col(0), m.col(1), m.col(2)};
  return fv;
}

JointAngles ShoulderModel::joint_angles_rad() const noexcept {
  return angles_of(bus_.actual_units());
}

Rotation ShoulderModel::q_thorax_humerus() const noexcept {
  return forward_kinematics(mechanism_, joint_angles_rad());
}

FramedVector ShoulderModel::humerus() const noexcept {
  return framed(q_thorax_humerus());
}

JointAngles ShoulderModel::joint_angles_rad_at(double t_s) const noexcept {
  return angles_of(bus_.actual_units_at(t_s));
}

Rotation ShoulderModel::q_thorax_humerus_at(double t_s) const noexcept {
  return forward_kinematics(mechanism_, joint_angles_rad_at(t_s));
}

FramedVector ShoulderModel::humerus_at(double t_s) const noexcept {
  return framed(q_thorax_humerus_at(t_s));
}

}  // namespace swingspin::sim
