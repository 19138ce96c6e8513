// The e-stop: a stop (requested, or from the e-stop input) freezes the
// command within one tick and latches; plans are refused while stopped;
// acknowledging reseeds the command from where the rig is (the measured
// position on Dynamixel servos, the last command on hobby servos, which
// have no feedback) so that resuming does not jump. Where the servos are is
// read from the simulated rig's own model.
#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "control_fixtures.hpp"
#include "swingspin/core/controller.hpp"
#include "swingspin/core/planner.hpp"

namespace swingspin::control_test {
namespace {

constexpr double kPeriod = 0.01;

/// Half a servo deadband, in joint radians, per joint: the resolution to
/// which a settled servo sits at its command (the sim's defaults: 5 us for
/// hobby servos, 1 count for Dynamixel).
JointAngles deadband_rad(const RigDescription& rig) {
  JointAngles d{};
  for (std::size_t i = 0; i < 3; ++i) {
    const ServoMapping& s = rig.joints[i].servo;
    d[i] = (s.bus == BusKind::dynamixel ? 1.0 : 5.0) / s.units_per_rad;
  }
  return d;
}

/// The largest per-tick change of successive commands, as a fraction of
/// each joint's max speed times the period (<= 1 means no jump).
double worst_step_fraction(const RigDescription& rig, const JointAngles& before,
                           const std::vector<JointAngles>& commands) {
  double worst = 0.0;
  JointAngles prev = before;
  for (const JointAngles& c : commands) {
    for (std::size_t i = 0; i < 3; ++i) {
      worst = std::max(worst, std::abs(c[i] - prev[i]) / (rig.joints[i].max_speed_rad_s * kPeriod));
    }
    prev = c;
  }
  return worst;
}

/// Starts a long move on `d` (from a non-singular pose) and runs it
/// `ticks` ticks in; returns the plan (which must outlive the move).
std::optional<Plan> start_long_move(SimDriver& d, std::size_t ticks) {
  auto pre = d.move_to(isb_target(90, 30, -45), PlanMode::swing_then_spin, 30);
  EXPECT_TRUE(pre.has_value()) << (pre ? "" : pre.error().message);
  auto plan = make_plan(d.rig(), d.controller().command_rad(), isb_target(90, 120, -40), kPeriod);
  if (!plan) {
    return plan;
  }
  EXPECT_GT(plan->ticks(), ticks + 10);
  EXPECT_TRUE(d.controller().load_plan(&*plan));
  for (std::size_t k = 0; k < ticks; ++k) {
    EXPECT_EQ(d.tick().state, ControllerState::moving);
  }
  return plan;
}

TEST(EStop, RequestStopDuringAMoveFreezesTheCommandFromTheNextTick) {
  SimDriver d(load_rig(kGimbalRig), kPeriod);
  ASSERT_TRUE(d.ok());
  const auto plan = start_long_move(d, 25);
  ASSERT_TRUE(plan.has_value());
  const JointAngles frozen = d.controller().command_rad();
  const JointAngles at_stop = d.model().joint_angles_rad();
  // Still travelling: the servos trail the command.
  ASSERT_GT(max_abs_diff(frozen, at_stop), 1.0 * kDeg);
  const std::size_t writes_before = d.recorder().writes().size();

  d.controller().request_stop();
  const JointAngles band = deadband_rad(d.rig());
  std::array<double, 3> towards{};
  for (std::size_t i = 0; i < 3; ++i) {
    towards[i] = frozen[i] >= at_stop[i] ? 1.0 : -1.0;
  }
  for (int k = 0; k < 150; ++k) {
    const TickReport r = d.tick();
    ASSERT_EQ(r.state, ControllerState::stopped) << "tick " << k;
    ASSERT_EQ(r.command_rad, frozen) << "tick " << k;
    // The servos run on to the held command and stop at or before it.
    const JointAngles now = d.model().joint_angles_rad();
    for (std::size_t i = 0; i < 3; ++i) {
      ASSERT_GE(towards[i] * (frozen[i] - now[i]), -band[i] - 1e-9)
          << "joint " << i + 1 << " passed the held command at tick " << k;
    }
  }
  EXPECT_TRUE(d.controller().plan_done());
  // The held command is what reaches the bus, unchanged, every tick.
  const auto& w = d.recorder().writes();
  ASSERT_EQ(w.size(), writes_before + 150);
  for (std::size_t k = writes_before; k < w.size(); ++k) {
    ASSERT_EQ(w[k], w[writes_before]);
  }
  EXPECT_LT(max_abs_diff(angles_of_units(d.rig(), w.back()), frozen), 1e-9);
  // At rest within the deadband of the command.
  const JointAngles rest = d.model().joint_angles_rad();
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_LE(std::abs(rest[i] - frozen[i]), band[i] + 1e-9) << "joint " << i + 1;
  }
  d.hold(0.2);
  EXPECT_LT(max_abs_diff(d.model().joint_angles_rad(), rest), 1e-12);
  EXPECT_EQ(d.sim().bus().rejected_writes(), 0U);
}

TEST(EStop, LoadPlanIsRefusedWhileStopped) {
  SimDriver d(load_rig(kGimbalRig), kPeriod);
  ASSERT_TRUE(d.ok());
  const auto plan = start_long_move(d, 10);
  ASSERT_TRUE(plan.has_value());
  d.controller().request_stop();
  (void)d.tick();
  const JointAngles held = d.controller().command_rad();
  const auto another = make_plan(d.rig(), held, isb_target(0, 45, 0), kPeriod);
  ASSERT_TRUE(another.has_value());
  EXPECT_FALSE(d.controller().load_plan(&*another));
  EXPECT_EQ(d.controller().state(), ControllerState::stopped);
  EXPECT_EQ(d.controller().fault(), ControlFault::none);
  for (int k = 0; k < 20; ++k) {
    EXPECT_EQ(d.tick().command_rad, held);
  }
  // Also a stop requested while idle holds the pose and refuses plans.
  SimDriver idle(load_rig(kZxyRig), kPeriod);
  ASSERT_TRUE(idle.ok());
  idle.controller().request_stop();
  EXPECT_EQ(idle.tick().state, ControllerState::stopped);
  const auto from_idle =
      make_plan(idle.rig(), idle.controller().command_rad(), isb_target(90, 45, 0), kPeriod);
  ASSERT_TRUE(from_idle.has_value());
  EXPECT_FALSE(idle.controller().load_plan(&*from_idle));
  EXPECT_EQ(idle.controller().state(), ControllerState::stopped);
}

TEST(EStop, AcknowledgeOnHobbyServosReseedsFromTheLastCommand) {
  SimDriver d(load_rig(kGimbalRig), kPeriod);
  ASSERT_TRUE(d.ok());
  ASSERT_FALSE(d.sim().bus().has_position_feedback());
  const auto plan = start_long_move(d, 25);
  ASSERT_TRUE(plan.has_value());
  d.controller().request_stop();
  (void)d.tick();
  const JointAngles frozen = d.controller().command_rad();
  // Acknowledged at once, while the servos still trail the command: with no
  // feedback, where the rig "is" is the last command, not the true position.
  ASSERT_GT(max_abs_diff(frozen, d.model().joint_angles_rad()), 0.5 * kDeg);
  ASSERT_TRUE(d.controller().acknowledge_stop());
  EXPECT_EQ(d.controller().state(), ControllerState::idle);
  EXPECT_LT(max_abs_diff(d.controller().command_rad(), frozen), 1e-9);

  // A new plan from the command runs with no jump.
  const JointAngles resume_from = d.controller().command_rad();
  const auto next = make_plan(d.rig(), resume_from, isb_target(0, 60, -30), kPeriod);
  ASSERT_TRUE(next.has_value());
  ASSERT_TRUE(d.controller().load_plan(&*next));
  std::vector<JointAngles> commands;
  while (!d.controller().plan_done()) {
    commands.push_back(d.tick().command_rad);
  }
  ASSERT_GT(commands.size(), 10U);
  EXPECT_LE(worst_step_fraction(d.rig(), frozen, commands), 1.0 + 1e-9);
  EXPECT_EQ(d.controller().fault(), ControlFault::none);
  EXPECT_EQ(d.sim().bus().rejected_writes(), 0U);
}

TEST(EStop, AcknowledgeOnDynamixelServosReseedsFromTheMeasuredPosition) {
  SimDriver d(load_rig(kZxyRig), kPeriod);
  ASSERT_TRUE(d.ok());
  ASSERT_TRUE(d.sim().bus().has_position_feedback());
  const auto plan = start_long_move(d, 20);
  ASSERT_TRUE(plan.has_value());
  d.controller().request_stop();
  (void)d.tick();
  const JointAngles frozen = d.controller().command_rad();
  const JointAngles measured = d.model().joint_angles_rad();
  ASSERT_GT(max_abs_diff(frozen, measured), 0.5 * kDeg) << "the servos should trail the command";
  ASSERT_TRUE(d.controller().acknowledge_stop());
  EXPECT_EQ(d.controller().state(), ControllerState::idle);
  // Present Position is whole counts: within half a count of the truth.
  const JointAngles seeded = d.controller().command_rad();
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(seeded[i], measured[i], 0.5 / d.rig().joints[i].servo.units_per_rad + 1e-9)
        << "joint " << i + 1;
  }
  // From there, every command step is within the speed limit (the first
  // measured from where the servos were when acknowledged), and the servos
  // do not jump either.
  const auto next = make_plan(d.rig(), seeded, isb_target(0, 45, 20), kPeriod);
  ASSERT_TRUE(next.has_value());
  ASSERT_TRUE(d.controller().load_plan(&*next));
  std::vector<JointAngles> commands;
  JointAngles prev_actual = d.model().joint_angles_rad();
  double worst_actual = 0.0;
  while (!d.controller().plan_done()) {
    commands.push_back(d.tick().command_rad);
    const JointAngles now = d.model().joint_angles_rad();
    for (std::size_t i = 0; i < 3; ++i) {
      worst_actual = std::max(worst_actual, std::abs(now[i] - prev_actual[i]) /
                                                (d.rig().joints[i].max_speed_rad_s * kPeriod));
    }
    prev_actual = now;
  }
  ASSERT_GT(commands.size(), 10U);
  EXPECT_LE(worst_step_fraction(d.rig(), seeded, commands), 1.0 + 1e-9);
  EXPECT_LE(worst_actual, 1.0 + 1e-9);
  EXPECT_EQ(d.controller().fault(), ControlFault::none);
}

TEST(EStop, AcknowledgeAfterTheServosSettledResumesWithoutAJumpOnBothRigs) {
  for (const char* path : {kGimbalRig, kZxyRig}) {
    SCOPED_TRACE(path);
    SimDriver d(load_rig(path), kPeriod);
    ASSERT_TRUE(d.ok());
    const auto plan = start_long_move(d, 30);
    ASSERT_TRUE(plan.has_value());
    d.controller().request_stop();
    d.hold(0.5);
    const JointAngles held = d.controller().command_rad();
    ASSERT_TRUE(d.controller().acknowledge_stop());
    const JointAngles band = deadband_rad(d.rig());
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_LE(std::abs(d.controller().command_rad()[i] - held[i]), band[i] + 1e-9);
    }
    const auto next =
        make_plan(d.rig(), d.controller().command_rad(), isb_target(30, 70, 10), kPeriod);
    ASSERT_TRUE(next.has_value());
    ASSERT_TRUE(d.controller().load_plan(&*next));
    std::vector<JointAngles> commands;
    while (!d.controller().plan_done()) {
      commands.push_back(d.tick().command_rad);
    }
    EXPECT_LE(worst_step_fraction(d.rig(), held, commands), 1.0 + 1e-9);
    EXPECT_EQ(d.controller().state(), ControllerState::idle);
    EXPECT_EQ(d.controller().fault(), ControlFault::none);
  }
}

TEST(EStop, AnAssertedInputLatchesTheStopAndAcknowledgeFailsWhileItIsAsserted) {
  SimDriver d(load_rig(kGimbalRig), kPeriod);
  ASSERT_TRUE(d.ok());
  const auto plan = start_long_move(d, 15);
  ASSERT_TRUE(plan.has_value());
  const JointAngles before = d.controller().command_rad();
  d.estop().pressed = true;
  const TickReport pressed = d.tick();
  EXPECT_EQ(pressed.state, ControllerState::stopped);
  EXPECT_EQ(pressed.command_rad, before);
  EXPECT_TRUE(d.controller().plan_done());
  EXPECT_FALSE(d.controller().acknowledge_stop());
  EXPECT_EQ(d.controller().state(), ControllerState::stopped);

  // Released: still latched until acknowledged.
  d.estop().pressed = false;
  for (int k = 0; k < 50; ++k) {
    const TickReport r = d.tick();
    ASSERT_EQ(r.state, ControllerState::stopped);
    ASSERT_EQ(r.command_rad, before);
  }
  // Pressed again: acknowledging is refused while it is held down.
  d.estop().pressed = true;
  (void)d.tick();
  EXPECT_FALSE(d.controller().acknowledge_stop());
  EXPECT_EQ(d.tick().state, ControllerState::stopped);
  d.estop().pressed = false;
  EXPECT_TRUE(d.controller().acknowledge_stop());
  EXPECT_EQ(d.controller().state(), ControllerState::idle);
  EXPECT_EQ(d.tick().state, ControllerState::idle);
  // Asserted while idle, it stops too.
  d.estop().pressed = true;
  EXPECT_EQ(d.tick().state, ControllerState::stopped);
  d.estop().pressed = false;
  EXPECT_EQ(d.tick().state, ControllerState::stopped);
  EXPECT_TRUE(d.controller().acknowledge_stop());
  EXPECT_EQ(d.tick().state, ControllerState::idle);
}

// The unpowered hold: with the servo power cut, the controller writes
// nothing (counted on the bus the controller drives), refuses plans and
// streamed commands, acknowledges into Inactive, and after start() writes
// again from the pose measured then, not from the command it held. The
// control: the stopped tick before the power cut still writes.
TEST(EStop, AnUnpoweredHoldWritesNothingUntilStartedAgainFromTheMeasuredPose) {
  SimDriver d(load_rig(kZxyRig), kPeriod);
  ASSERT_TRUE(d.ok());
  const auto plan = start_long_move(d, 20);
  ASSERT_TRUE(plan.has_value());
  d.controller().request_stop();
  const std::uint64_t stop_tick_before = d.recorder().attempts();
  const TickReport stop_tick = d.tick();
  ASSERT_EQ(stop_tick.state, ControllerState::stopped);
  EXPECT_TRUE(stop_tick.wrote) << "a powered stop holds by writing the held command";
  EXPECT_EQ(d.recorder().attempts(), stop_tick_before + 1U);
  const JointAngles held = d.controller().command_rad();

  // The power is cut: the servos go limp where they stand (behind the
  // command: they were trailing it).
  d.controller().hold_unpowered();
  d.sim().bus().deactivate();
  const std::uint64_t before = d.recorder().attempts();
  for (int k = 0; k < 500; ++k) {
    const TickReport r = d.tick();
    EXPECT_FALSE(r.wrote);
    EXPECT_TRUE(r.unpowered);
    EXPECT_EQ(r.state, ControllerState::stopped);
  }
  EXPECT_EQ(d.recorder().attempts(), before) << "commands were written to unpowered servos";
  const auto other =
      make_plan(d.rig(), d.controller().command_rad(), isb_target(0, 45, 20), kPeriod);
  ASSERT_TRUE(other.has_value());
  EXPECT_FALSE(d.controller().load_plan(&*other));
  EXPECT_FALSE(d.controller().stream_command(d.controller().command_rad()));

  // Acknowledged while still unpowered: the latch clears, but it lands
  // Inactive and still writes nothing.
  ASSERT_TRUE(d.controller().acknowledge_stop());
  EXPECT_EQ(d.controller().state(), ControllerState::inactive);
  for (int k = 0; k < 50; ++k) {
    EXPECT_FALSE(d.tick().wrote);
  }
  EXPECT_EQ(d.recorder().attempts(), before);

  // Powered again: started from the measured pose, the writes resume from
  // there (not from the held command, more than half a degree away).
  const JointAngles measured = angles_of_units(d.rig(), *d.sim().bus().read_positions());
  ASSERT_GT(max_abs_diff(held, measured), 0.5 * kDeg) << "the servos should trail the command";
  ASSERT_TRUE(d.controller().start(measured));
  EXPECT_FALSE(d.controller().unpowered());
  const TickReport first = d.tick();
  ASSERT_TRUE(first.wrote);
  EXPECT_EQ(first.state, ControllerState::idle);
  EXPECT_EQ(d.recorder().attempts(), before + 1U);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(angles_of_units(d.rig(), first.command_units)[i], measured[i], 1e-9)
        << "joint " << i + 1;
  }
}

}  // namespace
}  // namespace swingspin::control_test
