// IK within the rig's limits and the nearest reachable pose, against
// brute-force references: every 2 pi representative of both hand-derived IK
// branches, a dense 1-D search along a singular family, and a grid search
// over the whole joint box.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>

#include "kinematics_reference.hpp"
#include "swingspin/core/rig.hpp"
#include "test_rigs.hpp"

namespace swingspin {
namespace {

using test::angle_between;
using test::deg;
using test::fk_matrix;
using test::kPi;
using test::kTwoPi;
using test::matrix_of;
using test::show;
using test::squared_move;

constexpr double kInf = std::numeric_limits<double>::infinity();

/// The reference optimum of solve_ik_within_limits away from singular
/// poses: the cheapest combination of 2 pi representatives within the
/// limits, over both IK branches of the original angles t.
std::optional<JointAngles> reference_best(const RigDescription& rig, const JointAngles& t,
                                          bool third_along_first, const JointAngles& current) {
  std::optional<JointAngles> best;
  double best_cost = kInf;
  for (const JointAngles& branch : {t, test::other_branch(t, third_along_first)}) {
    const auto r0 = test::representatives(branch[0], rig.joints[0].min_rad, rig.joints[0].max_rad);
    const auto r1 = test::representatives(branch[1], rig.joints[1].min_rad, rig.joints[1].max_rad);
    const auto r2 = test::representatives(branch[2], rig.joints[2].min_rad, rig.joints[2].max_rad);
    for (const double a : r0) {
      for (const double b : r1) {
        for (const double c : r2) {
          const JointAngles cand{a, b, c};
          const double cost = squared_move(cand, current);
          if (cost < best_cost) {
            best_cost = cost;
            best = cand;
          }
        }
      }
    }
  }
  return best;
}

double singularity_measure(const RigDescription& rig, double t2) {
  return (test::rodrigues(rig.joints[1].axis_thorax.normalized(), t2) *
          rig.joints[2].axis_thorax.normalized())
      .cross(rig.joints[0].axis_thorax.normalized())
      .norm();
}

struct NamedRig {
  RigDescription rig;
  bool third_along_first;
};

std::array<NamedRig, 2> both_rigs() {
  return {NamedRig{test::gimbal_rig(), true}, NamedRig{test::second_rig(), false}};
}

/// A joint with a servo wide enough for any limits within -360..360 deg.
void widen(JointSpec& j, double min_deg, double max_deg) {
  j.min_rad = deg(min_deg);
  j.max_rad = deg(max_deg);
  j.servo.units_per_rad = 1.0 / deg(1.0);  // 1 unit per degree
  j.servo.zero_units = 1500.0;
  j.servo.min_units = 1500.0 - 360.0;
  j.servo.max_units = 1500.0 + 360.0;
}

struct ParsedNearest {
  std::array<double, 4> wxyz{};
  double distance_deg = 0.0;
};

/// Reads "... orientation is [w, x, y, z] (w first), D deg away" from an
/// unreachable message.
std::optional<ParsedNearest> parse_nearest(const std::string& message) {
  const std::size_t at = message.find("nearest reachable orientation is [");
  if (at == std::string::npos) {
    return std::nullopt;
  }
  ParsedNearest p;
  const std::string tail =
      message.substr(at + std::string("nearest reachable orientation is [").size());
  if (std::sscanf(tail.c_str(), "%lf, %lf, %lf, %lf] (w first), %lf deg away",  // NOLINT
                  &p.wxyz[0], &p.wxyz[1], &p.wxyz[2], &p.wxyz[3], &p.distance_deg) != 5) {
    return std::nullopt;
  }
  return p;
}

/// The unreachable error's message says what stops the target and where
/// the nearest reachable orientation is, matching nearest_reachable.
void expect_unreachable_message(const RigDescription& rig, const Rotation& target,
                                const JointAngles& current, const std::string& must_name) {
  auto r = solve_ik_within_limits(rig, target, current);
  ASSERT_FALSE(r.has_value()) << "got " << show(*r);
  EXPECT_EQ(r.error().code, ErrorCode::unreachable);
  const std::string& msg = r.error().message;
  EXPECT_NE(msg.find(must_name), std::string::npos) << msg;
  const auto parsed = parse_nearest(msg);
  ASSERT_TRUE(parsed.has_value()) << msg;
  const NearestReachable near = nearest_reachable(rig, target, current);
  // As printed (a few significant digits).
  const double near_deg = near.distance_rad * 180.0 / kPi;
  EXPECT_NEAR(parsed->distance_deg, near_deg, std::max(0.006, 0.006 * near_deg)) << msg;
  // Printed to 6 decimals: normalise what was read.
  auto said = Rotation::from_quaternion(Quaternion::from_wxyz(parsed->wxyz));
  ASSERT_TRUE(said.has_value()) << msg;
  EXPECT_LE(angle_between(matrix_of(*said), matrix_of(near.q_thorax_humerus)), 1e-5) << msg;
}

/// nearest_reachable is within the limits, consistent, and no farther from
/// the target than the best point of a 5 degree grid over the joint box.
void expect_nearest_no_worse_than_grid(const RigDescription& rig, const Rotation& target,
                                       const JointAngles& seed, const std::string& where) {
  const NearestReachable near = nearest_reachable(rig, target, seed);
  const Eigen::Matrix3d m = matrix_of(target);
  ASSERT_TRUE(test::in_limits(rig, near.angles_rad)) << where << " " << show(near.angles_rad);
  EXPECT_LE(angle_between(matrix_of(near.q_thorax_humerus), fk_matrix(rig, near.angles_rad)), 1e-12)
      << where;
  EXPECT_NEAR(near.distance_rad, angle_between(fk_matrix(rig, near.angles_rad), m), 1e-12) << where;
  const test::GridBest grid = test::grid_nearest(rig, m, deg(5.0));
  EXPECT_LE(near.distance_rad, grid.distance_rad + 1e-9)
      << where << ": nearest_reachable found " << near.distance_rad * 180.0 / kPi << " deg at "
      << show(near.angles_rad) << ", a 5 deg grid " << grid.distance_rad * 180.0 / kPi << " deg at "
      << show(grid.angles);
}

// --- choosing among the solutions --------------------------------------------

TEST(SolveIkWithinLimits, ChoosesTheReachableSolutionNearestTheCurrentPose) {
  for (const NamedRig& r : both_rigs()) {
    test::Random rnd(21);
    int reachable = 0;
    int unreachable = 0;
    for (int i = 0; i < test::sweep_cases(2000); ++i) {
      // Targets from angles up to 40 deg beyond the limits: some unreachable.
      JointAngles t{};
      for (std::size_t j = 0; j < 3; ++j) {
        t[j] =
            rnd.uniform(r.rig.joints[j].min_rad - deg(40.0), r.rig.joints[j].max_rad + deg(40.0));
      }
      if (singularity_measure(r.rig, t[1]) < 1e-4) {
        continue;
      }
      const JointAngles current = rnd.angles_within(r.rig);
      const std::string where = r.rig.name + " case " + std::to_string(i) + " target angles " +
                                show(t) + " current " + show(current);
      const std::optional<JointAngles> expected =
          reference_best(r.rig, t, r.third_along_first, current);
      auto got = solve_ik_within_limits(r.rig, test::orientation_of(r.rig, t), current);
      if (!expected) {
        ++unreachable;
        ASSERT_FALSE(got.has_value()) << where << " got " << show(*got);
        ASSERT_EQ(got.error().code, ErrorCode::unreachable) << where;
        continue;
      }
      ++reachable;
      ASSERT_TRUE(got.has_value()) << where << ": " << got.error().message;
      ASSERT_TRUE(test::in_limits(r.rig, *got)) << where << " got " << show(*got);
      ASSERT_LE(angle_between(fk_matrix(r.rig, *got), fk_matrix(r.rig, t)), 1e-9) << where;
      ASSERT_LE(squared_move(*got, current), squared_move(*expected, current) + 1e-9)
          << where << " got " << show(*got) << ", nearer: " << show(*expected);
    }
    EXPECT_GT(reachable, test::sweep_cases(400)) << r.rig.name;
    EXPECT_GT(unreachable, test::sweep_cases(40)) << r.rig.name;
  }
}

TEST(SolveIkWithinLimits, TakesTheTwoPiRepresentativeThatFitsTheLimits) {
  RigDescription rig = test::gimbal_rig();
  widen(rig.joints[2], 150.0, 330.0);
  ASSERT_TRUE(check_rig(rig).ok());
  // IK reports axial -110 deg; only its representative 250 deg fits.
  const JointAngles t{deg(30.0), deg(-60.0), deg(250.0)};
  auto got = solve_ik_within_limits(rig, test::orientation_of(rig, t), {0.0, 0.0, deg(200.0)});
  ASSERT_TRUE(got.has_value()) << got.error().message;
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR((*got)[i], t[i], 1e-9) << "joint " << i + 1;
  }
}

TEST(SolveIkWithinLimits, TakesTheRepresentativeNearestTheCurrentAngle) {
  RigDescription rig = test::gimbal_rig();
  widen(rig.joints[2], -350.0, 350.0);
  ASSERT_TRUE(check_rig(rig).ok());
  const Rotation target = test::orientation_of(rig, {deg(30.0), deg(-60.0), deg(170.0)});
  // From -170 deg, -190 is 20 deg away and 170 is 340 deg away.
  auto from_negative = solve_ik_within_limits(rig, target, {deg(30.0), deg(-60.0), deg(-170.0)});
  ASSERT_TRUE(from_negative.has_value()) << from_negative.error().message;
  EXPECT_NEAR((*from_negative)[2], deg(-190.0), 1e-9);
  auto from_positive = solve_ik_within_limits(rig, target, {deg(30.0), deg(-60.0), deg(100.0)});
  ASSERT_TRUE(from_positive.has_value()) << from_positive.error().message;
  EXPECT_NEAR((*from_positive)[2], deg(170.0), 1e-9);
}

// --- the singular family -----------------------------------------------------

/// The best member of the family {t1, t2, c - s t1} (c taken modulo 2 pi)
/// within the limits, by a dense search over t1.
std::optional<JointAngles> dense_family_best(const RigDescription& rig, double t2, double c,
                                             double s, const JointAngles& current) {
  std::optional<JointAngles> best;
  double best_cost = kInf;
  const JointSpec& j1 = rig.joints[0];
  const int n = 20000;
  for (int k = -3; k <= 3; ++k) {
    for (int i = 0; i <= n; ++i) {
      const double t1 = j1.min_rad + (j1.max_rad - j1.min_rad) * i / n;
      const JointAngles cand{t1, t2, c + kTwoPi * k - s * t1};
      if (!test::in_limits(rig, cand)) {
        continue;
      }
      const double cost = squared_move(cand, current);
      if (cost < best_cost) {
        best_cost = cost;
        best = cand;
      }
    }
  }
  return best;
}

TEST(SolveIkWithinLimits, HangingArmTakesTheFamilyMemberNearestTheCurrentPose) {
  const RigDescription rig = test::gimbal_rig();
  // By hand: from (40, -10, 20) deg to Ry(100 deg), minimise
  // (t1 - 40)^2 + 10^2 + (100 - t1 - 20)^2: t1 = 60, t3 = 40.
  auto hand = solve_ik_within_limits(rig, Rotation::from_matrix(test::ry(deg(100.0))).value(),
                                     {deg(40.0), deg(-10.0), deg(20.0)});
  ASSERT_TRUE(hand.has_value()) << hand.error().message;
  EXPECT_NEAR((*hand)[0], deg(60.0), 1e-9);
  EXPECT_NEAR((*hand)[1], 0.0, 1e-9);
  EXPECT_NEAR((*hand)[2], deg(40.0), 1e-9);

  test::Random rnd(22);
  for (int i = 0; i < 100; ++i) {
    const double sum = rnd.uniform(-kPi, kPi);
    const JointAngles current = rnd.angles_within(rig);
    const std::string where = "case " + std::to_string(i) + " sum " +
                              std::to_string(sum * 180.0 / kPi) + " current " + show(current);
    auto got = solve_ik_within_limits(rig, Rotation::from_matrix(test::ry(sum)).value(), current);
    ASSERT_TRUE(got.has_value()) << where << ": " << got.error().message;
    ASSERT_TRUE(test::in_limits(rig, *got)) << where << " got " << show(*got);
    EXPECT_NEAR((*got)[1], 0.0, 1e-9) << where;
    EXPECT_NEAR(test::angle_diff((*got)[0] + (*got)[2], sum), 0.0, 1e-9) << where;
    const auto best = dense_family_best(rig, 0.0, sum, 1.0, current);
    ASSERT_TRUE(best.has_value());
    EXPECT_LE(squared_move(*got, current), squared_move(*best, current) + 1e-9)
        << where << " got " << show(*got) << ", nearer: " << show(*best);
  }
}

TEST(SolveIkWithinLimits, OverheadArmTakesTheFamilyMemberNearestTheCurrentPose) {
  const RigDescription rig = test::gimbal_rig();
  test::Random rnd(23);
  for (int i = 0; i < 100; ++i) {
    const double a = rnd.uniform(-kPi, kPi);
    const double c = rnd.uniform(-kPi, kPi);
    // Ry(a) Rx(-pi) Ry(c): the elevation joint at its -180 deg limit, only
    // t1 - t3 = a - c defined.
    const Rotation target =
        Rotation::from_matrix(test::ry(a) * test::rx(-kPi) * test::ry(c)).value();
    const JointAngles current = rnd.angles_within(rig);
    const std::string where = "case " + std::to_string(i) + " current " + show(current);
    auto got = solve_ik_within_limits(rig, target, current);
    ASSERT_TRUE(got.has_value()) << where << ": " << got.error().message;
    ASSERT_TRUE(test::in_limits(rig, *got)) << where << " got " << show(*got);
    EXPECT_NEAR((*got)[1], -kPi, 1e-9) << where;
    EXPECT_NEAR(test::angle_diff((*got)[0] - (*got)[2], a - c), 0.0, 1e-9) << where;
    EXPECT_LE(angle_between(fk_matrix(rig, *got), matrix_of(target)), 1e-9) << where;
    const auto best = dense_family_best(rig, -kPi, c - a, -1.0, current);
    ASSERT_TRUE(best.has_value());
    EXPECT_LE(squared_move(*got, current), squared_move(*best, current) + 1e-9)
        << where << " got " << show(*got) << ", nearer: " << show(*best);
  }
}

// --- unreachable targets -----------------------------------------------------

TEST(SolveIkWithinLimits, GimbalTargetNeedingAxial150IsUnreachableNamingTheAxialLimit) {
  const RigDescription rig = test::gimbal_rig();
  const Rotation target =
      Rotation::from_matrix(test::ry(deg(30.0)) * test::rx(deg(-60.0)) * test::ry(deg(150.0)))
          .value();
  expect_unreachable_message(rig, target, {0.0, 0.0, 0.0}, "axial_rotation");
  auto r = solve_ik_within_limits(rig, target, {0.0, 0.0, 0.0});
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("-100.00..100.00 deg"), std::string::npos) << r.error().message;
  expect_nearest_no_worse_than_grid(rig, target, {0.0, 0.0, 0.0}, "axial 150");
}

TEST(SolveIkWithinLimits, SecondRigBeyondItsFlexionLimitIsUnreachable) {
  const RigDescription rig = test::second_rig();
  // (-120, 0, 0) deg: flexion beyond -90; the other branch (60, 180, 180)
  // is beyond abduction's 170 and axial's 150.
  const Rotation target = test::orientation_of(rig, {deg(-120.0), 0.0, 0.0});
  expect_unreachable_message(rig, target, {0.0, 0.0, 0.0}, "flexion");
  // Flexion stops 30 deg short: the nearest pose is (-90, 0, 0), 30 deg away.
  const NearestReachable near = nearest_reachable(rig, target, {0.0, 0.0, 0.0});
  EXPECT_NEAR(near.distance_rad, deg(30.0), 1e-9);
  expect_nearest_no_worse_than_grid(rig, target, {0.0, 0.0, 0.0}, "flexion -120");
}

TEST(SolveIkWithinLimits, HangingArmBeyondTheAlignedJointsIsUnreachable) {
  RigDescription rig = test::gimbal_rig();
  rig.joints[0].min_rad = deg(-10.0);
  rig.joints[0].max_rad = deg(10.0);
  rig.joints[2].min_rad = deg(-10.0);
  rig.joints[2].max_rad = deg(10.0);
  ASSERT_TRUE(check_rig(rig).ok());
  // Plane + axial reach only -20..20 deg; the target needs 90.
  const Rotation target = Rotation::from_matrix(test::ry(deg(90.0))).value();
  expect_unreachable_message(rig, target, {0.0, 0.0, 0.0}, "plane_of_elevation");
  auto r = solve_ik_within_limits(rig, target, {0.0, 0.0, 0.0});
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("axial_rotation"), std::string::npos) << r.error().message;
  expect_nearest_no_worse_than_grid(rig, target, {0.0, 0.0, 0.0}, "hanging 90");
}

TEST(NearestReachable, IsNoWorseThanAGridSearchOverTheJointBox) {
  for (const NamedRig& r : both_rigs()) {
    test::Random rnd(24);
    int checked = 0;
    for (int i = 0; i < 400 && checked < test::sweep_cases(12); ++i) {
      const JointAngles t = rnd.angles(-kPi, kPi);
      if (singularity_measure(r.rig, t[1]) < 1e-4 ||
          reference_best(r.rig, t, r.third_along_first, t).has_value()) {
        continue;  // reachable
      }
      const JointAngles seed = rnd.angles_within(r.rig);
      const std::string where = r.rig.name + " case " + std::to_string(i) + " target angles " +
                                show(t) + " seed " + show(seed);
      const Rotation target = test::orientation_of(r.rig, t);
      auto got = solve_ik_within_limits(r.rig, target, seed);
      ASSERT_FALSE(got.has_value()) << where;
      EXPECT_EQ(got.error().code, ErrorCode::unreachable) << where;
      expect_nearest_no_worse_than_grid(r.rig, target, seed, where);
      ++checked;
    }
    EXPECT_EQ(checked, test::sweep_cases(12)) << r.rig.name;
  }
}

TEST(NearestReachable, FindsTheLimitJustOutsideItNearTheOverheadPose) {
  // Plane of elevation 1 deg below its -60 limit with the arm almost
  // straight up: the nearest pose is on the limit, 0.0017 deg away, and no
  // point of a 5 deg grid of the joint box is nearer. (How long the search
  // takes is measured by swingspin_bench, nearest_reachable/
  // just_outside_overhead, not here.)
  const RigDescription rig = test::gimbal_rig();
  const JointAngles seed{deg(40.0), deg(-90.0), deg(20.0)};
  const Rotation target = test::orientation_of(rig, {deg(-61.0), deg(-179.9), deg(-5.0)});
  const NearestReachable near = nearest_reachable(rig, target, seed);
  EXPECT_TRUE(test::in_limits(rig, near.angles_rad));
  EXPECT_LE(near.distance_rad, deg(0.01));
  expect_nearest_no_worse_than_grid(rig, target, seed, "plane -61, elevation -179.9");
}

}  // namespace
}  // namespace swingspin
