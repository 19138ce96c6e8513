// jog's step-key rule (jog_keys.hpp) on the loop's clock, and the
// session's jog move (RigSession::start_joint_move) on the in-process
// simulated rig: a press is one step, a held key moves at most at the jog
// speed in short pieces and stops within 0.1 s of its last repeat, a burst
// of repeats read at once moves one step.
#include <gtest/gtest.h>

#include <cmath>

#include "jog_keys.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/rig/session.hpp"
#include "swingspin/rigfile/rigfile.hpp"

namespace swingspin::app {
namespace {

constexpr double kStep = 0.1;
constexpr double kJog = 0.5;  // rad/s

TEST(JogKeys, APressIsOneStepAndNothingMore) {
  JogKeys k;
  k.key(0, kStep, 1.0, false);
  auto m = k.next(1.0, kJog);
  ASSERT_TRUE(m.has_value());
  EXPECT_DOUBLE_EQ(m->delta_rad, kStep);
  EXPECT_FALSE(m->at_jog_speed);
  EXPECT_FALSE(k.next(1.0, kJog).has_value());
  EXPECT_FALSE(k.next(5.0, kJog).has_value());
}

TEST(JogKeys, PressesApartAreOneStepEachInOrder) {
  JogKeys k;
  k.key(0, kStep, 1.0, false);
  k.key(1, -kStep, 1.15, false);
  k.key(1, -kStep, 1.3, false);  // the same key again, 0.15 s later: a press
  EXPECT_EQ(k.pending_presses(), 3U);
  EXPECT_DOUBLE_EQ(k.next(1.3, kJog)->delta_rad, kStep);
  EXPECT_DOUBLE_EQ(k.next(1.3, kJog)->delta_rad, -kStep);
  EXPECT_DOUBLE_EQ(k.next(1.3, kJog)->delta_rad, -kStep);
  EXPECT_FALSE(k.next(1.3, kJog).has_value());
}

TEST(JogKeys, AHeldKeyGoesOnAtTheJogSpeedAndStopsSoonAfterTheLastRepeat) {
  // Autorepeat as terminals send it: a first delay of 0.5 s, then every
  // 33 ms for a second.
  JogKeys k;
  k.key(2, -kStep, 0.0, false);
  ASSERT_TRUE(k.next(0.0, kJog).has_value());
  // The first step ended long before the first repeat (at rest: a press);
  // the repeats after it come while that step, then the pieces, run.
  k.key(2, -kStep, 0.5, false);
  double last = 0.5;
  for (double t = 0.533; t < 1.5; t += 0.033) {
    k.key(2, -kStep, t, true);
    last = t;
  }
  EXPECT_EQ(k.pending_presses(), 1U);  // the first repeat (after the delay) counts as a press
  ASSERT_TRUE(k.next(last, kJog).has_value());
  // Held: pieces at the jog speed, in the key's direction, while repeats
  // keep coming, and none from kRelease_s after the last one.
  for (double t = 0.6; t < last + JogKeys::kRelease_s - 1e-9; t += 0.01) {
    auto piece = k.next(t, kJog);
    ASSERT_TRUE(piece.has_value()) << t;
    EXPECT_TRUE(piece->at_jog_speed);
    EXPECT_NEAR(piece->delta_rad, -kJog * JogKeys::kPiece_s, 1e-15);
  }
  EXPECT_FALSE(k.next(last + JogKeys::kRelease_s, kJog).has_value());
  EXPECT_FALSE(k.held(last + JogKeys::kRelease_s));
  // The last piece ends within 0.05 s (the session test below): stopped
  // within 0.1 s of the last repeat.
}

TEST(JogKeys, QuickPressesAtRestAreStepsEach) {
  // A press as soon as the last step ended (a quick hand, or a script
  // waiting for the screen) is a step of its own, not a held key.
  JogKeys k;
  for (int i = 0; i < 5; ++i) {
    k.key(0, kStep, 1.0 + 0.04 * i, false);
    auto m = k.next(1.0 + 0.04 * i, kJog);
    ASSERT_TRUE(m.has_value());
    EXPECT_DOUBLE_EQ(m->delta_rad, kStep);
    EXPECT_FALSE(m->at_jog_speed);
  }
  EXPECT_FALSE(k.held(1.2));
}

TEST(JogKeys, ABurstReadAtOnceIsOneStep) {
  JogKeys k;
  for (int i = 0; i < 15; ++i) {
    k.key(2, kStep, 3.0, false);  // read before the first step starts
  }
  EXPECT_EQ(k.pending_presses(), 1U);
  EXPECT_DOUBLE_EQ(k.next(3.0, kJog)->delta_rad, kStep);
  EXPECT_FALSE(k.next(3.0 + JogKeys::kRelease_s, kJog).has_value());
}

TEST(JogKeys, AnotherKeyEndsTheHoldAndDropsPresses) {
  JogKeys k;
  k.key(0, kStep, 1.0, false);
  k.key(0, kStep, 1.03, true);
  k.key(3, -kStep, 1.04, true);
  k.other_key();
  EXPECT_FALSE(k.held(1.05));
  EXPECT_FALSE(k.next(1.05, kJog).has_value());
}

// A held key's piece on the simulated rig: no joint faster than the jog
// speed, over within 0.05 s.
TEST(JogSession, APieceKeepsTheJogSpeedAndEndsWithinItsTime) {
  auto rig = rigfile::load_rig_file(std::string(SWINGSPIN_SOURCE_DIR) + "/rigs/gimbal_yxy.toml");
  ASSERT_TRUE(rig.has_value()) << rig.error().message;
  rig::SessionOptions so;
  auto opened = rig::RigSession::open_simulated(*rig, so);
  ASSERT_TRUE(opened.has_value()) << opened.error().message;
  rig::RigSession& s = **opened;
  const double jog = deg_to_rad(30.0);
  JointAngles target = s.controller().command_rad();
  target[2] += jog * JogKeys::kPiece_s;
  ASSERT_TRUE(s.start_joint_move(target, jog).ok());
  const Plan* plan = s.plan();
  ASSERT_NE(plan, nullptr);
  // Speeds from the samples themselves (finite differences).
  double peak = 0.0;
  for (std::size_t i = 1; i < plan->ticks(); ++i) {
    const auto& a = plan->samples()[i - 1];
    const auto& b = plan->samples()[i];
    peak = std::max(peak, std::abs(b.angles_rad[2] - a.angles_rad[2]) / (b.t_s - a.t_s));
  }
  EXPECT_LE(peak, jog * (1.0 + 1e-9));
  EXPECT_GT(peak, 0.5 * jog);
  // Started when the key was last seen held, it is over (the joint at
  // rest) within 0.1 s of the last repeat, on the loop's clock.
  const double t0 = s.time_s();
  while (!s.move_done()) {
    s.tick(1);
  }
  EXPECT_LE(plan->duration_s(), 0.05 + 1e-9);
  EXPECT_LE(JogKeys::kRelease_s + (s.time_s() - t0), 0.1 + 1e-9);
  EXPECT_NEAR(s.controller().command_rad()[2], target[2], 1e-12);
  // Refused while it moves, and at a speed that is none.
  target[2] += 0.01;
  ASSERT_TRUE(s.start_joint_move(target, jog).ok());
  EXPECT_FALSE(s.start_joint_move(target, jog).ok());
  EXPECT_FALSE(s.start_joint_move(target, 0.0).ok());
}

}  // namespace
}  // namespace swingspin::app
