// The readout of a sample source: the mounting it starts from, the pipeline
// calibrated from a calibration file, and the sample in the JSON every
// consumer reads (swingspin/json/sample_json.hpp).
//
// Threading: pure functions (they allocate).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "swingspin/core/readout.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/json/sample_json.hpp"
#include "swingspin/readout_io/calibration_file.hpp"
#include "swingspin/readout_io/recording.hpp"
#include "swingspin/rig/source.hpp"

namespace swingspin::rig {

/// The mounting used uncalibrated: the rig's q_humerus_imu, the world's
/// vertical as the thorax's (nominal_world_thorax), and with a sternum
/// sensor the simulated one's nominal mounting (identity).
SensorMounting nominal_mounting(const RigDescription& rig, const Eigen::Vector3d& up_world,
                                bool thorax_sensor);

/// The angles as displayed and recorded.
readout_io::RecordedAngles displayed_angles(const AnatomicalReadout& r);

/// A source's readout pipeline, and what to tell a person about it.
struct ReadoutSetup {
  ReadoutPipeline pipeline;
  /// "calibrated from FILE (CREATED, heading: ...)" or "UNCALIBRATED: ...".
  std::string calibration_text;
  /// A calibration made in another world (up_world), or for two sensors
  /// when the source has one: the readout runs, but a person should know.
  std::vector<std::string> warnings;
};

/// The pipeline for `source` on `rig`: its nominal mounting, calibrated by
/// `calibration` (read from `calibration_path`) when given.
ReadoutSetup readout_setup(const RigDescription& rig, const SampleSource& source,
                           const std::optional<readout_io::CalibrationFile>& calibration,
                           const std::string& calibration_path);

/// A recording's pipeline, as the readout that made it ran: the header's
/// mounting, calibrated when the header names a calibration, else as the
/// nominal one; a header without a mounting takes `fallback_rig`'s nominal
/// mounting in a Y-up world (the caller loads it only then: needs_rig()).
ReadoutSetup replay_setup(const readout_io::RecordingHeader& header, bool thorax_sensor,
                          const RigDescription* fallback_rig);
/// Whether replay_setup needs a rig for this header.
[[nodiscard]] inline bool replay_needs_rig(const readout_io::RecordingHeader& header) {
  return !header.mounting.has_value();
}

/// What the sample JSON carries besides the readout: the source (its kind
/// and description), staleness (the sample's or the status's), the age at
/// the status's now, the sensors' orientations, the raw sample, the truth
/// and the recorded angles where the sample has them.
json::SampleInfo sample_info(const SourceSample& sample, const SourceStatus& status,
                             SourceKind kind, const std::string& description);

/// The sample's JSON object (schema 2, docs/JSON.md), at the sample's time.
nlohmann::json sample_json(const SourceSample& sample, const AnatomicalReadout& readout,
                           const SourceStatus& status, SourceKind kind,
                           const std::string& description);

}  // namespace swingspin::rig
