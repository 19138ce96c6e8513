// Calibration files: a SegmentCalibration (core/segment_calibration.hpp)
// saved as TOML and loaded back, for `swingspin calibrate` and `readout`.
//
// The format (version 1), every quaternion [w, x, y, z], angles in degrees:
//
//   # swingspin segment calibration
//   [calibration]
//   format = 1
//   created_utc = "2025-01-31T12:00:00Z"   # wall-clock time of the calibration
//   pose = "arm hanging at the side, palm facing in"
//   heading_source = "flexion_axis"        # humerus_nominal_mounting | thorax_nominal_mounting |
//   flexion_axis up_world = [0.0, 1.0, 0.0] t_start_s = 12.5                       # the static
//   window, sensor clock t_end_s = 14.5
//
//   [mounting]
//   q_humerus_imu = [w, x, y, z]
//   q_thorax_thorax_imu = [w, x, y, z]     # only with a sternum sensor
//   q_world_thorax = [w, x, y, z]
//   q_thorax_humerus_reference = [w, x, y, z]
//
//   [static]
//   q_world_imu = [w, x, y, z]
//   q_world_thorax_imu = [w, x, y, z]      # only with a sternum sensor
//   samples = 200
//   duration_s = 2.0
//   rms_deviation_deg = 0.3
//   max_deviation_deg = 0.9
//   thorax_rms_deviation_deg = 0.2         # only with a sternum sensor
//   thorax_max_deviation_deg = 0.6
//
//   [flexion]                              # only after the functional refinement
//   axis_imu = [x, y, z]
//   samples = 300
//   range_deg = 85.0
//   axis_residual_rms_deg = 0.4
//   axis_tilt_deg = 0.8
//   heading_change_deg = -9.7
//
// Numbers are written with 17 significant digits (they load back to the
// bit). A quaternion is accepted when its norm is within 1e-6 of 1 (a
// person may type one with six decimals) and renormalised.
//
// Pose names and created_utc are any text: written as TOML strings with
// every control character escaped (a byte that is not UTF-8 becomes
// U+FFFD), so whatever loads is written back in a form that loads. A file
// over 1 MiB, a key of more than 8 parts or values nested more than 16 deep
// are refused (out_of_range) before the TOML parser sees them.
//
// Errors name the file, the line and the key ("cal.toml:7: mounting.
// q_humerus_imu: not a unit quaternion (norm 1.2)"): parse (syntax, missing
// or unknown key, wrong type, format other than 1), non_finite, not_unit,
// zero_length (up_world), not_found (unknown heading source; a file that
// does not exist), io (cannot write).
//
// Threading: re-entrant; allocates; not for the real-time path.
#pragma once

#include <string>
#include <string_view>

#include "swingspin/core/result.hpp"
#include "swingspin/core/segment_calibration.hpp"

namespace swingspin::readout_io {

inline constexpr int kCalibrationFormat = 1;

struct CalibrationFile {
  SegmentCalibration calibration;
  std::string created_utc;  ///< as written; may be empty
};

/// The file's text.
std::string format_calibration(const SegmentCalibration& calibration, std::string_view created_utc);
/// Writes the file (to `path`.tmp, then renamed over `path`, so a reader
/// never sees half a file). io on failure, naming the path.
Status save_calibration(const std::string& path, const SegmentCalibration& calibration,
                        std::string_view created_utc);
/// Parses file text; `source_name` is the name used in messages.
Result<CalibrationFile> parse_calibration(std::string_view text, const std::string& source_name);
Result<CalibrationFile> load_calibration(const std::string& path);

/// The wall-clock time now as ISO 8601 UTC, "YYYY-MM-DDTHH:MM:SSZ".
std::string utc_timestamp_now();

}  // namespace swingspin::readout_io
