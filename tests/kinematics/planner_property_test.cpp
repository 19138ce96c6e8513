// Every plan the planner returns keeps every limit, measured from its
// samples alone (orientations by the reference matrices of
// kinematics_reference.hpp, speeds and accelerations by finite differences
// at the loop period, servo units by the rig file's mapping), and the
// planner never refuses a move because its own timing fails its final
// check ("the plan cannot be executed within the limits"): seeded random
// moves from random poses and from the hanging arm (a singular pose of the
// gimbals), and chains of swings and spins from the hanging arm as a
// sequence makes them, on every shipped rig, at loop rates from 50 Hz to
// 1 kHz. Refusals are allowed only for what the planner cannot change: a
// path that leaves the limits or must jump between IK branches, a target
// out of reach, a move longer than its maximum duration.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "kinematics_reference.hpp"
#include "swingspin/core/planner.hpp"
#include "swingspin/rigfile/rigfile.hpp"

#ifndef SWINGSPIN_TEST_RIGS_DIR
#error "SWINGSPIN_TEST_RIGS_DIR must name the source tree's rigs/ folder"
#endif

namespace swingspin {
namespace {

using test::angle_between;
using test::deg;
using test::fk_matrix;
using test::matrix_of;
using test::show;

constexpr std::array<double, 5> kPeriods_s = {0.001, 0.002, 0.005, 0.01, 0.02};

RigDescription shipped_rig(const std::string& file) {
  auto rig = rigfile::load_rig_file(std::string(SWINGSPIN_TEST_RIGS_DIR) + "/" + file);
  EXPECT_TRUE(rig) << (rig ? "" : rig.error().message);
  return rig ? *rig : RigDescription{};
}

/// The pose where the first and third axes line up (the hanging arm on
/// the gimbals), found from the axes: t2 turns axis 3 onto axis 1.
std::optional<double> singular_t2(const RigDescription& rig) {
  for (int k = -36000; k <= 36000; ++k) {
    const double t2 = deg(k * 0.01);
    if (t2 < rig.joints[1].min_rad || t2 > rig.joints[1].max_rad) {
      continue;
    }
    const Eigen::Matrix3d r2 = test::rodrigues(rig.joints[1].axis_thorax.normalized(), t2);
    const Eigen::Vector3d w3 = r2 * rig.joints[2].axis_thorax.normalized();
    if (w3.cross(rig.joints[0].axis_thorax.normalized()).norm() < 1e-12) {
      return t2;
    }
  }
  return std::nullopt;
}

/// The checks of one plan, from its samples.
void expect_within_limits(const RigDescription& rig, const Plan& plan, const JointAngles& start,
                          const Rotation& target, double dt, const std::string& where) {
  const std::vector<PlanSample>& s = plan.samples();
  ASSERT_FALSE(s.empty()) << where;
  for (std::size_t i = 0; i < 3; ++i) {
    ASSERT_NEAR(s.front().angles_rad[i], start[i], 1e-12) << where << ": does not start there";
  }
  ASSERT_LE(angle_between(fk_matrix(rig, s.back().angles_rad), matrix_of(target)), 1e-6)
      << where << ": does not end at the target";
  for (std::size_t k = 0; k < s.size(); ++k) {
    const std::string at = where + " sample " + std::to_string(k) + " " + show(s[k].angles_rad);
    ASSERT_NEAR(s[k].t_s, static_cast<double>(k) * dt, 1e-9) << at;
    const JointAngles& a = s[k].angles_rad;
    const JointAngles& prev = s[k == 0 ? 0 : k - 1].angles_rad;
    const JointAngles& next = s[k + 1 < s.size() ? k + 1 : k].angles_rad;
    for (std::size_t i = 0; i < 3; ++i) {
      const JointSpec& j = rig.joints[i];
      ASSERT_TRUE(std::isfinite(a[i])) << at;
      ASSERT_GE(a[i], j.min_rad - 1e-12) << at << ": joint " << i + 1 << " below its limit";
      ASSERT_LE(a[i], j.max_rad + 1e-12) << at << ": joint " << i + 1 << " above its limit";
      const ServoMapping& m = j.servo;
      const double units = m.zero_units + m.direction * m.units_per_rad * a[i];
      ASSERT_GE(units, m.min_units - 1e-9) << at << ": servo " << i + 1 << " below its range";
      ASSERT_LE(units, m.max_units + 1e-9) << at << ": servo " << i + 1 << " above its range";
      const double speed = std::abs(a[i] - prev[i]) / dt;
      const double accel = std::abs(next[i] - 2.0 * a[i] + prev[i]) / (dt * dt);
      ASSERT_LE(speed, j.max_speed_rad_s * (1.0 + 1e-9))
          << at << ": joint " << i + 1 << " at " << speed << " rad/s";
      ASSERT_LE(accel, j.max_accel_rad_s2 * (1.0 + 1e-9))
          << at << ": joint " << i + 1 << " at " << accel << " rad/s^2";
    }
  }
}

/// A refusal must be one the planner cannot avoid, said as such.
void expect_unavoidable(const Error& e, const std::string& where) {
  const std::string& m = e.message;
  EXPECT_EQ(m.find("cannot be executed"), std::string::npos)
      << where << ": the planner refused its own plan: " << m;
  const bool path = m.find(" phase") != std::string::npos;
  const bool reach = e.code == ErrorCode::unreachable;
  const bool duration = m.find("the move would take") != std::string::npos;
  EXPECT_TRUE(path || reach || duration) << where << ": " << m;
}

struct Tally {
  int planned = 0;
  int refused = 0;
};

/// Plans one move, checks the plan or the refusal, counts it; `end` (when
/// given) takes the plan's final angles.
void plan_and_check(const RigDescription& rig, const JointAngles& start, const Rotation& target,
                    const PlanOptions& options, const std::string& where, Tally& tally,
                    JointAngles* end = nullptr) {
  auto plan = plan_motion(rig, start, target, options);
  if (!plan) {
    ++tally.refused;
    expect_unavoidable(plan.error(), where);
    return;
  }
  ++tally.planned;
  expect_within_limits(rig, *plan, start, target, options.period_s, where);
  if (end != nullptr) {
    *end = plan->final_angles_rad();
  }
}

/// "gimbal_yxy" for "gimbal_yxy.toml", as a test name.
std::string rig_name(const ::testing::TestParamInfo<const char*>& param) {
  const std::string file(param.param);
  return file.substr(0, file.find('.'));
}

class PlanProperty : public ::testing::TestWithParam<const char*> {};

TEST_P(PlanProperty, RandomMovesFromRandomAndSingularPosesKeepEveryLimit) {
  const RigDescription rig = shipped_rig(GetParam());
  ASSERT_FALSE(HasFailure());
  const std::optional<double> singular = singular_t2(rig);
  test::Random rnd(0x504c414eu);  // "PLAN"
  Tally tally;
  const int cases = test::sweep_cases(600);
  for (int c = 0; c < cases; ++c) {
    JointAngles start = rnd.angles_within(rig);
    if (singular && c % 3 == 0) {
      start[1] = *singular;  // on the singular family, anywhere along it
      if (c % 6 == 0) {
        start = {0.0, *singular, 0.0};
      }
    }
    const JointAngles goal = rnd.angles_within(rig);
    PlanOptions options;
    options.mode = static_cast<PlanMode>(c % 3);
    options.period_s = kPeriods_s[static_cast<std::size_t>(c / 3) % kPeriods_s.size()];
    const std::string where = std::string(GetParam()) + " case " + std::to_string(c) + " " +
                              std::string(to_string(options.mode)) + " at " +
                              std::to_string(options.period_s) + " s from " + show(start) + " to " +
                              show(goal);
    plan_and_check(rig, start, forward_kinematics(mechanism_of(rig), goal), options, where, tally);
    if (HasFatalFailure()) {
      return;
    }
  }
  // Most random moves across the whole joint box plan (the rest leave the
  // limits on the way, or must jump between IK branches).
  EXPECT_GE(tally.planned, cases / 2) << tally.refused << " refused";
}

TEST_P(PlanProperty, ChainsOfSwingsAndSpinsFromTheHangingArmKeepEveryLimit) {
  const RigDescription rig = shipped_rig(GetParam());
  ASSERT_FALSE(HasFailure());
  const Mechanism mechanism = mechanism_of(rig);
  test::Random rnd(0x53455153u);  // "SEQS"
  Tally tally;
  const int chains = test::sweep_cases(160);
  for (int c = 0; c < chains; ++c) {
    JointAngles at{};  // the zero pose: the arm hanging
    PlanOptions options;
    options.period_s = kPeriods_s[static_cast<std::size_t>(c) % kPeriods_s.size()];
    for (int step = 0; step < 4; ++step) {
      const Rotation q = forward_kinematics(mechanism, at);
      const Eigen::Vector3d arm = q * Eigen::Vector3d::UnitY();
      Rotation target = q;
      std::string move;
      if (rnd.uniform(0.0, 1.0) < 0.35) {
        const double angle = rnd.uniform(-180.0, 180.0);
        target = Rotation::from_unit_axis_angle(arm, deg(angle)) * q;
        move = "spin " + std::to_string(angle);
      } else {
        const Eigen::Vector3d axis = arm.cross(rnd.unit_vector()).normalized();
        // Round angles too, as a teacher writes them.
        const double angle = rnd.uniform(0.0, 1.0) < 0.5 ? rnd.uniform(-180.0, 180.0)
                                                         : 15.0 * std::round(rnd.uniform(-12, 12));
        target = Rotation::from_unit_axis_angle(axis, deg(angle)) * q;
        move = "swing " + std::to_string(angle);
      }
      options.mode = rnd.uniform(0.0, 1.0) < 0.75 ? PlanMode::swing_then_spin : PlanMode::direct;
      const std::string where = std::string(GetParam()) + " chain " + std::to_string(c) + " step " +
                                std::to_string(step + 1) + " (" + move + ", " +
                                std::string(to_string(options.mode)) + " at " +
                                std::to_string(options.period_s) + " s) from " + show(at);
      const int refused = tally.refused;
      plan_and_check(rig, at, target, options, where, tally, &at);
      if (HasFatalFailure()) {
        return;
      }
      if (tally.refused != refused) {
        break;  // a sequence stops at its first refused move
      }
    }
  }
  // Not vacuous: the Z-X-Y rig refuses many of these (its limits cut the
  // swings from the hanging arm), the gimbals few.
  EXPECT_GE(tally.planned, chains / 2) << tally.refused << " refused";
}

INSTANTIATE_TEST_SUITE_P(ShippedRigs, PlanProperty,
                         ::testing::Values("gimbal_yxy.toml", "gimbal_yxy_maestro.toml",
                                           "gimbal_yxy_dynamixel.toml",
                                           "flexion_abduction_zxy.toml"),
                         rig_name);

/// The moves of the issue and of the first sweeps, each refused before
/// ("the plan cannot be executed within the limits"), on the gimbal and
/// the Dynamixel rigs, at 100 Hz.
class PlannerRegression : public ::testing::TestWithParam<const char*> {};

TEST_P(PlannerRegression, ASpinOfOneDegreeThenASwingLeavesTheHangingArmWithoutAJump) {
  // home; spin 1; swing 1 0 0 -30; spin 20: the spin of 1 deg at the
  // hanging arm turns joints 1 and 3 by half a degree each; the swing then
  // fixes joint 1 at 0 (its plane), and used to jump it there in one tick
  // (5000 deg/s^2 against 4000).
  const RigDescription rig = shipped_rig(GetParam());
  ASSERT_FALSE(HasFailure());
  const Rotation spun = Rotation::from_unit_axis_angle(Eigen::Vector3d::UnitY(), deg(1.0));
  const Rotation swung =
      Rotation::from_unit_axis_angle(Eigen::Vector3d::UnitX(), deg(-30.0)) * spun;
  const Eigen::Vector3d long_axis = swung * Eigen::Vector3d::UnitY();
  const Rotation spun_again = Rotation::from_unit_axis_angle(long_axis, deg(20.0)) * swung;
  JointAngles at{};
  Tally tally;
  for (const Rotation& target : {spun, swung, spun_again}) {
    const std::string where =
        std::string(GetParam()) + " move " + std::to_string(tally.planned + 1);
    plan_and_check(rig, at, target, PlanOptions{}, where, tally, &at);
    ASSERT_FALSE(HasFailure());
  }
  EXPECT_EQ(tally.planned, 3);
  EXPECT_LE(angle_between(fk_matrix(rig, at), matrix_of(spun_again)), 1e-6);
}

TEST_P(PlannerRegression, ASwingFromTheHangingArmInANearlyFrontalPlane) {
  // isb -0.46 22.16 31.84 from home: joint 1 takes its plane, -0.46 deg,
  // at the first step away from the singular pose (4600 deg/s^2 before).
  const RigDescription rig = shipped_rig(GetParam());
  ASSERT_FALSE(HasFailure());
  const JointAngles goal{-0.0080272812756116974, -0.38669825577722783, 0.5557934706175669};
  Tally tally;
  plan_and_check(rig, JointAngles{}, forward_kinematics(mechanism_of(rig), goal), PlanOptions{},
                 GetParam(), tally);
  EXPECT_EQ(tally.planned, 1);
}

TEST_P(PlannerRegression, ASpinAtTheHangingArmPastTheFirstJointsLimit) {
  // A spin of -131 deg at the hanging arm: joints 1 and 3 share it until
  // joint 1 meets its limit (-60 deg) and joint 3 takes the rest at once, a
  // corner of the exact path between two waypoints (9200 deg/s^2 at 500 Hz
  // before).
  const RigDescription rig = shipped_rig(GetParam());
  ASSERT_FALSE(HasFailure());
  const Rotation target =
      Rotation::from_wxyz(0.41581775760784467, 0.0, -0.90944796028029207, 0.0).value();
  for (const double period_s : kPeriods_s) {
    PlanOptions options;
    options.period_s = period_s;
    Tally tally;
    plan_and_check(rig, JointAngles{}, target, options,
                   std::string(GetParam()) + " at " + std::to_string(period_s) + " s", tally);
    EXPECT_EQ(tally.planned, 1) << period_s;
  }
}

INSTANTIATE_TEST_SUITE_P(GimbalRigs, PlannerRegression,
                         ::testing::Values("gimbal_yxy.toml", "gimbal_yxy_dynamixel.toml"),
                         rig_name);

}  // namespace
}  // namespace swingspin
