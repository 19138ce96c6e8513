// A lesson planned whole: every move of a sequence (or of the demo) is
// planned from the pose the move before it ends at and checked (the target
// reachable within the joint limits, every sample of the path within the
// joints' limits, speeds and accelerations) before the first one moves.
// `drive`, `drive --check`, `demo` and `demo --check` use it; a move that
// cannot run is refused with the line it came from, the target in ISB
// degrees, the joint and the rig-file key that stops it, and what would
// work (the nearest reachable pose in ISB degrees, another mode, the limit
// to widen).
//
// Besides the plan, each move carries the facts a teacher is shown before
// it runs (MoveFacts): its duration, its peak joint speeds against the
// limits, its reconfigurations (aligned joints turning together at a
// singular pose, the arm not moving), its passes near a singular pose, and
// whether its joints travel far more than the arm turns (near the hanging
// pose a gimbal swings two joints about 90 deg for a turn of a degree or
// two): such a move is announced before it starts.
//
// Threading: pure functions over their arguments; they allocate (plans).
// Setup-time, never on the tick path.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "swingspin/core/planner.hpp"
#include "swingspin/core/result.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/core/rotation.hpp"
#include "swingspin/rig/session.hpp"

namespace swingspin::rig {

/// One move of a lesson, as the user wrote it.
struct LessonMove {
  Rotation target = Rotation::identity();  ///< q_thorax_humerus
  PlanMode mode = PlanMode::swing_then_spin;
  std::string label;           ///< what the user sees ("line 4: isb 0 90 0", a label)
  std::string where;           ///< where it came from ("codman.seq:12", "--isb"); may be empty
  double wait_before_s = 0.0;  ///< the hold before it (waits of the sequence)
};

/// A pose closer than this (deg) to a singular one counts as near it (as
/// the ISB columns' '*' do).
inline constexpr double kNearSingular_deg = 5.0;
/// A move is announced when its largest joint travel exceeds this many
/// times the angle the arm turns along its path...
inline constexpr double kLargeTravelRatio = 3.0;
/// ...and is at least this large (deg): small moves surprise no one.
inline constexpr double kLargeTravelMin_deg = 20.0;

/// What a planned move does, for the user (all from the plan's samples).
struct MoveFacts {
  double duration_s = 0.0;
  JointAngles peak_speed_rad_s{};   ///< commanded (the plan's samples)
  JointAngles peak_accel_rad_s2{};  ///< commanded
  JointAngles travel_rad{};         ///< each joint's total travel along the path
  /// The angle the arm turns along its path (sum of the angles between
  /// successive samples' orientations): the swing plus the spin of a
  /// swing_then_spin move, the net angle of a direct one.
  double turn_rad = 0.0;
  /// Reconfigurations: runs of samples where the aligned joints turn
  /// together at a singular pose (the arm does not move meanwhile).
  std::size_t reconfigurations = 0;
  /// Runs of samples within kNearSingular_deg of a singular pose (a move
  /// that starts from the hanging pose begins in one).
  std::size_t singular_passes = 0;
  /// The largest joint travel is over kLargeTravelRatio times the turn and
  /// at least kLargeTravelMin_deg: announced before the move starts.
  bool large_joint_travel = false;
};

struct PlannedMove {
  LessonMove move;
  Plan plan;
  MoveFacts facts;
};

/// Facts of a plan on `rig`.
MoveFacts move_facts(const RigDescription& rig, const Plan& plan);

/// One line for a move whose joints travel far more than the arm turns,
/// e.g. "joints 1 (plane_of_elevation) and 3 (axial_rotation) turn 90 and
/// 88 deg for a turn of the arm of 1.6 deg (near the hanging pose the
/// joints must turn far for a small change)". Empty when not large.
std::string large_travel_text(const RigDescription& rig, const MoveFacts& facts);

/// Plans every move in order, each from the final joint angles of the one
/// before (the first from `start_rad`), with `options` (its mode replaced
/// by each move's). The first move that cannot be planned is refused: the
/// error names it (where, label), its target in ISB degrees and the pose
/// it starts from, and says what would work (explain_refusal). Nothing is
/// moved by this: a caller runs the plans only when all of them exist.
Result<std::vector<PlannedMove>> plan_lesson(const RigDescription& rig, const std::string& rig_path,
                                             const JointAngles& start_rad,
                                             const std::vector<LessonMove>& moves,
                                             const PlanOptions& options = {});

/// The planner's refusal of `move` from `start_rad`, in words a teacher
/// can act on: the target in ISB degrees; for an unreachable target, the
/// joint limits that stop it as the rig file's keys (`max_deg` of the
/// joint named "axial_rotation" in RIG_PATH) with the value that would
/// do, and the nearest reachable pose in ISB degrees; for a path that
/// leaves the limits, the modes with which the same target would plan.
std::string explain_refusal(const RigDescription& rig, const std::string& rig_path,
                            const JointAngles& start_rad, const LessonMove& move,
                            const Error& error, const PlanOptions& options = {});

/// A move that ended farther from its target than `tolerance_rad`
/// (RigSession::settle_tolerance_rad: the joints' deadbands added up): the
/// message names the error in degrees, each joint that stands away from
/// its command (its angle and the command) and the rig-file keys to check.
/// nullopt when the move ended within the tolerance.
std::optional<std::string> short_of_target(const RigDescription& rig, const std::string& rig_path,
                                           const PlannedMove& move, const MoveResult& result,
                                           double tolerance_rad);

/// "plane 10.0, elevation 90.0, axial -5.0 deg (ISB)".
std::string isb_text(const Rotation& q_thorax_humerus);

}  // namespace swingspin::rig
