// Writing a joint's servo calibration back into a rig file, as a builder
// does when first assembling the model (swingspin jog): the `zero` and
// `direction` of one [joint.servo] table (and, when the servo no longer
// reaches them, the joint's `min_deg` / `max_deg`) are replaced in the file's text,
// where the TOML parser found their values (so a table header inside a
// multi-line string is never taken for one), everything else (comments,
// layout, other keys) is kept byte for byte. The new zero is written as
// the shortest text that reads back to the same number.
// The result is parsed again before it replaces the file, and the file is
// replaced atomically (write beside it, then rename), so a failed edit
// loses nothing.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "swingspin/core/result.hpp"

namespace swingspin::rigfile {

struct ServoCalibration {
  double zero_units = 0.0;
  int direction = 1;  ///< +1 or -1
};

/// New joint limits (the [[joint]] table's min_deg / max_deg), when the
/// servo no longer reaches the old ones under a new zero or direction;
/// absent: the file's are kept.
struct JointLimitsEdit {
  std::optional<double> min_deg;
  std::optional<double> max_deg;
};

/// The text with joint `joint_index`'s (0-based, in [[joint]] order)
/// servo.zero and servo.direction replaced (and min_deg / max_deg when
/// given). Errors (parse, out_of_range)
/// name the source and say which table or key is missing; the edited text
/// must still be a valid rig file (check_rig's rules: the joint limits
/// must map inside the servo range).
Result<std::string> edit_servo_calibration(std::string_view text, const std::string& source_name,
                                           std::size_t joint_index, const ServoCalibration& c,
                                           const JointLimitsEdit& limits = {});

/// Reads `path`, edits it as above and replaces it atomically.
Status write_servo_calibration(const std::string& path, std::size_t joint_index,
                               const ServoCalibration& c, const JointLimitsEdit& limits = {});

}  // namespace swingspin::rigfile
