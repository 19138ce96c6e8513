// Rig files: the TOML description of a physical shoulder model, parsed into
// a checked RigDescription. The schema (every key, its unit and default) is
// rigs/README.md; the shipped rigs are rigs/gimbal_yxy.toml (the reference
// teaching model) and rigs/flexion_abduction_zxy.toml.
//
// Units at this edge are degrees and seconds (`min_deg`, `max_speed_deg_s`);
// the description holds radians. Quaternions in a file are [w, x, y, z].
//
// Errors. Every message names the file, the line and the key, as
// "rigs/x.toml:23: joint[2].servo.max: must be above servo.min (500 us), got
// 400 us"; joints are numbered from 1 in the order of their [[joint]]
// tables. Codes:
//  - parse: TOML syntax, a missing or unknown key (typos never pass), a
//    value of the wrong type, the wrong number of [[joint]] tables or of
//    vector components, conflicting keys (two sensor mountings);
//  - non_finite: nan or inf where a number is needed;
//  - out_of_range: a value outside its allowed range or set (limits, bus
//    names, channels, servo ranges that do not cover the joint limits,
//    the physical ranges of per_deg, speeds and accelerations); a file over
//    1 MiB (refused unread), a key of more than 8 parts or values nested
//    more than 16 deep (refused before the TOML parser; rigs/README.md,
//    "Size and nesting");
//  - zero_length: a zero axis; coplanar_frame: adjacent parallel joint axes
//    or a coplanar humerus frame; not_rotation: a humerus frame that is not
//    orthonormal; reflection: a left-handed one; not_unit: a sensor
//    quaternion that is not unit; duplicate_name: two joints with one name
//    or one servo address;
//  - not_found: load_rig_file of a path that does not exist or cannot be
//    read;
//  - and check_rig's, prefixed with the file name (a last safety net: the
//    parser's own checks, with their lines, come first).
//
// Threading: the functions are re-entrant; they allocate and are not for
// the real-time path (load a rig once, before the loop starts).
#pragma once

#include <string>
#include <string_view>

#include "swingspin/core/result.hpp"
#include "swingspin/core/rig.hpp"

namespace swingspin::rigfile {

/// Reads and parses the rig file at `path` (messages name `path`).
Result<RigDescription> load_rig_file(const std::string& path);

/// Parses rig-file text; `source_name` is the file name used in messages.
Result<RigDescription> parse_rig(std::string_view toml_text, const std::string& source_name);

/// The default rig's path: $SWINGSPIN_RIG when set and non-empty; else
/// gimbal_yxy.toml in ../share/swingspin/rigs next to the running
/// executable (the installed layout) when it exists; else the source tree's
/// rigs/gimbal_yxy.toml (compiled in). The file is not opened here.
std::string default_rig_path();

}  // namespace swingspin::rigfile
