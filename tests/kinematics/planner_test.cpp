// The motion planner, checked from the plan's samples alone: every sample's
// joint angles go through forward kinematics, and the limits, the swing
// and spin phases, the slerp of direct mode and the straight line of joint
// mode are measured on the resulting orientations (never the planner's own
// numbers). Codman's paradox is driven through three chained plans.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include "kinematics_reference.hpp"
#include "swingspin/core/isb.hpp"
#include "swingspin/core/planner.hpp"
#include "test_rigs.hpp"

namespace swingspin {
namespace {

using test::angle_between;
using test::deg;
using test::fk_matrix;
using test::kPi;
using test::matrix_of;
using test::show;

/// How far the long axis may leave its path, and the spin its value, in
/// the phases where they are held (the planner samples the exact
/// orientation path by IK).
constexpr double kPathTol = 1e-6;
constexpr double kOrientationTol = 1e-9;

Rotation fk(const RigDescription& rig, const JointAngles& t) {
  return forward_kinematics(mechanism_of(rig), t);
}

/// Humerus long axis (ISB Y, elbow to the centre) in thorax coordinates.
Eigen::Vector3d long_axis(const Rotation& q) {
  return q * Eigen::Vector3d::UnitY();
}

/// The twist of `rel` about the unit axis a (swing-twist: the twist is
/// normalise(w, (v . a) a)), signed, in (-pi, pi].
double twist_about(const Rotation& rel, const Eigen::Vector3d& a) {
  const Eigen::Vector3d v(rel.x(), rel.y(), rel.z());
  return test::angle_diff(2.0 * std::atan2(v.dot(a), rel.w()), 0.0);
}

double angle_of_vectors(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

/// Limits, speeds, accelerations, rest to rest, the start and the end of
/// any plan.
void expect_executable(const RigDescription& rig, const Plan& plan, const JointAngles& start,
                       const Rotation& target, double dt, const std::string& where) {
  const std::vector<PlanSample>& s = plan.samples();
  ASSERT_FALSE(s.empty()) << where;
  EXPECT_EQ(plan.period_s(), dt) << where;
  for (std::size_t i = 0; i < 3; ++i) {
    // The first sample is the current pose (to rounding: it comes from IK
    // of the start orientation).
    ASSERT_NEAR(s.front().angles_rad[i], start[i], 1e-12)
        << where << ": the plan does not start here";
  }
  ASSERT_LE(angle_between(fk_matrix(rig, s.back().angles_rad), matrix_of(target)), kOrientationTol)
      << where << ": the last sample " << show(s.back().angles_rad) << " misses the target";
  EXPECT_EQ(plan.final_angles_rad(), s.back().angles_rad) << where;
  const std::size_t n = s.size();
  for (std::size_t k = 0; k < n; ++k) {
    const JointAngles& a = s[k].angles_rad;
    const std::string at = where + " sample " + std::to_string(k) + " of " + std::to_string(n);
    ASSERT_NEAR(s[k].t_s, static_cast<double>(k) * dt, 1e-9) << at;
    ASSERT_TRUE(test::in_limits(rig, a)) << at << " " << show(a);
    // At rest before the first sample and after the last.
    const JointAngles& prev = s[k == 0 ? 0 : k - 1].angles_rad;
    const JointAngles& next = s[k + 1 < n ? k + 1 : n - 1].angles_rad;
    for (std::size_t i = 0; i < 3; ++i) {
      ASSERT_TRUE(std::isfinite(a[i])) << at;
      const JointSpec& j = rig.joints[i];
      const double speed = std::abs(a[i] - prev[i]) / dt;
      const double accel = std::abs(next[i] - 2.0 * a[i] + prev[i]) / (dt * dt);
      ASSERT_LE(speed, j.max_speed_rad_s * (1.0 + 1e-9))
          << at << " joint " << i + 1 << " speed " << speed * 180.0 / kPi << " deg/s";
      ASSERT_LE(accel, j.max_accel_rad_s2 * (1.0 + 1e-9))
          << at << " joint " << i + 1 << " accel " << accel * 180.0 / kPi << " deg/s^2";
    }
  }
  // Rest to rest: the first and last steps are no bigger than one tick of
  // full acceleration from standstill.
  if (n >= 2) {
    for (std::size_t i = 0; i < 3; ++i) {
      const double step_limit = rig.joints[i].max_accel_rad_s2 * dt * (1.0 + 1e-9);
      EXPECT_LE(std::abs(s[1].angles_rad[i] - s[0].angles_rad[i]) / dt, step_limit)
          << where << " joint " << i + 1 << " starts moving too fast";
      EXPECT_LE(std::abs(s[n - 1].angles_rad[i] - s[n - 2].angles_rad[i]) / dt, step_limit)
          << where << " joint " << i + 1 << " is still moving at the end";
    }
  }
}

/// Samples in the reconfigure phase change the joints, not the
/// orientation. On an exactly singular pose the family leaves it exactly
/// alone; the planner also turns the aligned joints together within 1e-6
/// (|R2 w3 x w1|) of one, where a turn d of joint 1 moves the humerus by at
/// most about 1e-6 d: that much is allowed here.
void expect_reconfiguration_keeps_orientation(const RigDescription& rig, const Plan& plan,
                                              const std::string& where) {
  const std::vector<PlanSample>& s = plan.samples();
  for (std::size_t k = 1; k < s.size(); ++k) {
    if (s[k].phase == PlanPhase::reconfigure && s[k - 1].phase == PlanPhase::reconfigure) {
      const double turn = std::abs(s[k].angles_rad[0] - s[k - 1].angles_rad[0]);
      ASSERT_LE(angle_between(fk_matrix(rig, s[k].angles_rad), fk_matrix(rig, s[k - 1].angles_rad)),
                2e-6 * turn + 1e-12)
          << where << " sample " << k << ": reconfiguration moved the humerus";
    }
  }
}

/// The swing phase keeps the spin (relative to the start, about the start's
/// long axis) at zero and moves the long axis along the great circle from
/// its start to its target direction; the spin phase keeps the long axis at
/// the target's.
void expect_swing_then_spin(const RigDescription& rig, const Plan& plan, const Rotation& target,
                            const std::string& where) {
  const std::vector<PlanSample>& s = plan.samples();
  const Rotation q_start = fk(rig, s.front().angles_rad);
  const Eigen::Vector3d a = long_axis(q_start);
  const Eigen::Vector3d b = long_axis(target);
  const Eigen::Vector3d ab = a.cross(b);
  const bool plane_defined = ab.norm() > 1e-3;
  const Eigen::Vector3d n =
      plane_defined ? Eigen::Vector3d(ab.normalized()) : Eigen::Vector3d::Zero();
  const double swing_total = angle_of_vectors(a, b);
  bool spin_seen = false;
  for (std::size_t k = 0; k < s.size(); ++k) {
    const std::string at = where + " sample " + std::to_string(k);
    const PlanPhase phase = s[k].phase;
    ASSERT_TRUE(phase == PlanPhase::reconfigure || phase == PlanPhase::swing ||
                phase == PlanPhase::spin || phase == PlanPhase::hold)
        << at << " phase " << to_string(phase);
    const Rotation q = fk(rig, s[k].angles_rad);
    const Eigen::Vector3d l = long_axis(q);
    if (phase == PlanPhase::swing) {
      ASSERT_FALSE(spin_seen) << at << ": a swing after the spin";
      ASSERT_LE(std::abs(twist_about(q * q_start.inverse(), a)), kPathTol)
          << at << ": the swing phase spins the humerus";
      if (plane_defined) {
        ASSERT_LE(std::abs(n.dot(l)), kPathTol) << at << ": the long axis leaves its great circle";
      }
      ASSERT_LE(angle_of_vectors(a, l) + angle_of_vectors(l, b) - swing_total, kPathTol)
          << at << ": the long axis is off the arc from start to target";
    } else if (phase == PlanPhase::spin) {
      spin_seen = true;
      ASSERT_LE((l - b).norm(), kPathTol) << at << ": the spin phase moves the long axis";
    }
  }
}

/// Direct mode: every orientation lies on the shorter great arc (slerp)
/// from the start to the target.
void expect_slerp(const RigDescription& rig, const Plan& plan, const Rotation& target,
                  const std::string& where) {
  const std::vector<PlanSample>& s = plan.samples();
  const Rotation q_start = fk(rig, s.front().angles_rad);
  const Rotation total = (target * q_start.inverse()).canonical();
  const Eigen::Vector3d total_v(total.x(), total.y(), total.z());
  if (total_v.norm() < 1e-6) {
    return;
  }
  const Eigen::Vector3d u = total_v.normalized();
  const double total_angle = total.angle_rad();
  for (std::size_t k = 0; k < s.size(); ++k) {
    const std::string at = where + " sample " + std::to_string(k);
    ASSERT_TRUE(s[k].phase == PlanPhase::direct || s[k].phase == PlanPhase::reconfigure ||
                s[k].phase == PlanPhase::hold)
        << at << " phase " << to_string(s[k].phase);
    const Rotation rel = (fk(rig, s[k].angles_rad) * q_start.inverse()).canonical();
    const Eigen::Vector3d v(rel.x(), rel.y(), rel.z());
    // sin(angle / 2) times the distance of the axis from the path's axis.
    ASSERT_LE(v.cross(u).norm(), kPathTol) << at << ": off the slerp's axis";
    ASSERT_GE(v.dot(u), -kPathTol) << at << ": turning the wrong way";
    ASSERT_LE(rel.angle_rad(), total_angle + kPathTol) << at << ": past the target";
  }
}

/// Joint mode: the joints move along the straight line to the final angles.
void expect_joint_line(const Plan& plan, const std::string& where) {
  const std::vector<PlanSample>& s = plan.samples();
  const Eigen::Vector3d a0(s.front().angles_rad[0], s.front().angles_rad[1],
                           s.front().angles_rad[2]);
  const Eigen::Vector3d a1(s.back().angles_rad[0], s.back().angles_rad[1], s.back().angles_rad[2]);
  const Eigen::Vector3d d = a1 - a0;
  if (d.norm() < 1e-9) {
    return;
  }
  for (std::size_t k = 0; k < s.size(); ++k) {
    const Eigen::Vector3d a(s[k].angles_rad[0], s[k].angles_rad[1], s[k].angles_rad[2]);
    ASSERT_LE((a - a0).cross(d).norm() / d.norm(), 1e-9) << where << " sample " << k;
    ASSERT_GE((a - a0).dot(d), -1e-12) << where << " sample " << k;
    ASSERT_LE((a - a0).dot(d), d.squaredNorm() * (1.0 + 1e-12)) << where << " sample " << k;
  }
}

/// The geometric path of a plan, derived here from the start and target
/// orientations alone: the swing carries the long axis a to b about a x b,
/// the spin then turns about b; direct mode is the slerp.
class ReferencePath {
 public:
  ReferencePath(const Rotation& start, const Rotation& target) : start_(start), target_(target) {
    const Eigen::Vector3d a = long_axis(start);
    b_ = long_axis(target);
    swing_angle_ = angle_of_vectors(a, b_);
    const Eigen::Vector3d ab = a.cross(b_);
    axis_ = ab.norm() > 0.0 ? Eigen::Vector3d(ab.normalized()) : Eigen::Vector3d::UnitX();
    after_swing_ =
        Rotation::from_matrix(test::rodrigues(axis_, swing_angle_) * matrix_of(start)).value();
    spin_angle_ = twist_about(target * after_swing_.inverse(), b_);
  }

  /// The orientation at s in [0, 1] of a phase.
  [[nodiscard]] Eigen::Matrix3d at(PlanPhase phase, double s) const {
    switch (phase) {
      case PlanPhase::swing:
        return test::rodrigues(axis_, s * swing_angle_) * matrix_of(start_);
      case PlanPhase::spin:
        return test::rodrigues(b_, s * spin_angle_) * matrix_of(after_swing_);
      default:
        return matrix_of(start_.slerp(s, target_));
    }
  }

 private:
  Rotation start_;
  Rotation target_;
  Eigen::Vector3d b_;
  Eigen::Vector3d axis_;
  double swing_angle_ = 0.0;
  Rotation after_swing_ = Rotation::identity();
  double spin_angle_ = 0.0;
};

/// Whether some joint angles within the limits give the orientation: every
/// 2 pi representative of each IK solution is tried. nullopt at a singular
/// pose (not decided here).
std::optional<bool> reachable_within_limits(const RigDescription& rig, const Eigen::Matrix3d& m) {
  const IkSolutions ik = inverse_kinematics(mechanism_of(rig), Rotation::from_matrix(m).value());
  if (ik.singular) {
    return std::nullopt;
  }
  for (std::size_t k = 0; k < ik.count; ++k) {
    bool fits = true;
    for (std::size_t i = 0; i < 3 && fits; ++i) {
      fits =
          !test::representatives(ik.solutions[k][i], rig.joints[i].min_rad, rig.joints[i].max_rad)
               .empty();
    }
    if (fits) {
      return true;
    }
  }
  return false;
}

/// A refusal "<phase> phase leaves the rig's limits at P% of it" is true:
/// near P% of that phase of the reference path some orientation is out of
/// the rig's reach.
bool refusal_confirmed(const RigDescription& rig, const ReferencePath& path,
                       const std::string& message) {
  PlanPhase phase = PlanPhase::direct;
  if (message.rfind("swing phase", 0) == 0) {
    phase = PlanPhase::swing;
  } else if (message.rfind("spin phase", 0) == 0) {
    phase = PlanPhase::spin;
  }
  const std::size_t at = message.find("leaves the rig's limits at ");
  const double percent =
      std::stod(message.substr(at + std::string("leaves the rig's limits at ").size()));
  const double lo = std::max(0.0, percent / 100.0 - 0.01);
  const double hi = std::min(1.0, percent / 100.0 + 0.01);
  for (int k = 0; k <= 4000; ++k) {
    const double s = lo + (hi - lo) * k / 4000.0;
    if (reachable_within_limits(rig, path.at(phase, s)) == std::optional<bool>(false)) {
      return true;
    }
  }
  return false;
}

struct Tally {
  int planned = 0;
  int refused = 0;
  /// Refusals whose stated reason the reference path does not bear out.
  int unconfirmed = 0;
  std::string first_unconfirmed;
};

/// Random reachable targets (the forward kinematics of angles within the
/// limits, up to spread_rad from the start on each joint) from random
/// starts; every plan made is checked in full, every refusal must say why.
Tally run_random_plans(const RigDescription& rig, PlanMode mode, int cases, double period_s,
                       double spread_rad, std::uint64_t salt) {
  test::Random rnd(salt);
  Tally tally;
  PlanOptions options;
  options.mode = mode;
  options.period_s = period_s;
  for (int i = 0; i < cases; ++i) {
    const JointAngles start = rnd.angles_within(rig);
    JointAngles goal = rnd.angles_within(rig);
    for (std::size_t j = 0; j < 3; ++j) {
      goal[j] = std::clamp(goal[j], start[j] - spread_rad, start[j] + spread_rad);
    }
    const Rotation target = test::orientation_of(rig, goal);
    const std::string where = rig.name + " " + std::string(to_string(mode)) + " case " +
                              std::to_string(i) + " from " + show(start) + " to " + show(goal);
    auto plan = plan_motion(rig, start, target, options);
    if (!plan) {
      // A reachable target may still be refused when its path leaves the
      // limits or forces a jump between IK branches; never because the
      // planner's own timing fails its check ("cannot be executed").
      ++tally.refused;
      const std::string& msg = plan.error().message;
      const bool names_reason = msg.find(" phase") != std::string::npos;
      bool confirmed = names_reason;
      if (msg.find("leaves the rig's limits at ") != std::string::npos) {
        confirmed = refusal_confirmed(rig, ReferencePath(fk(rig, start), target), msg);
      }
      if (!confirmed && tally.unconfirmed++ == 0) {
        tally.first_unconfirmed = where + ": " + msg;
      }
      continue;
    }
    ++tally.planned;
    expect_executable(rig, *plan, start, target, period_s, where);
    expect_reconfiguration_keeps_orientation(rig, *plan, where);
    switch (mode) {
      case PlanMode::swing_then_spin:
        expect_swing_then_spin(rig, *plan, target, where);
        break;
      case PlanMode::direct:
        expect_slerp(rig, *plan, target, where);
        break;
      case PlanMode::joint:
        expect_joint_line(*plan, where);
        break;
    }
    if (::testing::Test::HasFatalFailure()) {
      return tally;
    }
  }
  return tally;
}

constexpr int kPlanCases = test::sweep_cases(100);
constexpr double kAnywhere = 10.0;  // rad: no joint limit on the spread

void expect_tally(const Tally& t, const RigDescription& rig, int min_planned) {
  EXPECT_EQ(t.unconfirmed, 0) << rig.name << ": a refusal the path does not bear out; first: "
                              << t.first_unconfirmed;
  EXPECT_GE(t.planned, min_planned) << rig.name << ": " << t.refused << " refused";
}

TEST(PlanMotion, SwingThenSpinPlansKeepEveryLimitAndTheirPhases) {
  for (const RigDescription& rig : {test::gimbal_rig(), test::second_rig()}) {
    const Tally t =
        run_random_plans(rig, PlanMode::swing_then_spin, kPlanCases, 0.01, kAnywhere, 31);
    ASSERT_FALSE(HasFatalFailure());
    // Across the whole joint box about a third of the swing-then-spin
    // paths leave the limits somewhere, or force a branch change.
    expect_tally(t, rig, kPlanCases / 4);
  }
}

TEST(PlanMotion, SwingThenSpinPlansOfShortMovesMostlySucceed) {
  for (const RigDescription& rig : {test::gimbal_rig(), test::second_rig()}) {
    const Tally t =
        run_random_plans(rig, PlanMode::swing_then_spin, kPlanCases, 0.01, deg(30.0), 35);
    ASSERT_FALSE(HasFatalFailure());
    expect_tally(t, rig, kPlanCases / 2);
  }
}

TEST(PlanMotion, DirectPlansFollowTheSlerpWithinEveryLimit) {
  for (const RigDescription& rig : {test::gimbal_rig(), test::second_rig()}) {
    const Tally t = run_random_plans(rig, PlanMode::direct, kPlanCases, 0.01, kAnywhere, 37);
    ASSERT_FALSE(HasFatalFailure());
    expect_tally(t, rig, kPlanCases / 4);
  }
}

TEST(PlanMotion, JointPlansAlwaysSucceedForReachableTargets) {
  for (const RigDescription& rig : {test::gimbal_rig(), test::second_rig()}) {
    const Tally t = run_random_plans(rig, PlanMode::joint, kPlanCases, 0.01, kAnywhere, 33);
    ASSERT_FALSE(HasFatalFailure());
    EXPECT_EQ(t.refused, 0) << rig.name << ": " << t.first_unconfirmed;
  }
}

TEST(PlanMotion, MovesThatPlanAtOneHundredHertzAlsoPlanAtOneKilohertz) {
  // The loop runs at up to 1 kHz: a move that can be executed at 100 Hz
  // can be executed at 1 kHz too (the finer sampling sees the same path).
  for (const RigDescription& rig : {test::gimbal_rig(), test::second_rig()}) {
    for (const PlanMode mode : {PlanMode::swing_then_spin, PlanMode::direct, PlanMode::joint}) {
      test::Random rnd(34);
      int compared = 0;
      int refused_at_1khz = 0;
      std::string first_refusal;
      for (int i = 0; i < 8; ++i) {
        const JointAngles start = rnd.angles_within(rig);
        JointAngles goal = rnd.angles_within(rig);
        for (std::size_t j = 0; j < 3; ++j) {
          goal[j] = std::clamp(goal[j], start[j] - deg(30.0), start[j] + deg(30.0));
        }
        const Rotation target = test::orientation_of(rig, goal);
        const std::string where = rig.name + " " + std::string(to_string(mode)) + " case " +
                                  std::to_string(i) + " from " + show(start) + " to " + show(goal);
        PlanOptions options;
        options.mode = mode;
        if (!plan_motion(rig, start, target, options)) {
          continue;
        }
        ++compared;
        options.period_s = 0.001;
        auto fast = plan_motion(rig, start, target, options);
        if (!fast) {
          if (refused_at_1khz++ == 0) {
            first_refusal = where + ": " + fast.error().message;
          }
          continue;
        }
        expect_executable(rig, *fast, start, target, 0.001, where);
        if (mode == PlanMode::swing_then_spin) {
          expect_swing_then_spin(rig, *fast, target, where);
        }
        ASSERT_FALSE(HasFatalFailure());
      }
      EXPECT_GE(compared, 3) << rig.name << " " << to_string(mode);
      EXPECT_EQ(refused_at_1khz, 0)
          << refused_at_1khz << " of " << compared << " refused at 1 kHz; first: " << first_refusal;
    }
  }
}

TEST(PlanMotion, SwingsSpinsAndBothTogetherPlanAtOneKilohertz) {
  // 25 deg swings about random axes across the long axis, 25 deg spins
  // about it, and the swing followed by the spin, from random starts: each
  // move that plans at 100 Hz plans at 1 kHz, within every limit.
  const RigDescription rig = test::gimbal_rig();
  test::Random rnd(38);
  const std::array<const char*, 3> kinds{"pure swing", "pure spin", "swing then spin"};
  std::array<int, 3> compared{};
  std::array<int, 3> refused{};
  std::array<std::string, 3> first{};
  for (int i = 0; i < 20; ++i) {
    const JointAngles start = rnd.angles_within(rig);
    const Rotation q0 = fk(rig, start);
    const Eigen::Vector3d a = long_axis(q0);
    const Eigen::Vector3d across = a.cross(rnd.unit_vector()).normalized();
    const Eigen::Matrix3d swing = test::rodrigues(across, deg(25.0));
    const Eigen::Matrix3d spin_now = test::rodrigues(a, deg(25.0));
    const Eigen::Matrix3d spin_after = test::rodrigues(swing * a, deg(25.0));
    const std::array<Eigen::Matrix3d, 3> moves{swing, spin_now, spin_after * swing};
    for (std::size_t k = 0; k < 3; ++k) {
      const Rotation target = Rotation::from_matrix(moves[k] * matrix_of(q0)).value();
      PlanOptions options;
      if (!plan_motion(rig, start, target, options)) {
        continue;
      }
      ++compared[k];
      options.period_s = 0.001;
      const std::string where = std::string(kinds[k]) + " from " + show(start);
      auto fast = plan_motion(rig, start, target, options);
      if (!fast) {
        if (refused[k]++ == 0) {
          first[k] = where + ": " + fast.error().message;
        }
        continue;
      }
      expect_executable(rig, *fast, start, target, 0.001, where);
      expect_swing_then_spin(rig, *fast, target, where);
      ASSERT_FALSE(HasFatalFailure());
    }
  }
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_GE(compared[k], 5) << kinds[k];
    EXPECT_EQ(refused[k], 0) << kinds[k] << ": " << refused[k] << " of " << compared[k]
                             << " refused at 1 kHz; first: " << first[k];
  }
}

TEST(PlanMotion, PlansAtALowLimitFraction) {
  // Any fraction in (0, 1] is a valid option; planning at 15 % of the
  // limits just takes longer.
  const RigDescription rig = test::gimbal_rig();
  const JointAngles start{deg(20.0), deg(-45.0), deg(10.0)};
  const Rotation target = test::orientation_of(rig, {deg(30.0), deg(-50.0), deg(0.0)});
  for (const PlanMode mode : {PlanMode::swing_then_spin, PlanMode::direct, PlanMode::joint}) {
    PlanOptions options;
    options.mode = mode;
    options.limit_fraction = 0.15;
    auto plan = plan_motion(rig, start, target, options);
    ASSERT_TRUE(plan.has_value()) << to_string(mode) << ": " << plan.error().message;
    expect_executable(rig, *plan, start, target, 0.01, std::string(to_string(mode)));
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_LE(plan->peak_speed_rad_s()[i], 0.15 * rig.joints[i].max_speed_rad_s * 1.05);
    }
  }
}

TEST(PlanMotion, StayingPutIsAOneSamplePlan) {
  const RigDescription rig = test::gimbal_rig();
  const JointAngles start{deg(20.0), deg(-45.0), deg(10.0)};
  for (const PlanMode mode : {PlanMode::swing_then_spin, PlanMode::direct, PlanMode::joint}) {
    PlanOptions options;
    options.mode = mode;
    auto plan = plan_motion(rig, start, test::orientation_of(rig, start), options);
    ASSERT_TRUE(plan.has_value()) << plan.error().message;
    expect_executable(rig, *plan, start, test::orientation_of(rig, start), 0.01, "stay");
    EXPECT_EQ(plan->final_angles_rad(), start);
  }
}

// --- Codman's paradox ----------------------------------------------------------

TEST(PlanMotion, CodmansParadoxLeavesTheHangingArmTurnedNinetyDegreesExternally) {
  const RigDescription rig = test::gimbal_rig();
  const JointAngles hanging{0.0, 0.0, 0.0};
  // Forward flexion (a swing about thorax Z), horizontal abduction (about
  // Y), adduction back to the side (about X), each applied to the
  // orientation the previous plan reached.
  const std::array<Eigen::Matrix3d, 3> swings{test::rz(deg(90.0)), test::ry(deg(-90.0)),
                                              test::rx(deg(90.0))};
  JointAngles current = hanging;
  for (std::size_t step = 0; step < 3; ++step) {
    const std::string where = "Codman step " + std::to_string(step + 1);
    const Rotation target = Rotation::from_matrix(swings[step] * fk_matrix(rig, current)).value();
    auto plan = plan_motion(rig, current, target);
    ASSERT_TRUE(plan.has_value()) << where << ": " << plan.error().message;
    expect_executable(rig, *plan, current, target, 0.01, where);
    expect_reconfiguration_keeps_orientation(rig, *plan, where);
    expect_swing_then_spin(rig, *plan, target, where);
    for (const PlanSample& s : plan->samples()) {
      EXPECT_NE(s.phase, PlanPhase::spin) << where << ": a pure swing needs no spin phase";
    }
    if (step == 0) {
      // From the hanging arm, plane of elevation and axial rotation first
      // turn together (t1 + t3 fixed) to the forward plane, the humerus
      // not moving; then the arm rises.
      const std::vector<PlanSample>& s = plan->samples();
      ASSERT_GE(s.size(), 3U);
      EXPECT_EQ(s[0].phase, PlanPhase::reconfigure) << where;
      std::size_t k = 0;
      const Eigen::Matrix3d m0 = fk_matrix(rig, s[0].angles_rad);
      for (; k < s.size() && s[k].phase == PlanPhase::reconfigure; ++k) {
        EXPECT_LE(angle_between(fk_matrix(rig, s[k].angles_rad), m0), kOrientationTol)
            << where << " sample " << k;
        EXPECT_NEAR(s[k].angles_rad[0] + s[k].angles_rad[2], 0.0, 1e-9) << where << " sample " << k;
      }
      ASSERT_LT(k, s.size());
      EXPECT_NEAR(s[k - 1].angles_rad[0], deg(90.0), deg(1.0))
          << where << ": the reconfiguration should reach the plane of forward flexion";
      EXPECT_GT(k, 5U) << where << ": a 90 deg reconfiguration takes more than a few ticks";
    }
    current = plan->final_angles_rad();
  }
  const Rotation reached = fk(rig, current);
  const Eigen::Vector3d arm = reached * (-Eigen::Vector3d::UnitY());
  EXPECT_LE((arm - (-Eigen::Vector3d::UnitY())).norm(), kOrientationTol)
      << "the arm is not back at the side";
  // Rx(90) Ry(-90) Rz(90) = Ry(-90) by hand: X -> Z, Y -> Y, Z -> -X.
  EXPECT_LE(angle_between(matrix_of(reached), test::ry(deg(-90.0))), kOrientationTol);
  const IsbAngles isb = isb_from_rotation(reached);
  EXPECT_TRUE(isb.singular);
  EXPECT_NEAR(isb.axial_rad, deg(-90.0), 1e-9) << "ISB axial rotation";
  EXPECT_NEAR(current[0] + current[2], deg(-90.0), 1e-9) << "plane + axial joints";
}

// --- errors ----------------------------------------------------------------

TEST(PlanMotion, RefusesAPathThatLeavesTheLimitsAsOutOfRange) {
  // Reachable at both ends, but the swing carries the axial joint past
  // its 100 deg limit on the way (planner.hpp: out_of_range, naming the
  // phase and where along it; unreachable is for the target itself).
  const RigDescription rig = test::gimbal_rig();
  const JointAngles start{deg(19.7), deg(-117.2), deg(79.0)};
  const Rotation target = test::orientation_of(rig, {deg(57.9), deg(-144.0), deg(-14.8)});
  auto plan = plan_motion(rig, start, target);
  ASSERT_FALSE(plan.has_value());
  EXPECT_NE(plan.error().message.find("swing phase leaves the rig's limits"), std::string::npos)
      << plan.error().message;
  EXPECT_TRUE(refusal_confirmed(rig, ReferencePath(fk(rig, start), target), plan.error().message))
      << plan.error().message;
  EXPECT_EQ(plan.error().code, ErrorCode::out_of_range)
      << "got " << to_string(plan.error().code) << ": " << plan.error().message;
}

TEST(PlanMotion, RefusesAPathThatLeavesTheLimitsNearTheHangingArm) {
  // The slerp passes the hanging arm where plane and axial would have to
  // swing round beyond their limits. The refusal must name where, and the
  // reference path must bear it out. (How long deciding takes is measured
  // by swingspin_bench, plan_refusal/direct_near_hanging_arm, not here.)
  const RigDescription rig = test::gimbal_rig();
  const JointAngles start{deg(89.3), deg(-137.4), deg(1.5)};
  const Rotation target = test::orientation_of(rig, {deg(23.9), deg(0.38), deg(-91.6)});
  PlanOptions options;
  options.mode = PlanMode::direct;
  auto plan = plan_motion(rig, start, target, options);
  ASSERT_FALSE(plan.has_value());
  EXPECT_EQ(plan.error().code, ErrorCode::out_of_range)
      << "got " << to_string(plan.error().code) << ": " << plan.error().message;
  EXPECT_TRUE(refusal_confirmed(rig, ReferencePath(fk(rig, start), target), plan.error().message))
      << plan.error().message;
}

TEST(PlanMotion, RefusesNonFiniteCurrentAngles) {
  const RigDescription rig = test::gimbal_rig();
  const Rotation target = test::orientation_of(rig, {0.1, -0.5, 0.2});
  for (const double bad :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    auto plan = plan_motion(rig, {0.0, bad, 0.0}, target);
    ASSERT_FALSE(plan.has_value());
    EXPECT_EQ(plan.error().code, ErrorCode::non_finite) << plan.error().message;
  }
}

TEST(PlanMotion, RefusesCurrentAnglesOutsideTheLimits) {
  const RigDescription rig = test::gimbal_rig();
  auto plan = plan_motion(rig, {0.0, deg(25.0), 0.0}, test::orientation_of(rig, {0.1, -0.5, 0.2}));
  ASSERT_FALSE(plan.has_value());
  EXPECT_EQ(plan.error().code, ErrorCode::out_of_range) << plan.error().message;
}

TEST(PlanMotion, RefusesAnUnreachableTargetWithTheNearestReachable) {
  const RigDescription rig = test::gimbal_rig();
  const Rotation target =
      Rotation::from_matrix(test::ry(deg(30.0)) * test::rx(deg(-60.0)) * test::ry(deg(150.0)))
          .value();
  for (const PlanMode mode : {PlanMode::swing_then_spin, PlanMode::direct, PlanMode::joint}) {
    PlanOptions options;
    options.mode = mode;
    auto plan = plan_motion(rig, {0.0, 0.0, 0.0}, target, options);
    ASSERT_FALSE(plan.has_value());
    EXPECT_EQ(plan.error().code, ErrorCode::unreachable);
    EXPECT_NE(plan.error().message.find("nearest reachable"), std::string::npos)
        << plan.error().message;
  }
}

TEST(PlanMotion, RefusesOptionsWithoutABoundOnItsWork) {
  // A period of 1e-7 s planned 5.8 million samples in a minute; a path step
  // of 1e-9 rad ran for 98 s before refusing.
  const RigDescription rig = test::gimbal_rig();
  const Rotation target = test::orientation_of(rig, {0.5, -0.5, 0.3});
  const auto refused = [&](const PlanOptions& o, const std::string& name) {
    auto plan = plan_motion(rig, {0.0, 0.0, 0.0}, target, o);
    ASSERT_FALSE(plan.has_value()) << name;
    EXPECT_EQ(plan.error().code, ErrorCode::out_of_range) << plan.error().message;
    EXPECT_NE(plan.error().message.find(name), std::string::npos) << plan.error().message;
  };
  PlanOptions o;
  o.period_s = 1e-7;
  refused(o, "period_s");
  o = {};
  o.path_step_rad = 1e-9;
  refused(o, "path_step_rad");
  o = {};
  o.max_duration_s = std::numeric_limits<double>::infinity();
  refused(o, "max_duration_s");
  o = {};
  o.limit_fraction = 1.5;
  refused(o, "limit_fraction");
  // 225 s at 10 kHz: within the duration allowed, but 2.25 million samples.
  o = {};
  o.period_s = 1e-4;
  o.max_duration_s = 3600.0;
  o.limit_fraction = 0.001;
  refused(o, "samples");
}

TEST(PlanMotion, RefusesANonPositivePeriod) {
  const RigDescription rig = test::gimbal_rig();
  const Rotation target = test::orientation_of(rig, {0.1, -0.5, 0.2});
  for (const double bad : {0.0, -0.01, std::numeric_limits<double>::quiet_NaN()}) {
    PlanOptions options;
    options.period_s = bad;
    auto plan = plan_motion(rig, {0.0, 0.0, 0.0}, target, options);
    ASSERT_FALSE(plan.has_value()) << "period " << bad;
    EXPECT_EQ(plan.error().code, ErrorCode::out_of_range) << plan.error().message;
  }
}

}  // namespace
}  // namespace swingspin

namespace swingspin {
namespace {

// Jogging one joint at the gimbal's zero pose, where joints 1 and 3 are
// aligned (singular): the plan turns exactly that joint, the others stay.
TEST(PlanJointMove, JogsOneAlignedJointAtTheSingularPoseWithoutTouchingTheOthers) {
  const RigDescription rig = test::gimbal_rig();
  const JointAngles start{0.0, 0.0, 0.0};
  const JointAngles target{0.2, 0.0, 0.0};
  auto plan = plan_joint_move(rig, start, target);
  ASSERT_TRUE(plan) << plan.error().message;
  EXPECT_EQ(plan->final_angles_rad(), target);
  for (const PlanSample& s : plan->samples()) {
    EXPECT_EQ(s.angles_rad[1], 0.0);
    EXPECT_EQ(s.angles_rad[2], 0.0);
    EXPECT_GE(s.angles_rad[0], 0.0);
    EXPECT_LE(s.angles_rad[0], 0.2 + 1e-12);
  }
  // Rest to rest within the planned fraction of the speed limit.
  EXPECT_LE(plan->peak_speed_rad_s()[0], 0.9 * rig.joints[0].max_speed_rad_s + 1e-9);
  EXPECT_GT(plan->duration_s(), 0.0);
  // The net rotation is a turn of 0.2 rad about joint 1's axis (thorax Y):
  // the long axis is Y at the zero pose, so it is all spin.
  EXPECT_NEAR(std::abs(plan->swing_spin().spin_angle_rad), 0.2, 1e-9);
  EXPECT_NEAR(plan->swing_spin().swing_angle_rad, 0.0, 1e-9);
}

TEST(PlanJointMove, RefusesATargetBeyondAJointLimitNamingTheJoint) {
  const RigDescription rig = test::gimbal_rig();
  const JointAngles target{0.0, rig.joints[1].max_rad + 0.01, 0.0};
  auto plan = plan_joint_move(rig, {0.0, 0.0, 0.0}, target);
  ASSERT_FALSE(plan);
  EXPECT_EQ(plan.error().code, ErrorCode::out_of_range);
  EXPECT_NE(plan.error().message.find("joint 2"), std::string::npos) << plan.error().message;
}

TEST(PlanJointMove, RefusesANonFiniteTarget) {
  const RigDescription rig = test::gimbal_rig();
  const JointAngles target{0.0, 0.0, std::numeric_limits<double>::quiet_NaN()};
  auto plan = plan_joint_move(rig, {0.0, 0.0, 0.0}, target);
  ASSERT_FALSE(plan);
  EXPECT_EQ(plan.error().code, ErrorCode::non_finite);
}

// plan_from_samples: samples made elsewhere (a recording's playback),
// checked against the limits as every plan is. A parabolic blend (joint 1
// accelerating at a, then braking at a, rest to rest) has its peak speed a
// T/2 and its second differences a dt^2: the exact figures.
std::vector<PlanSample> blend(double accel_rad_s2, double half_s, double dt) {
  std::vector<PlanSample> out;
  const auto n = static_cast<std::size_t>(std::lround(2.0 * half_s / dt));
  for (std::size_t k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) * dt;
    const double x = t <= half_s ? 0.5 * accel_rad_s2 * t * t
                                 : accel_rad_s2 * half_s * half_s -
                                       0.5 * accel_rad_s2 * (2.0 * half_s - t) * (2.0 * half_s - t);
    PlanSample s;
    s.angles_rad = {x, 0.0, 0.0};
    out.push_back(s);
  }
  return out;
}

TEST(PlanFromSamples, AcceptsSamplesWithinTheLimitsWithTheirPeaks) {
  const RigDescription rig = test::gimbal_rig();
  const double dt = 0.01;
  const double a = 0.5 * rig.joints[0].max_accel_rad_s2;
  auto plan = plan_from_samples(rig, blend(a, 0.2, dt), dt);
  ASSERT_TRUE(plan) << plan.error().message;
  EXPECT_EQ(plan->ticks(), 41U);
  EXPECT_NEAR(plan->duration_s(), 0.4, 1e-12);
  EXPECT_NEAR(plan->samples()[7].t_s, 0.07, 1e-12);
  // The largest one-tick difference: the step that ends at the peak speed
  // a T/2, less half a tick's acceleration.
  EXPECT_NEAR(plan->peak_speed_rad_s()[0], a * (0.2 - 0.5 * dt), 1e-9);
  EXPECT_NEAR(plan->peak_accel_rad_s2()[0], a, 1e-6);
  EXPECT_NEAR(plan->target().angular_distance_rad(fk(rig, plan->final_angles_rad())), 0.0, 1e-12);
}

TEST(PlanFromSamples, RefusesASampleOverALimitNamingTheTimeAndTheJoint) {
  const RigDescription rig = test::gimbal_rig();
  const double dt = 0.01;
  // Accelerating at 1.5 times joint 1's limit.
  auto plan = plan_from_samples(rig, blend(1.5 * rig.joints[0].max_accel_rad_s2, 0.1, dt), dt);
  ASSERT_FALSE(plan);
  EXPECT_EQ(plan.error().code, ErrorCode::out_of_range);
  EXPECT_NE(plan.error().message.find("joint 1"), std::string::npos) << plan.error().message;
  EXPECT_NE(plan.error().message.find("at t = 0.0"), std::string::npos) << plan.error().message;
  // A sample outside the joint's range, and no samples at all.
  std::vector<PlanSample> outside(3);
  outside[1].angles_rad[1] = rig.joints[1].max_rad + 1e-3;
  outside[2].angles_rad[1] = rig.joints[1].max_rad + 1e-3;
  auto refused = plan_from_samples(rig, outside, 1.0);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("at t = 1.0"), std::string::npos)
      << refused.error().message;
  EXPECT_FALSE(plan_from_samples(rig, {}, dt));
  EXPECT_FALSE(plan_from_samples(rig, blend(1.0, 0.1, dt), 0.0));
}

}  // namespace
}  // namespace swingspin
