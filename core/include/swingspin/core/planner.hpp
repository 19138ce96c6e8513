// Motion planning for the shoulder model: from the current joint angles to
// a target humerus orientation, as the essay derives the rotation between
// two frames (a swing of the long axis along its great circle, then a spin
// about it), or directly (one slerp), or in joint space.
//
// A plan is made, checked and sampled completely before anything moves:
//  1. the geometric path: orientations q(s) for each phase (the swing and
//     spin come from solve_frames on the humerus frames, axis F2 = the
//     long axis, ISB Y);
//  2. dense joint waypoints by IK within the limits, continuous from one
//     to the next; where the path starts on (or crosses) a singular pose
//     the aligned joints first turn together along the singular family
//     (orientation unchanged) into the configuration the path leaves in;
//  3. a time law along the joint-space polyline that keeps every joint
//     within its speed and acceleration limits (numerical integration of
//     the phase-plane limits, forward and backward: J. E. Bobrow, S.
//     Dubowsky, J. S. Gibson, Int. J. Robotics Research 4(3), 1985; K. G.
//     Shin, N. D. McKay, IEEE Trans. Autom. Control 30(6), 1985), planned at
//     a margin below the limits;
//  4. sampling at the loop period with exact IK of the orientation path
//     (at the point whose joint angles project onto the timed polyline),
//     and a final check of every sample's joint angle, speed and
//     acceleration (finite differences) against the full limits. Where
//     samples fail the check (the exact path turning between two
//     waypoints), the speed there is lowered and the plan retimed; a plan
//     still failing after a bounded number of retimings is refused.
//
// Planning allocates and is not real-time safe; Plan::at_tick is.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "swingspin/core/kinematics.hpp"
#include "swingspin/core/result.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/core/rotation.hpp"
#include "swingspin/core/swing_spin.hpp"

namespace swingspin {

enum class PlanMode : std::uint8_t { swing_then_spin, direct, joint };
std::string_view to_string(PlanMode mode) noexcept;
Result<PlanMode> parse_plan_mode(std::string_view name);

enum class PlanPhase : std::uint8_t { reconfigure, swing, spin, direct, joint, hold };
std::string_view to_string(PlanPhase phase) noexcept;

/// The ranges of PlanOptions (plan_motion refuses others, out_of_range):
/// they bound the planner's work and memory.
inline constexpr double kMinPeriod_s = 1e-4;  ///< 10 kHz
inline constexpr double kMaxPeriod_s = 1.0;
inline constexpr double kMinPathStep_rad = 1e-4;
inline constexpr double kMaxPathStep_rad = 0.1;
inline constexpr double kMaxDuration_s = 3600.0;
/// A plan of more samples than this is refused (out_of_range).
inline constexpr std::size_t kMaxPlanSamples = 2'000'000;

struct PlanOptions {
  PlanMode mode = PlanMode::swing_then_spin;
  double period_s = 0.01;         ///< loop period: one sample per tick
  double limit_fraction = 0.9;    ///< plan at this fraction of the limits, (0, 1]
  double max_duration_s = 120.0;  ///< refuse longer plans
  double path_step_rad = 0.004;   ///< orientation spacing of the waypoints
};

struct PlanSample {
  double t_s = 0.0;
  JointAngles angles_rad{};
  PlanPhase phase = PlanPhase::hold;
};

class Plan {
 public:
  /// The sample of tick i (the last one past the end). Real-time safe.
  [[nodiscard]] const PlanSample& at_tick(std::size_t i) const noexcept {
    return samples_[i < samples_.size() ? i : samples_.size() - 1];
  }
  [[nodiscard]] std::size_t ticks() const noexcept { return samples_.size(); }
  [[nodiscard]] const std::vector<PlanSample>& samples() const noexcept { return samples_; }
  [[nodiscard]] double duration_s() const noexcept { return samples_.back().t_s; }
  [[nodiscard]] double period_s() const noexcept { return period_s_; }
  [[nodiscard]] const Rotation& target() const noexcept { return target_; }
  [[nodiscard]] const JointAngles& final_angles_rad() const noexcept {
    return samples_.back().angles_rad;
  }
  /// The rotation from the start to the target, split relative to the long
  /// axis (the swing and spin of the plan; for direct and joint plans, of
  /// the same net rotation).
  [[nodiscard]] const SwingSpin& swing_spin() const noexcept { return swing_spin_; }
  /// Largest |joint speed| of the sampled plan, per joint.
  [[nodiscard]] const JointAngles& peak_speed_rad_s() const noexcept { return peak_speed_; }
  [[nodiscard]] const JointAngles& peak_accel_rad_s2() const noexcept { return peak_accel_; }
  [[nodiscard]] PlanMode mode() const noexcept { return mode_; }

 private:
  friend struct PlanAccess;
  Plan(std::vector<PlanSample> samples, double period_s, const Rotation& target,
       const SwingSpin& split, PlanMode mode)
      : samples_(std::move(samples)),
        period_s_(period_s),
        target_(target),
        swing_spin_(split),
        mode_(mode) {}
  std::vector<PlanSample> samples_;
  double period_s_;
  Rotation target_;
  SwingSpin swing_spin_;
  JointAngles peak_speed_{};
  JointAngles peak_accel_{};
  PlanMode mode_;
};

/// Long axis of the humerus (ISB Y, from the elbow to the centre) in
/// humerus coordinates.
inline Eigen::Vector3d humerus_long_axis() noexcept {
  return Eigen::Vector3d::UnitY();
}

/// Plans a rest-to-rest move. Errors: non_finite / out_of_range for a bad
/// start, unreachable for a target outside the limits (with the nearest
/// reachable orientation), out_of_range when the path leaves the limits or
/// cannot keep them (with the phase and where along it), and when the plan
/// would take longer than max_duration_s.
Result<Plan> plan_motion(const RigDescription& rig, const JointAngles& current_rad,
                         const Rotation& q_target, const PlanOptions& options = {});

/// Plans a rest-to-rest straight joint-space move to exactly `target_rad`
/// (for jogging one joint: no inverse kinematics, so an aligned joint at a
/// singular pose is not redistributed). Errors: as plan_motion's start
/// checks; non_finite or out_of_range for a target outside the joint
/// limits, naming the joint.
Result<Plan> plan_joint_move(const RigDescription& rig, const JointAngles& current_rad,
                             const JointAngles& target_rad, const PlanOptions& options = {});

/// A plan made elsewhere from its samples, one per `period_s` from t = 0
/// (playback of a recorded movement: rig/playback.hpp), checked as every
/// plan is: finite, within the joint limits, and within every joint's speed
/// and acceleration limits on every sample (finite differences, the
/// acceleration from the samples on either side; the first and the last
/// sample count as at rest). Each sample's t_s is set to its tick's time.
/// Errors: out_of_range for no samples, a period outside [kMinPeriod_s,
/// kMaxPeriod_s], more than kMaxPlanSamples, or a sample that breaks a
/// limit (naming its time, the joint and the limit). target() is the last
/// sample's orientation; swing_spin() splits the net rotation.
Result<Plan> plan_from_samples(const RigDescription& rig, std::vector<PlanSample> samples,
                               double period_s, PlanMode mode = PlanMode::joint);

}  // namespace swingspin
