// Playback of a recorded movement on the model (`swingspin drive
// --recording FILE.csv`): the recording's q_thorax_humerus, calibrated as
// it was recorded, becomes a plan the controller runs like any other, made
// and checked whole before anything moves.
//
// 1. The joints: each row's orientation by track_ik (core/tracking.hpp),
//    continuous from the row before (the first from where the model
//    stands); a row out of the model's reach gets the nearest reachable
//    pose, and the runs of such rows are reported with the largest angle
//    from that pose to the recorded one (ClampedSpan).
// 2. The pace: the joint path, parameterised by the recording's own time
//    s, is timed with s(t) as fast as the recorded pace times `speed`
//    allows, and slower where the joints' limits demand it: with the
//    squared rate x = (ds/dt)^2 at every row, each joint's speed |dq/ds|
//    sqrt(x), its acceleration from the path's turn at the row (the change
//    of dq/ds, spread over the half rows on either side, or seen within one
//    control period where that is shorter) and from the change of rate
//    (|dq/ds| d2s/dt2) are kept within limit_fraction of its limits (half
//    of the acceleration budget for the turn, half for the change of
//    rate), with forward and backward passes from rest at the first row to
//    rest at the last (the phase-plane method the planner uses,
//    core/planner.hpp). The runs of rows where the rate falls below
//    report_below times the asked speed are reported (SlowedSpan: "slowed
//    to 0.6x between 3.2 s and 4.1 s").
// 3. The samples: one per control period along s(t), the joints
//    interpolated linearly between the rows; where a sample still breaks a
//    limit (finite differences), the rate around it is lowered and the
//    path timed again (bounded); then plan_from_samples checks every
//    sample against the full limits once more.
// Before the playback, a rest-to-rest joint move (plan_joint_move) brings
// the model from where it stands to the first row's joints.
//
// Threading: pure functions; they allocate (setup-time, never on a tick).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "swingspin/core/planner.hpp"
#include "swingspin/core/result.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/core/rotation.hpp"
#include "swingspin/readout_io/recording.hpp"

namespace swingspin::rig {

/// One recorded pose (a row of a recording through its readout).
struct PlaybackPose {
  double t_s = 0.0;
  Rotation q_thorax_humerus = Rotation::identity();
  std::size_t line = 0;  ///< the file line (0: not from a file)
};

struct PlaybackOptions {
  double speed = 1.0;              ///< times the recorded pace, (0, 100]
  double period_s = 0.01;          ///< the control period
  double limit_fraction = 0.9;     ///< of each joint's limits, (0, 1]
  double report_below = 0.95;      ///< slowed below this share of `speed`: reported
  double max_duration_s = 3600.0;  ///< a longer playback is refused
};

/// Rows played slower than asked: times are the recording's, from its
/// first row.
struct SlowedSpan {
  double from_s = 0.0;
  double to_s = 0.0;
  double pace = 1.0;       ///< the lowest rate there, times the recorded pace
  bool from_rest = false;  ///< the span starts at the first row (the start from rest)
  bool to_rest = false;    ///< the span ends at the last row (the stop at rest)
};

/// Rows out of the model's reach, played at the nearest reachable pose.
struct ClampedSpan {
  double from_s = 0.0;
  double to_s = 0.0;
  double max_distance_rad = 0.0;  ///< the largest angle to the recorded pose
  std::size_t first_line = 0;
};

struct PlaybackPlan {
  Plan approach;  ///< from where the model stands to the first row, rest to rest
  Plan playback;  ///< the recording, one sample per control period
  std::vector<SlowedSpan> slowed;
  std::vector<ClampedSpan> clamped;
  double recorded_s = 0.0;  ///< the recording's span, last row minus first
  /// Rows near a singular pose solved by the damped IK step, and the
  /// largest orientation error it accepted there.
  std::size_t damped_rows = 0;
  double max_damped_error_rad = 0.0;
  /// The rows' joint angles (track_ik), for reports and tests.
  std::vector<JointAngles> row_angles_rad;
};

/// Plans the playback of `poses` from `start_rad` (see the top). `name`
/// names the recording in errors ("rec.csv:12: ..."). Errors: out_of_range
/// for fewer than two rows, a row whose time is not after the row
/// before's, bad options, or a playback longer than max_duration_s;
/// planning errors of the approach and the final check.
Result<PlaybackPlan> plan_playback(const RigDescription& rig, const JointAngles& start_rad,
                                   const std::vector<PlaybackPose>& poses,
                                   const PlaybackOptions& options, const std::string& name);

/// The recording's rows through the readout, calibrated as recorded (the
/// header's mounting; without one, `rig`'s nominal mounting, uncalibrated,
/// as `swingspin replay` does): their q_thorax_humerus, time and line.
std::vector<PlaybackPose> recording_poses(const readout_io::Recording& recording,
                                          const RigDescription& rig);

/// "slowed to 0.60x between 3.20 s and 4.10 s" (and "(from rest)", "(to
/// rest)").
std::string slowed_text(const SlowedSpan& span);
/// "out of reach between 3.20 s and 4.10 s: clamped to the nearest
/// reachable pose, at most 12.3 deg from the recorded one".
std::string clamped_text(const ClampedSpan& span);

}  // namespace swingspin::rig
