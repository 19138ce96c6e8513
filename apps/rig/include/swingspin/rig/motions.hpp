// The scripted motions the simulated rig performs (simulated_source.hpp):
// sequences (apps/sequence), never text inside the program. The built-in
// names are the shipped sequences (sequences/, data.hpp): "codman"
// (codman.seq: Codman's paradox), "circumduction" (circumduction.seq: the
// elbow round a cone in front), "flexion" (flexion.seq: forward flexion to
// 90 deg and back); "still" holds the arm hanging. Any other name is taken
// as a sequence file's path.
//
// The simulated person's movements for `swingspin calibrate` are built here
// as steps of the sequence library: the reference pose (arm hanging: home,
// held 0.3 s), and the functional flexion (a swing of 90 deg about the
// thorax's Z axis, held 0.2 s, then home, held 0.3 s so that the servos
// settle before the movement counts as done).
//
// Threading: pure functions (they read files and allocate).
#pragma once

#include <string>
#include <string_view>

#include "swingspin/core/result.hpp"
#include "swingspin/core/rotation.hpp"
#include "swingspin/rig/source.hpp"
#include "swingspin/sequence/sequence.hpp"

namespace swingspin::rig {

/// The built-in motions' names, for messages and help texts.
inline constexpr std::string_view kBuiltInMotions = "codman, circumduction, flexion, still";

/// The motion `name` as a sequence whose relative steps start at `start`.
/// Errors: not_found naming --motion and the built-in names when `name` is
/// neither a built-in motion nor a readable file; the sequence file's own
/// errors (file:line).
Result<sequence::Sequence> load_motion(const std::string& name, const Rotation& start);

/// What the simulated rig performs for `action` (see the top), from the
/// commanded pose `start`.
sequence::Sequence calibration_motion(RigAction action, const Rotation& start);

}  // namespace swingspin::rig
