#include "swingspin/rig/readout.hpp"

#include <algorithm>

#include "swingspin/rig/text.hpp"

namespace swingspin::rig {
namespace {

std::string vec_words(const Eigen::Vector3d& v) {
  return format("[%g, %g, %g]", v.x(), v.y(), v.z());
}

}  // namespace

SensorMounting nominal_mounting(const RigDescription& rig, const Eigen::Vector3d& up_world,
                                bool thorax_sensor) {
  SensorMounting m;
  m.q_humerus_imu = rig.q_humerus_imu;
  m.q_world_thorax = nominal_world_thorax(up_world);
  if (thorax_sensor) {
    m.q_thorax_thorax_imu = Rotation::identity();
  }
  return m;
}

readout_io::RecordedAngles displayed_angles(const AnatomicalReadout& r) {
  return {r.isb.plane_rad, r.isb.elevation_rad, r.isb.axial_rad, r.swing_spin.swing_rad,
          r.swing_spin.spin_rad};
}

ReadoutSetup readout_setup(const RigDescription& rig, const SampleSource& source,
                           const std::optional<readout_io::CalibrationFile>& calibration,
                           const std::string& calibration_path) {
  ReadoutSetup setup{
      ReadoutPipeline(nominal_mounting(rig, source.up_world(), source.has_thorax_sensor())),
      {},
      {}};
  if (!calibration) {
    setup.calibration_text = "UNCALIBRATED: the nominal mounting of rig " + rig.name +
                             ", the world's vertical as the thorax's (run `swingspin calibrate`)";
    return setup;
  }
  const SegmentCalibration& c = calibration->calibration;
  setup.pipeline.set_calibration(c);
  setup.calibration_text =
      "calibrated from " + calibration_path + " (" +
      (calibration->created_utc.empty() ? "" : calibration->created_utc + ", ") +
      "heading: " + std::string(to_string(c.heading_source)) + ")";
  if (!c.up_world.normalized().isApprox(source.up_world(), 1e-6)) {
    setup.warnings.push_back(calibration_path + " was made with the world's up along " +
                             vec_words(c.up_world) + ", but this sensor's world has it along " +
                             vec_words(source.up_world()) + " (see --world-up)");
  }
  if (c.mounting.q_thorax_thorax_imu && !source.has_thorax_sensor()) {
    setup.warnings.push_back(calibration_path +
                             " is for two sensors, but this source has no sternum sensor: the "
                             "thorax is taken to stand as it stood at calibration");
  }
  return setup;
}

ReadoutSetup replay_setup(const readout_io::RecordingHeader& header, bool thorax_sensor,
                          const RigDescription* fallback_rig) {
  if (header.mounting && !header.calibration.empty()) {
    ReadoutSetup setup{ReadoutPipeline(*header.mounting),
                       "calibrated from " + header.calibration + " (as recorded)",
                       {}};
    setup.pipeline.set_mounting(*header.mounting);
    return setup;
  }
  if (header.mounting) {
    return {ReadoutPipeline(*header.mounting),
            "UNCALIBRATED (as recorded): the nominal mounting the readout used",
            {}};
  }
  const RigDescription rig = fallback_rig != nullptr ? *fallback_rig : RigDescription{};
  return {ReadoutPipeline(nominal_mounting(rig, Eigen::Vector3d::UnitY(), thorax_sensor)),
          "UNCALIBRATED: the recording names no mounting; the nominal mounting of rig " + rig.name +
              ", world Y up",
          {}};
}

json::SampleInfo sample_info(const SourceSample& s, const SourceStatus& status, SourceKind kind,
                             const std::string& description) {
  json::SampleInfo info;
  info.source = std::string(to_string(kind));
  info.source_description = description;
  info.stale = s.stale || status.stale;
  info.age_s = std::max(0.0, status.now_s - s.t_s);
  info.sensor_calibration = s.sensor_calibration;
  info.q_world_imu = s.q_world_imu;
  info.q_world_thorax_imu = s.q_world_thorax_imu;
  info.raw = s.raw;
  info.truth_q_thorax_humerus = s.truth_q_thorax_humerus;
  info.recorded = s.recorded_angles;
  return info;
}

nlohmann::json sample_json(const SourceSample& s, const AnatomicalReadout& r,
                           const SourceStatus& status, SourceKind kind,
                           const std::string& description) {
  return json::sample_json(s.t_s, r, sample_info(s, status, kind, description));
}

}  // namespace swingspin::rig
