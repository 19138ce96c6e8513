// A lesson planned whole (rig::plan_lesson): every move from where the one
// before ends, the first that cannot run refused with the line, the target
// in ISB degrees, the rig-file key and the nearest reachable pose; the facts
// shown before a move (large joint travel near the hanging pose); a move
// that ends short of its target (a servo too slow to follow) named as such;
// a plan run only from where it starts. References: forward kinematics of
// the plans' samples, the geometry of the gimbal (an axial rotation beyond
// the axial joint's limit is nearest at the limit, the difference being a
// turn about the long axis), and the simulated model's own joint angles.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "rig_test_support.hpp"
#include "swingspin/core/isb.hpp"
#include "swingspin/core/kinematics.hpp"
#include "swingspin/rig/lesson.hpp"
#include "swingspin/rig/session.hpp"

namespace swingspin::rig {
namespace {

using namespace test;  // NOLINT(google-build-using-namespace): the tests' helpers

Rotation isb_deg(double plane, double elevation, double axial) {
  return rotation_from_isb(plane * kDeg, elevation * kDeg, axial * kDeg);
}

LessonMove at(const Rotation& q, const std::string& where) {
  return LessonMove{q, PlanMode::swing_then_spin, where, where, 0.0};
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// Three reachable moves and an unreachable fourth: the lesson is refused as
// a whole, naming the fourth line, its target in ISB degrees, the rig-file
// key that stops it (axial_rotation's max_deg, 100 in the file, 170 needed)
// and the nearest reachable pose: the same arm with the axial rotation at
// its limit, 70 deg away (a turn about the long axis only).
TEST(Lesson, AnUnreachableFourthLineRefusesTheWholeLesson) {
  const RigDescription rig = gimbal();
  const std::vector<LessonMove> moves{
      at(isb_deg(0, 30, 0), "l.seq:1"), at(isb_deg(0, 60, 0), "l.seq:2"),
      at(isb_deg(90, 90, 0), "l.seq:3"), at(isb_deg(90, 90, 170), "l.seq:4")};
  auto planned = plan_lesson(rig, "rigs/gimbal_yxy.toml", {0.0, 0.0, 0.0}, moves);
  ASSERT_FALSE(planned.has_value());
  const std::string& m = planned.error().message;
  EXPECT_EQ(planned.error().code, ErrorCode::unreachable);
  EXPECT_TRUE(m.starts_with("l.seq:4")) << m;
  EXPECT_TRUE(contains(m, "nothing has moved")) << m;
  EXPECT_TRUE(contains(m, "the target: plane 90.0, elevation 90.0, axial 170.0 deg (ISB)")) << m;
  EXPECT_TRUE(contains(m, "from plane 90.0, elevation 90.0, axial 0.0 deg (ISB)")) << m;
  EXPECT_TRUE(contains(m,
                       "nearest pose this rig can reach: plane 90.0, elevation 90.0, axial "
                       "100.0 deg (ISB), 70.0 deg away"))
      << m;
  EXPECT_TRUE(contains(m, "max_deg of the [[joint]] named \"axial_rotation\" from 100.0 to 170.0"))
      << m;
  EXPECT_TRUE(contains(m, "rigs/gimbal_yxy.toml")) << m;
  EXPECT_FALSE(contains(m, "(w first)")) << m;  // no quaternion for a teacher
}

// Each move is planned from the final joint angles of the one before, and
// each plan ends at its target (forward kinematics of its last sample).
TEST(Lesson, EveryMoveStartsWhereTheOneBeforeEnds) {
  const RigDescription rig = load_rig("rigs/flexion_abduction_zxy.toml");
  const Mechanism mech = mechanism_of(rig);
  const std::vector<LessonMove> moves{at(isb_deg(90, 90, 0), "1"), at(isb_deg(0, 90, 0), "2"),
                                      at(Rotation::identity(), "3"), at(isb_deg(0, 45, 20), "4")};
  auto planned = plan_lesson(rig, "x.toml", {0.0, 0.0, 0.0}, moves);
  ASSERT_TRUE(planned.has_value()) << planned.error().message;
  ASSERT_EQ(planned->size(), moves.size());
  JointAngles from{0.0, 0.0, 0.0};
  for (std::size_t k = 0; k < moves.size(); ++k) {
    const Plan& p = (*planned)[k].plan;
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_NEAR(p.at_tick(0).angles_rad[i], from[i], 1e-12) << "move " << k << " joint " << i;
    }
    EXPECT_LT(forward_kinematics(mech, p.final_angles_rad()).angular_distance_rad(moves[k].target),
              1e-6)
        << "move " << k;
    from = p.final_angles_rad();
  }
}

// Near the hanging pose a gimbal turns its first and third joints about
// 90 deg for a turn of 1.5708 deg about the thorax's Z axis: the move is
// flagged. The arm's turn along the path is at least the net angle (the
// rotation's own, 1.5708 deg); a plain 90 deg flexion on the Z-X-Y rig is
// not flagged (one joint, 90 deg, for 90 deg).
TEST(Lesson, ALargeJointTravelForASmallTurnIsFlagged) {
  const RigDescription rig = gimbal();
  auto small = Rotation::from_axis_angle({0.0, 0.0, 1.0}, 1.5708 * kDeg);
  ASSERT_TRUE(small.has_value());
  auto planned = plan_lesson(rig, "x.toml", {0.0, 0.0, 0.0}, {at(*small, "small")});
  ASSERT_TRUE(planned.has_value()) << planned.error().message;
  const MoveFacts& f = planned->front().facts;
  EXPECT_TRUE(f.large_joint_travel);
  EXPECT_GE(f.turn_rad, 1.5708 * kDeg - 1e-9);
  EXPECT_LT(f.turn_rad, 1.05 * 1.5708 * kDeg);
  EXPECT_GT(std::max({f.travel_rad[0], f.travel_rad[1], f.travel_rad[2]}), 45.0 * kDeg);
  const std::string text = large_travel_text(rig, f);
  EXPECT_TRUE(contains(text, "plane_of_elevation")) << text;
  EXPECT_TRUE(contains(text, "the arm turns 1.6 deg")) << text;

  const RigDescription zxy = load_rig("rigs/flexion_abduction_zxy.toml");
  // A swing of 90 deg about the thorax's Z axis: forward flexion.
  auto forward = Rotation::from_axis_angle({0.0, 0.0, 1.0}, 90.0 * kDeg);
  ASSERT_TRUE(forward.has_value());
  auto flexion = plan_lesson(zxy, "x.toml", {0.0, 0.0, 0.0}, {at(*forward, "flex")});
  ASSERT_TRUE(flexion.has_value()) << flexion.error().message;
  const MoveFacts& g = flexion->front().facts;
  EXPECT_FALSE(g.large_joint_travel);
  EXPECT_NEAR(g.turn_rad, 90.0 * kDeg, 1e-3);
  EXPECT_NEAR(g.travel_rad[0], 90.0 * kDeg, 1e-6);
  EXPECT_TRUE(large_travel_text(zxy, g).empty());
}

// Servos at 5% of their rated speed cannot follow the plan: the move ends
// (after the settle timeout) far from its target, beyond the sum of the
// deadbands, and short_of_target says so, naming the joint that lags; the
// model's own joint angle is the reference. At full speed: within.
TEST(Lesson, AMoveThatEndsShortOfItsTargetIsNamed) {
  const RigDescription rig = gimbal();
  auto planned =
      plan_lesson(rig, "rigs/gimbal_yxy.toml", {0.0, 0.0, 0.0}, {at(isb_deg(0, 90, 0), "up")});
  ASSERT_TRUE(planned.has_value()) << planned.error().message;
  for (const double speed : {1.0, 0.05}) {
    SessionOptions so;
    so.sim.speed_factor = speed;
    auto s = RigSession::open_simulated(rig, so);
    ASSERT_TRUE(s.has_value()) << s.error().message;
    auto m = (*s)->run_plan(planned->front().plan);
    ASSERT_TRUE(m.has_value()) << m.error().message;
    const double model_elevation = (*s)->simulated_rig()->model().joint_angles_rad()[1];
    const auto text = short_of_target(rig, "rigs/gimbal_yxy.toml", planned->front(), *m,
                                      (*s)->settle_tolerance_rad());
    if (speed == 1.0) {
      EXPECT_FALSE(text.has_value()) << *text;
      continue;
    }
    // Reference: the model lags far behind the -90 deg command.
    ASSERT_GT(std::abs(model_elevation + 90.0 * kDeg), 10.0 * kDeg);
    ASSERT_TRUE(text.has_value());
    EXPECT_TRUE(contains(*text, "the move ended")) << *text;
    EXPECT_TRUE(contains(*text, "joint 2 (elevation)")) << *text;
    EXPECT_TRUE(contains(*text, "commanded -90.0 deg")) << *text;
    EXPECT_TRUE(contains(*text, "per_deg")) << *text;
  }
}

// A plan made from another pose is not run: nothing moves.
TEST(Lesson, APlanIsRunOnlyFromWhereItStarts) {
  const RigDescription rig = gimbal();
  auto from_elsewhere = plan_lesson(rig, "x.toml", {0.0, -0.5, 0.0}, {at(isb_deg(0, 90, 0), "a")});
  ASSERT_TRUE(from_elsewhere.has_value()) << from_elsewhere.error().message;
  auto s = RigSession::open_simulated(rig, SessionOptions{});
  ASSERT_TRUE(s.has_value()) << s.error().message;
  const JointAngles before = (*s)->simulated_rig()->model().joint_angles_rad();
  auto m = (*s)->run_plan(from_elsewhere->front().plan);
  ASSERT_FALSE(m.has_value());
  EXPECT_EQ(m.error().code, ErrorCode::invalid_state);
  EXPECT_TRUE(contains(m.error().message, "nothing moved")) << m.error().message;
  const JointAngles after = (*s)->simulated_rig()->model().joint_angles_rad();
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(after[i], before[i]);
  }
}

}  // namespace
}  // namespace swingspin::rig
