// Writing a joint's servo calibration back into a rig file, as a builder
// does when first assembling the model (swingspin jog): the `zero` and
// `direction` of one [joint.servo] table are replaced in the file's text,
// where the TOML parser found their values (so a table header inside a
// multi-line string is never taken for one), everything else (comments,
// layout, other keys) is kept byte for byte. The new zero is written as
// the shortest text that reads back to the same number.
// The result is parsed again before it replaces the file, and the file is
// replaced atomically (write beside it, then rename), so a failed edit
// loses nothing.
#pragma once

#include <string>
#include <string_view>

#include "swingspin/core/result.hpp"

namespace swingspin::rigfile {

struct ServoCalibration {
  double zero_units = 0.0;
  int direction = 1;  ///< +1 or -1
};

/// The text with joint `joint_index`'s (0-based, in [[joint]] order)
/// servo.zero and servo.direction replaced. Errors (parse, out_of_range)
/// name the source and say which table or key is missing; the edited text
/// must still be a valid rig file (check_rig's rules: the joint limits
/// must map inside the servo range).
Result<std::string> edit_servo_calibration(std::string_view text, const std::string& source_name,
                                           std::size_t joint_index, const ServoCalibration& c);

/// Reads `path`, edits it as above and replaces it atomically.
Status write_servo_calibration(const std::string& path, std::size_t joint_index,
                               const ServoCalibration& c);

}  // namespace swingspin::rigfile
