#include "swingspin/core/readout.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "swingspin/core/angles.hpp"
#include "swingspin/core/isb.hpp"

namespace swingspin {

std::string_view to_string(IsbSingularity s) noexcept {
  switch (s) {
    case IsbSingularity::none:
      return "none";
    case IsbSingularity::arm_at_side:
      return "arm_at_side";
    case IsbSingularity::arm_overhead:
      return "arm_overhead";
  }
  return "unknown";
}

std::string_view to_string(ThoraxSource s) noexcept {
  switch (s) {
    case ThoraxSource::calibration:
      return "calibration";
    case ThoraxSource::thorax_sensor:
      return "thorax_sensor";
    case ThoraxSource::held_thorax:
      return "held_thorax";
  }
  return "unknown";
}

HumerothoracicAngles humerothoracic_angles(const Rotation& q_thorax_humerus,
                                           double singular_tolerance_rad,
                                           std::optional<double> plane_hint_rad) noexcept {
  // R = Ry(a) Rx(b) Ry(c): R11 = cos b, (R01, R21) = sin b (sin a, cos a),
  // R00 + R22 = cos(a + c)(1 + cos b), R02 - R20 = sin(a + c)(1 + cos b),
  // R00 - R22 = cos(c - a)(1 - cos b), R02 + R20 = sin(c - a)(1 - cos b).
  const Eigen::Matrix3d r = q_thorax_humerus.matrix();
  HumerothoracicAngles out;
  out.elevation_rad = std::atan2(std::hypot(r(0, 1), r(2, 1)), r(1, 1));
  out.raw_b_rad = -out.elevation_rad;
  const double side_sum = std::atan2(r(0, 2) - r(2, 0), r(0, 0) + r(2, 2));
  const double overhead_difference = std::atan2(r(0, 2) + r(2, 0), r(0, 0) - r(2, 2));
  const bool upper = out.elevation_rad > 0.5 * std::numbers::pi;
  out.defined_rad = upper ? overhead_difference : side_sum;
  // Below ISB's own singular tolerance isb_from_rotation would split on its
  // own convention: never go under it.
  const double tolerance = std::max(singular_tolerance_rad, kIsbSingularTolerance);
  if (out.elevation_rad <= tolerance || out.elevation_rad >= std::numbers::pi - tolerance) {
    out.singularity = upper ? IsbSingularity::arm_overhead : IsbSingularity::arm_at_side;
    out.plane_rad = wrap_angle_rad(plane_hint_rad.value_or(0.0));
    out.axial_rad = upper ? wrap_angle_rad(overhead_difference + out.plane_rad)
                          : wrap_angle_rad(side_sum - out.plane_rad);
    return out;
  }
  const IsbAngles isb = isb_from_rotation(q_thorax_humerus);
  out.plane_rad = isb.plane_rad;
  out.axial_rad = isb.axial_rad;
  return out;
}

AnatomicalReadout anatomical_readout(const Rotation& q_thorax_humerus,
                                     const AnatomicalOptions& options) noexcept {
  AnatomicalReadout out;
  out.q_thorax_humerus = q_thorax_humerus.canonical();
  out.axes_thorax = out.q_thorax_humerus.matrix();
  const double tolerance = options.singular_tolerance_rad;
  out.isb = humerothoracic_angles(q_thorax_humerus, tolerance, options.plane_hint_rad);

  const Rotation from_reference = q_thorax_humerus * options.q_thorax_humerus_reference.inverse();
  const Eigen::Vector3d long_axis_reference =
      options.q_thorax_humerus_reference * Eigen::Vector3d::UnitY();
  if (auto s = decompose(from_reference, long_axis_reference)) {
    out.swing_spin.swing_rad = s->swing_angle_rad;
    out.swing_spin.swing_axis_thorax = s->swing_axis;
    out.swing_spin.spin_rad = s->spin_angle_rad;
    out.swing_spin.spin_defined = s->swing_angle_rad < std::numbers::pi - tolerance;
    if (!out.swing_spin.spin_defined) {
      // Near a half-turn swing the swing is still the angle the long axis
      // moved (well conditioned there); only the spin and the swing's axis
      // are undefined (the long axis can have got there about any
      // perpendicular axis).
      out.swing_spin.spin_rad = 0.0;
      out.swing_spin.swing_axis_thorax.reset();
    }
    out.swing_spin.kind = classify(*s);
  }

  const Eigen::Vector3d long_axis = out.axes_thorax.col(1);
  const Eigen::Vector3d elbow = -long_axis;
  out.globe.long_axis_thorax = long_axis;
  out.globe.elevation_rad = std::atan2(std::hypot(elbow.x(), elbow.z()), -elbow.y());
  out.globe.plane_defined =
      out.globe.elevation_rad > tolerance && out.globe.elevation_rad < std::numbers::pi - tolerance;
  out.globe.plane_rad = out.globe.plane_defined ? std::atan2(elbow.x(), elbow.z()) : 0.0;

  const Rotation helical = from_reference.canonical();
  out.helical.angle_rad = helical.angle_rad();
  out.helical.axis_thorax = helical.axis();
  return out;
}

Rotation thorax_humerus(const Rotation& q_world_imu,
                        const std::optional<Rotation>& q_world_thorax_imu,
                        const SensorMounting& mounting) noexcept {
  const Rotation q_world_thorax =
      mounting.q_thorax_thorax_imu && q_world_thorax_imu
          ? *q_world_thorax_imu * mounting.q_thorax_thorax_imu->inverse()
          : mounting.q_world_thorax;
  return q_world_thorax.inverse() * q_world_imu * mounting.q_humerus_imu.inverse();
}

ReadoutPipeline::ReadoutPipeline(const SensorMounting& nominal,
                                 double singular_tolerance_rad) noexcept
    : nominal_(nominal), mounting_(nominal), singular_tolerance_rad_(singular_tolerance_rad) {}

void ReadoutPipeline::set_calibration(const SegmentCalibration& calibration) noexcept {
  set_mounting(calibration.mounting);
}

void ReadoutPipeline::set_mounting(const SensorMounting& mounting) noexcept {
  mounting_ = mounting;
  calibrated_ = true;
  last_plane_rad_.reset();
  last_q_world_thorax_.reset();
}

void ReadoutPipeline::clear_calibration() noexcept {
  mounting_ = nominal_;
  calibrated_ = false;
  last_plane_rad_.reset();
  last_q_world_thorax_.reset();
}

AnatomicalReadout ReadoutPipeline::update(const ReadoutInput& input) noexcept {
  Rotation q_world_thorax = mounting_.q_world_thorax;
  ThoraxSource source = ThoraxSource::calibration;
  if (mounting_.q_thorax_thorax_imu) {
    if (input.q_world_thorax_imu) {
      q_world_thorax = *input.q_world_thorax_imu * mounting_.q_thorax_thorax_imu->inverse();
      last_q_world_thorax_ = q_world_thorax;
      source = ThoraxSource::thorax_sensor;
    } else if (last_q_world_thorax_) {
      q_world_thorax = *last_q_world_thorax_;
      source = ThoraxSource::held_thorax;
    }
  }
  const Rotation q_thorax_humerus =
      q_world_thorax.inverse() * input.q_world_imu * mounting_.q_humerus_imu.inverse();
  AnatomicalOptions options;
  options.singular_tolerance_rad = singular_tolerance_rad_;
  options.plane_hint_rad = last_plane_rad_;
  options.q_thorax_humerus_reference = mounting_.q_thorax_humerus_reference;
  AnatomicalReadout out = anatomical_readout(q_thorax_humerus, options);
  out.t_s = input.t_s;
  out.calibrated = calibrated_;
  out.thorax_source = source;
  if (out.isb.singularity == IsbSingularity::none) {
    last_plane_rad_ = out.isb.plane_rad;
  }
  return out;
}

}  // namespace swingspin
