// The readout sample: one JSON object per reading of the humerus relative
// to the thorax, the same for every producer and every consumer (schema 2,
// docs/JSON.md): `swingspin readout --json` and `replay --json` write one a
// line, the browser view streams one per Server-Sent Event (`readout --web`,
// `replay --web`, `demo --web`).
//
// Always present: schema, t_s, source, source_description, stale, age_s,
// sensor_calibration (null when the producer has none), calibrated,
// thorax_source, q_thorax_humerus, humerus_axes_thorax, isb, swing_spin,
// globe, helical. Present when the producer knows them: q_world_imu,
// q_world_thorax_imu, q_world_thorax, raw, truth, recorded.
//
// Threading: pure function (allocates; never on the control tick).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "swingspin/core/ahrs.hpp"
#include "swingspin/core/readout.hpp"
#include "swingspin/core/rotation.hpp"
#include "swingspin/readout_io/recording.hpp"

namespace swingspin::json {

/// The schema of the sample and of the reports (docs/JSON.md says what
/// changed from one to the next).
inline constexpr int kSchema = 2;

/// What a producer knows about a reading besides the readout itself.
struct SampleInfo {
  /// What produced it, for programs: "simulated" (the simulated rig's
  /// sensor), "bno055", "hid", "bridge", "replay", or "rig" (the rig's own
  /// pose: the demo).
  std::string source = "rig";
  /// The same for a person: "simulated rig", "BNO055 on /dev/ttyUSB0".
  std::string source_description;
  /// The producer knows the reading is old (its sensor went quiet and the
  /// last value is held).
  bool stale = false;
  /// Seconds from the reading to the producer's now (>= 0).
  double age_s = 0.0;
  /// The sensor's own calibration status, 0..3, where it reports one.
  std::optional<std::uint8_t> sensor_calibration;
  /// The sensors' orientations: sensor coordinates -> the sensor's world.
  std::optional<Rotation> q_world_imu;
  std::optional<Rotation> q_world_thorax_imu;
  /// The thorax in the sensors' world, when the producer knows it.
  std::optional<Rotation> q_world_thorax;
  /// The raw sample the orientation was fused from.
  std::optional<RawImuSample> raw;
  /// The simulated rig's true pose when the sample was measured.
  std::optional<Rotation> truth_q_thorax_humerus;
  /// A replay: the angles as they were recorded.
  std::optional<readout_io::RecordedAngles> recorded;
};

/// The sample of one readout at the producer's time `t_s` (which may differ
/// from readout.t_s, the sensor's).
nlohmann::json sample_json(double t_s, const AnatomicalReadout& readout, const SampleInfo& info);

}  // namespace swingspin::json
