// The rig session's stepwise moves (start_move, tick, move_done) on the
// simulated backend: the move runs tick by tick as the plan says, is refused
// while another runs or after a stop, and the tick allocates nothing. The
// reference for where the arm is: the simulated model's own forward
// kinematics, and the plan's samples.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstddef>
#include <memory>
#include <thread>

#include "rig_test_support.hpp"
#include "support/allocation_counter.hpp"
#include "swingspin/core/isb.hpp"
#include "swingspin/core/kinematics.hpp"
#include "swingspin/rig/session.hpp"

namespace swingspin::rig {
namespace {

using namespace test;  // NOLINT(google-build-using-namespace): the tests' helpers

std::unique_ptr<RigSession> simulated_session(const RigDescription& rig, double rate_hz = 100.0) {
  SessionOptions so;
  so.rate_hz = rate_hz;
  auto s = RigSession::open_simulated(rig, so);
  EXPECT_TRUE(s.has_value()) << s.error().message;
  return s ? std::move(s).value() : nullptr;
}

Rotation isb_deg(double plane, double elevation, double axial) {
  return rotation_from_isb(plane * kDeg, elevation * kDeg, axial * kDeg);
}

// 90 deg of abduction: the loaded plan runs one sample per tick; after its
// last tick the command is the plan's last sample, and the arm there (the
// model's forward kinematics of its joints) is at the target within the
// servos' deadband.
TEST(SessionSteps, AStartedMoveRunsOneSamplePerTickToTheTarget) {
  const RigDescription rig = gimbal();
  auto session = simulated_session(rig);
  ASSERT_NE(session, nullptr);
  RigSession& s = *session;
  ASSERT_NE(s.simulated_rig(), nullptr);
  EXPECT_TRUE(s.move_done());
  EXPECT_EQ(s.plan(), nullptr);
  const Rotation target = isb_deg(0, 90, 0);
  ASSERT_TRUE(s.start_move(target, PlanMode::swing_then_spin).ok());
  ASSERT_NE(s.plan(), nullptr);
  EXPECT_FALSE(s.move_done());
  const Plan& plan = *s.plan();
  EXPECT_TRUE(plan.target().is_near(target, 1e-12));
  std::size_t ticks = 0;
  while (!s.move_done() && ticks < 10 * plan.ticks()) {
    s.tick();
    ++ticks;
    if (!s.move_done()) {
      // The command follows the plan sample by sample.
      const JointAngles& cmd = s.controller().command_rad();
      const JointAngles& planned = plan.at_tick(ticks).angles_rad;
      for (std::size_t j = 0; j < 3; ++j) {
        ASSERT_EQ(cmd[j], planned[j]) << "tick " << ticks << " joint " << j;
      }
    }
  }
  EXPECT_EQ(ticks, plan.ticks() - 1);
  EXPECT_EQ(s.controller().state(), ControllerState::idle);
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_EQ(s.controller().command_rad()[j], plan.final_angles_rad()[j]);
  }
  EXPECT_TRUE(s.commanded_orientation().is_near(target, 1e-9));
  s.hold(0.5);  // the servos catch up
  const Rotation reached =
      forward_kinematics(mechanism_of(rig), s.simulated_rig()->model().joint_angles_rad());
  EXPECT_LT(reached.angular_distance_rad(target), 1.0 * kDeg);
  EXPECT_TRUE(reached.is_near(s.measured_orientation(), 1e-12));
}

// Rig time moves one period a tick (after the first tick of the run, which
// is at the time the session stands).
TEST(SessionSteps, EachTickMovesRigTimeOnePeriod) {
  auto session = simulated_session(gimbal(), 200.0);
  ASSERT_NE(session, nullptr);
  RigSession& s = *session;
  s.tick();
  const double t1 = s.time_s();
  s.tick(40);
  EXPECT_NEAR(s.time_s() - t1, 40 * 0.005, 1e-12);
  EXPECT_EQ(s.loop_stats().ticks, 41U);
}

// A second move while one runs is refused and changes nothing; so is one
// after a stop, and one the planner cannot make (nothing moves, no time
// passes).
TEST(SessionSteps, AMoveIsRefusedWhileOneRunsAfterAStopOrWhenUnreachable) {
  const RigDescription rig = gimbal();
  auto session = simulated_session(rig);
  ASSERT_NE(session, nullptr);
  RigSession& s = *session;
  ASSERT_TRUE(s.start_move(isb_deg(90, 90, 0), PlanMode::swing_then_spin).ok());
  s.tick(3);
  const Plan* running = s.plan();
  const JointAngles cmd = s.controller().command_rad();
  const Status second = s.start_move(isb_deg(0, 45, 0), PlanMode::swing_then_spin);
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.error().code, ErrorCode::out_of_range);
  EXPECT_NE(second.error().message.find("still moving"), std::string::npos);
  EXPECT_EQ(s.plan(), running);
  EXPECT_EQ(s.controller().command_rad(), cmd);
  EXPECT_EQ(s.controller().state(), ControllerState::moving);
  while (!s.move_done()) {
    s.tick();
  }

  // Beyond the gimbal's reach (plane -90, extension, needs joint 1 at -90
  // against its -60 limit): refused before anything moves.
  const double t = s.time_s();
  const JointAngles before = s.measured_angles_rad();
  const Plan* last = s.plan();
  const Status far = s.start_move(isb_deg(-90, 90, 0), PlanMode::swing_then_spin);
  ASSERT_FALSE(far.ok());
  EXPECT_EQ(far.error().code, ErrorCode::unreachable) << far.error().message;
  EXPECT_EQ(s.time_s(), t);
  EXPECT_EQ(s.measured_angles_rad(), before);
  EXPECT_EQ(s.plan(), last);
  EXPECT_EQ(s.controller().state(), ControllerState::idle);

  s.controller().request_stop();
  s.tick();
  EXPECT_EQ(s.controller().state(), ControllerState::stopped);
  const Status stopped = s.start_move(isb_deg(0, 30, 0), PlanMode::swing_then_spin);
  ASSERT_FALSE(stopped.ok());
  EXPECT_NE(stopped.error().message.find("e-stop is latched"), std::string::npos);
  ASSERT_TRUE(s.recover().ok());
  EXPECT_TRUE(s.start_move(isb_deg(0, 30, 0), PlanMode::swing_then_spin).ok());
}

// A simulated rig paced to the wall clock (--realtime), after a pause of
// the caller (planning, printing): the pause is not run as a burst of
// catch-up ticks, which would hold for no wall time at all, and a hold
// takes at least its own length of wall time. (A lower bound: a loaded
// machine only makes it longer.) Then the paced loop's wake-up latency is
// measured on the wall clock: finite, never negative.
TEST(SessionSteps, APausedRealtimeSessionTakesUpTheWallClockWithoutABurst) {
  SessionOptions so;
  so.rate_hz = 100.0;
  so.realtime = true;
  auto opened = RigSession::open_simulated(gimbal(), so);
  ASSERT_TRUE(opened.has_value()) << opened.error().message;
  RigSession& s = **opened;
  s.hold(0.05);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the caller's pause
  const double rig0 = s.time_s();
  const auto w0 = std::chrono::steady_clock::now();
  s.hold(0.1);
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  EXPECT_NEAR(s.time_s() - rig0, 0.1, 1e-9);
  EXPECT_GE(wall_s, 0.09) << "the hold after a pause ran as a burst of catch-up ticks";
  const drivers::LoopStats st = s.loop_stats();
  EXPECT_GE(st.wake_latency_median_s, 0.0);
  EXPECT_LE(st.wake_latency_median_s, st.wake_latency_max_s);
  EXPECT_TRUE(std::isfinite(st.wake_latency_max_s));
}

// The session's tick (the loop, the controller, the simulated servos) through
// a whole move, the hold after it and a stop: no allocation.
TEST(SessionSteps, TheTickAllocatesNothing) {
  auto session = simulated_session(gimbal());
  ASSERT_NE(session, nullptr);
  RigSession& s = *session;
  ASSERT_TRUE(s.start_move(isb_deg(90, 90, 0), PlanMode::swing_then_spin).ok());
  std::size_t ticks = 0;
  const std::size_t before = control_test::allocation_count();
  while (!s.move_done()) {
    s.tick();
    ++ticks;
  }
  s.tick(200);
  s.hold(0.5);
  s.controller().request_stop();
  s.tick(50);
  const std::size_t after = control_test::allocation_count();
  EXPECT_EQ(after - before, 0U);
  EXPECT_GT(ticks, 50U);
  EXPECT_EQ(s.controller().state(), ControllerState::stopped);
}

}  // namespace
}  // namespace swingspin::rig
