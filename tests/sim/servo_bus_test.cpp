// The simulated servo bus against hand-computed expectations: rated speed
// (v = 400 deg/s * 10 us/deg = 4000 us/s for the gimbal), the first-order
// lag (error times exp(-t / tau)), the deadband, the lifecycle and the
// rejection of bad writes.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

#include "sim_test_rigs.hpp"
#include "swingspin/sim/sim_clock.hpp"
#include "swingspin/sim/sim_servo_bus.hpp"

namespace swingspin::sim {
namespace {

using sim_test::gimbal_rig;
using sim_test::kGimbalSpeedUsPerS;
using sim_test::kGimbalZeroUs;
using sim_test::zxy_dynamixel_rig;
using Units = ServoBus::Units;

constexpr double kTau = 0.020;  // the hobby servo default
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Bench {
  SimClock clock;
  std::unique_ptr<SimServoBus> bus;
};

std::unique_ptr<Bench> make_bench(const RigDescription& rig, const SimServoBusConfig& config) {
  auto b = std::make_unique<Bench>();
  auto bus = SimServoBus::create(rig, b->clock, config);
  EXPECT_TRUE(bus.has_value()) << (bus ? "" : bus.error().message);
  b->bus = std::move(bus).value();
  return b;
}

std::unique_ptr<Bench> gimbal_bench() {
  return make_bench(gimbal_rig(), default_bus_config(gimbal_rig()));
}

constexpr Units kZeroUs{kGimbalZeroUs[0], kGimbalZeroUs[1], kGimbalZeroUs[2]};

TEST(SimServoBus, StartsInactiveAtTheUnitsOfJointAngleZero) {
  auto b = gimbal_bench();
  EXPECT_EQ(b->bus->state(), DeviceState::inactive);
  EXPECT_EQ(b->bus->fault(), DeviceFault::none);
  EXPECT_EQ(b->bus->actual_units(), kZeroUs);
  EXPECT_FALSE(b->bus->has_position_feedback());
  EXPECT_FALSE(b->bus->read_positions().has_value()) << "a pulse driver knows no position yet";
  EXPECT_FALSE(b->bus->commanded_units().has_value());
}

TEST(SimServoBus, DefaultDynamicsFollowTheBusKind) {
  EXPECT_EQ(default_dynamics(BusKind::bridge_pwm).deadband_units, 5.0);
  EXPECT_EQ(default_dynamics(BusKind::maestro).deadband_units, 5.0);
  EXPECT_EQ(default_dynamics(BusKind::bridge_pwm).lag_time_constant_s, 0.020);
  EXPECT_EQ(default_dynamics(BusKind::dynamixel).deadband_units, 1.0);
  EXPECT_EQ(default_dynamics(BusKind::dynamixel).speed_factor, 1.0);
  auto b = gimbal_bench();
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_NEAR(b->bus->rated_speed_units_s(j), kGimbalSpeedUsPerS, 1e-9);
  }
}

TEST(SimServoBus, LargeStepRunsAtTheRatedSpeed) {
  auto b = gimbal_bench();
  ASSERT_TRUE(b->bus->activate(kZeroUs));
  ASSERT_TRUE(b->bus->write_targets({kZeroUs[0] + 1000.0, kZeroUs[1], kZeroUs[2]}));
  // The lag saturates while the error exceeds about v * tau = 80 us, so for
  // the first ~0.23 s the servo moves at exactly 4000 us/s.
  for (const double t : {0.05, 0.1, 0.15, 0.2}) {
    b->clock.sleep_until(t);
    const Units u = b->bus->actual_units();
    EXPECT_NEAR(u[0], kZeroUs[0] + kGimbalSpeedUsPerS * t, 1e-9) << "t = " << t;
    EXPECT_EQ(u[1], kZeroUs[1]);
    EXPECT_EQ(u[2], kZeroUs[2]);
  }
}

TEST(SimServoBus, LargeStepSettlesWithinTheDeadbandAfterTheLagTail) {
  auto b = gimbal_bench();
  ASSERT_TRUE(b->bus->activate(kZeroUs));
  const double target = kZeroUs[0] + 1000.0;
  ASSERT_TRUE(b->bus->write_targets({target, kZeroUs[1], kZeroUs[2]}));
  // At rated speed alone it would arrive at 0.25 s; the lag's tail delays it.
  b->clock.sleep_until(0.25);
  EXPECT_GT(target - b->bus->actual_units()[0], 5.0);
  b->clock.sleep_until(0.5);
  const double settled = b->bus->actual_units()[0];
  EXPECT_LE(std::abs(target - settled), 5.0);
  b->clock.sleep_until(5.0);
  EXPECT_EQ(b->bus->actual_units()[0], settled) << "a servo within its deadband stays put";
}

TEST(SimServoBus, NeverExceedsTheRatedSpeedAtAnySubstep) {
  for (const RigDescription& rig : {gimbal_rig(), zxy_dynamixel_rig()}) {
    auto b = make_bench(rig, default_bus_config(rig));
    const Units start = b->bus->actual_units();
    ASSERT_TRUE(b->bus->activate(start));
    Units target{};
    for (std::size_t j = 0; j < 3; ++j) {
      target[j] = rig.joints[j].servo.to_units(0.9 * rig.joints[j].max_rad);
    }
    ASSERT_TRUE(b->bus->write_targets(target));
    // Look every quarter substep, so partial steps are checked too.
    const double dt = 0.125e-3;
    Units before = start;
    double fastest = 0.0;
    for (int i = 1; i <= 8000; ++i) {
      b->clock.sleep_until(i * dt);
      const Units now = b->bus->actual_units();
      for (std::size_t j = 0; j < 3; ++j) {
        const double speed = std::abs(now[j] - before[j]) / dt;
        const double rated = b->bus->rated_speed_units_s(j);
        EXPECT_LE(speed, rated * (1.0 + 1e-9)) << rig.name << " joint " << j << " at " << i * dt;
        fastest = std::max(fastest, speed / rated);
      }
      before = now;
    }
    EXPECT_GT(fastest, 0.999) << rig.name << ": the limit is reached, not just respected";
  }
}

TEST(SimServoBus, SpeedFactorScalesTheRatedSpeed) {
  SimServoBusConfig config = default_bus_config(gimbal_rig());
  for (ServoDynamics& d : config.servos) {
    d.speed_factor = 0.5;
  }
  auto b = make_bench(gimbal_rig(), config);
  ASSERT_TRUE(b->bus->activate(kZeroUs));
  ASSERT_TRUE(b->bus->write_targets({kZeroUs[0], kZeroUs[1] - 1000.0, kZeroUs[2]}));
  b->clock.sleep_until(0.2);
  EXPECT_NEAR(b->bus->actual_units()[1], kZeroUs[1] - 0.5 * kGimbalSpeedUsPerS * 0.2, 1e-9);
}

TEST(SimServoBus, SmallStepFollowsTheLagTimeConstant) {
  auto b = gimbal_bench();
  ASSERT_TRUE(b->bus->activate(kZeroUs));
  // 40 us: the lag's initial rate 40 / tau = 2000 us/s is below the 4000
  // us/s limit, so the response is the pure exponential 1 - exp(-t / tau).
  const double step = 40.0;
  ASSERT_TRUE(b->bus->write_targets({kZeroUs[0], kZeroUs[1], kZeroUs[2] + step}));
  b->clock.sleep_until(kTau);
  EXPECT_NEAR(b->bus->actual_units()[2] - kZeroUs[2], step * (1.0 - std::exp(-1.0)), 1e-9)
      << "63.2% of the step after one time constant";
  // Between grid points too (the partial step is exact).
  b->clock.sleep_until(1.5 * kTau + 0.1e-3);
  EXPECT_NEAR(b->bus->actual_units()[2] - kZeroUs[2],
              step * (1.0 - std::exp(-(1.5 * kTau + 0.1e-3) / kTau)), 1e-9);
  b->clock.sleep_until(2.0 * kTau);
  EXPECT_NEAR(b->bus->actual_units()[2] - kZeroUs[2], step * (1.0 - std::exp(-2.0)), 1e-9);
  // The move ends where the error enters the 5 us band.
  b->clock.sleep_until(1.0);
  const double error = kZeroUs[2] + step - b->bus->actual_units()[2];
  EXPECT_LE(error, 5.0);
  EXPECT_GT(error, 4.8);
}

TEST(SimServoBus, WithoutLagItRunsAtRatedSpeedRightToTheCommand) {
  SimServoBusConfig config = default_bus_config(gimbal_rig());
  config.servos[0].lag_time_constant_s = 0.0;
  config.servos[0].deadband_units = 0.0;
  auto b = make_bench(gimbal_rig(), config);
  ASSERT_TRUE(b->bus->activate(kZeroUs));
  ASSERT_TRUE(b->bus->write_targets({kZeroUs[0] + 1000.0, kZeroUs[1], kZeroUs[2]}));
  b->clock.sleep_until(0.2495);
  EXPECT_NEAR(b->bus->actual_units()[0], kZeroUs[0] + 998.0, 1e-9);
  b->clock.sleep_until(0.2505);
  EXPECT_NEAR(b->bus->actual_units()[0], kZeroUs[0] + 1000.0, 1e-9);
}

TEST(SimServoBus, CommandsWithinTheDeadbandDoNotMoveIt) {
  auto b = gimbal_bench();
  ASSERT_TRUE(b->bus->activate(kZeroUs));
  ASSERT_TRUE(b->bus->write_targets({kZeroUs[0] + 4.0, kZeroUs[1] - 5.0, kZeroUs[2] + 1.0}));
  b->clock.sleep_until(1.0);
  EXPECT_EQ(b->bus->actual_units(), kZeroUs);
  ASSERT_TRUE(b->bus->write_targets({kZeroUs[0] + 6.0, kZeroUs[1] - 5.0, kZeroUs[2] + 1.0}));
  b->clock.sleep_until(2.0);
  const Units u = b->bus->actual_units();
  // 6 us is outside the 5 us band: it moves, and stops once within it.
  EXPECT_GE(u[0], kZeroUs[0] + 1.0 - 1e-12);
  EXPECT_LT(u[0], kZeroUs[0] + 1.2);
  EXPECT_EQ(u[1], kZeroUs[1]);
  EXPECT_EQ(u[2], kZeroUs[2]);
}

TEST(SimServoBus, DynamixelDeadbandIsOneCount) {
  const RigDescription rig = zxy_dynamixel_rig();
  auto b = make_bench(rig, default_bus_config(rig));
  ASSERT_TRUE(b->bus->activate({2048.0, 2048.0, 2048.0}));
  ASSERT_TRUE(b->bus->write_targets({2049.0, 2046.0, 2048.0}));
  b->clock.sleep_until(1.0);
  const Units u = b->bus->actual_units();
  EXPECT_EQ(u[0], 2048.0);
  // 2 counts away: it moves, and stops once within a count of 2046.
  EXPECT_LE(u[1], 2047.0);
  EXPECT_GT(u[1], 2046.9);
}

TEST(SimServoBus, RejectsWritesWhileInactiveAndCountsThem) {
  auto b = gimbal_bench();
  EXPECT_FALSE(b->bus->write_targets({1500.0, 1500.0, 1500.0}));
  EXPECT_EQ(b->bus->rejected_writes(), 1U);
  EXPECT_EQ(b->bus->accepted_writes(), 0U);
  b->clock.sleep_until(1.0);
  EXPECT_EQ(b->bus->actual_units(), kZeroUs);
}

TEST(SimServoBus, RejectsNonFiniteAndOutOfRangeWritesWithNoEffect) {
  auto b = gimbal_bench();
  ASSERT_TRUE(b->bus->activate(kZeroUs));
  const Units good{1200.0, 2200.0, 1600.0};
  ASSERT_TRUE(b->bus->write_targets(good));
  const Units bad[] = {
      {kNan, 2200.0, 1600.0},   {1200.0, kInf, 1600.0},  {1200.0, 2200.0, -kInf},
      {2500.5, 2200.0, 1600.0}, {1200.0, 499.9, 1600.0}, {1200.0, 2200.0, 1e9},
  };
  for (const Units& u : bad) {
    EXPECT_FALSE(b->bus->write_targets(u));
  }
  EXPECT_EQ(b->bus->rejected_writes(), 6U);
  EXPECT_EQ(b->bus->accepted_writes(), 1U);
  EXPECT_EQ(b->bus->commanded_units(), good);
  b->clock.sleep_until(1.0);
  const Units u = b->bus->actual_units();
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_LE(std::abs(u[j] - good[j]), 5.0) << "joint " << j << " went to the good command";
  }
  // The ends of the servo range are valid.
  EXPECT_TRUE(b->bus->write_targets({500.0, 2500.0, 500.0}));
}

TEST(SimServoBus, ActivateRejectsBadHoldUnits) {
  auto b = gimbal_bench();
  EXPECT_FALSE(b->bus->activate({kNan, 1500.0, 1500.0}));
  EXPECT_FALSE(b->bus->activate({1500.0, 2600.0, 1500.0}));
  EXPECT_EQ(b->bus->state(), DeviceState::inactive);
}

TEST(SimServoBus, HoldsWhereItIsWhenDeactivated) {
  auto b = gimbal_bench();
  ASSERT_TRUE(b->bus->activate(kZeroUs));
  ASSERT_TRUE(b->bus->write_targets({kZeroUs[0] + 1000.0, kZeroUs[1], kZeroUs[2]}));
  b->clock.sleep_until(0.1);
  b->bus->deactivate();
  EXPECT_EQ(b->bus->state(), DeviceState::inactive);
  const Units held = b->bus->actual_units();
  EXPECT_NEAR(held[0], kZeroUs[0] + 400.0, 1e-9);
  b->clock.sleep_until(3.0);
  EXPECT_EQ(b->bus->actual_units(), held);
  EXPECT_FALSE(b->bus->write_targets(kZeroUs));
  // Activated again from where it stands, nothing jumps.
  ASSERT_TRUE(b->bus->activate(held));
  b->clock.sleep_until(4.0);
  EXPECT_EQ(b->bus->actual_units(), held);
}

TEST(SimServoBus, HobbyBusReadsBackTheLastCommand) {
  auto b = gimbal_bench();
  ASSERT_TRUE(b->bus->activate(kZeroUs));
  EXPECT_EQ(b->bus->read_positions(), kZeroUs);
  const Units cmd{2000.0, 1000.0, 2400.0};
  ASSERT_TRUE(b->bus->write_targets(cmd));
  b->clock.sleep_until(0.01);
  EXPECT_EQ(b->bus->read_positions(), cmd) << "the command, not the servo still on its way";
  EXPECT_NE(b->bus->actual_units(), cmd);
  b->bus->deactivate();
  EXPECT_EQ(b->bus->read_positions(), cmd);
}

TEST(SimServoBus, DynamixelBusReadsTruePositionsInWholeCounts) {
  const RigDescription rig = zxy_dynamixel_rig();
  auto b = make_bench(rig, default_bus_config(rig));
  EXPECT_TRUE(b->bus->has_position_feedback());
  EXPECT_EQ(b->bus->read_positions(), (Units{2048.0, 2048.0, 2048.0})) << "readable while Inactive";
  ASSERT_TRUE(b->bus->activate({2048.0, 2048.0, 2048.0}));
  ASSERT_TRUE(b->bus->write_targets({3000.0, 1500.0, 2500.0}));
  b->clock.sleep_until(0.0333);
  const Units actual = b->bus->actual_units();
  const auto read = b->bus->read_positions();
  ASSERT_TRUE(read.has_value());
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_EQ((*read)[j], std::round(actual[j]));
  }
  EXPECT_NE(actual[0], std::round(actual[0])) << "the true position lies between counts";
}

TEST(SimServoBus, InjectedFaultFailsWritesAndLatchesUntilCleared) {
  auto b = gimbal_bench();
  ASSERT_TRUE(b->bus->activate(kZeroUs));
  ASSERT_TRUE(b->bus->write_targets({kZeroUs[0] + 1000.0, kZeroUs[1], kZeroUs[2]}));
  b->clock.sleep_until(0.1);
  EXPECT_FALSE(b->bus->inject_fault(DeviceFault::none));
  ASSERT_TRUE(b->bus->inject_fault(DeviceFault::link_lost));
  EXPECT_EQ(b->bus->state(), DeviceState::fault);
  EXPECT_EQ(b->bus->fault(), DeviceFault::link_lost);
  EXPECT_FALSE(b->bus->write_targets(kZeroUs));
  EXPECT_EQ(b->bus->rejected_writes(), 1U);
  EXPECT_FALSE(b->bus->read_positions().has_value());
  EXPECT_FALSE(b->bus->activate(kZeroUs)) << "a fault needs an explicit clear";
  const Units held = b->bus->actual_units();
  b->clock.sleep_until(1.0);
  EXPECT_EQ(b->bus->actual_units(), held) << "the servos go limp";
  ASSERT_TRUE(b->bus->clear_fault().ok());
  EXPECT_EQ(b->bus->state(), DeviceState::inactive) << "never straight back to Active";
  EXPECT_EQ(b->bus->fault(), DeviceFault::none);
  EXPECT_TRUE(b->bus->activate(held));
  EXPECT_TRUE(b->bus->write_targets(kZeroUs));
}

TEST(SimServoBus, TimeMovesOnlyThroughTheClock) {
  auto b = gimbal_bench();
  ASSERT_TRUE(b->bus->activate(kZeroUs));
  ASSERT_TRUE(b->bus->write_targets({2000.0, 1000.0, 2400.0}));
  for (int i = 0; i < 1000; ++i) {
    b->bus->sync();
    (void)b->bus->read_positions();
    EXPECT_EQ(b->bus->actual_units(), kZeroUs);
  }
  ASSERT_TRUE(b->clock.advance(0.01));
  EXPECT_NE(b->bus->actual_units(), kZeroUs);
}

TEST(SimServoBus, CommandGivenBetweenSubstepsTakesEffectAtTheNextOne) {
  auto b = gimbal_bench();
  ASSERT_TRUE(b->bus->activate(kZeroUs));
  b->clock.sleep_until(0.25e-3);  // half a substep
  ASSERT_TRUE(b->bus->write_targets({kZeroUs[0] + 1000.0, kZeroUs[1], kZeroUs[2]}));
  b->clock.sleep_until(0.5e-3);
  EXPECT_EQ(b->bus->actual_units()[0], kZeroUs[0]);
  b->clock.sleep_until(0.5e-3 + 0.1);
  EXPECT_NEAR(b->bus->actual_units()[0], kZeroUs[0] + 400.0, 1e-9);
}

// Commands at fixed times, read either at every 0.1 ms or only at the
// checkpoints: the readings must agree to the bit.
std::array<Units, 4> run_script(bool read_often) {
  auto b = gimbal_bench();
  const double checkpoints[] = {0.0503, 0.2017, 0.3149, 0.6981};
  std::array<Units, 4> out{};
  std::size_t next = 0;
  EXPECT_TRUE(b->bus->activate(kZeroUs));
  for (int tick = 0; tick <= 70; ++tick) {
    const double t = tick * 0.01;
    b->clock.sleep_until(t);
    if (tick == 0) {
      EXPECT_TRUE(b->bus->write_targets({2000.0, 1000.0, 2400.0}));
    } else if (tick == 20) {
      EXPECT_TRUE(b->bus->write_targets({1300.0, 1900.0, 1510.0}));
    } else if (tick == 45) {
      b->bus->deactivate();
    } else if (tick == 50) {
      EXPECT_TRUE(b->bus->activate(b->bus->actual_units()));
      EXPECT_TRUE(b->bus->write_targets({900.0, 2400.0, 600.0}));
    }
    for (int sub = 1; sub <= 100; ++sub) {
      const double ts = t + sub * 1e-4;
      if (next < 4 && checkpoints[next] <= ts) {
        b->clock.sleep_until(checkpoints[next]);
        out[next++] = b->bus->actual_units();
      }
      if (read_often) {
        b->clock.sleep_until(ts);
        (void)b->bus->actual_units();
        (void)b->bus->read_positions();
      }
    }
  }
  return out;
}

TEST(SimServoBus, ReadingsDoNotDependOnHowOftenTheBusIsRead) {
  const auto sparse = run_script(false);
  const auto dense = run_script(true);
  for (std::size_t i = 0; i < sparse.size(); ++i) {
    EXPECT_EQ(sparse[i], dense[i]) << "checkpoint " << i;
  }
  EXPECT_EQ(run_script(false), sparse) << "and two runs agree";
}

TEST(SimServoBus, LooksBackOverItsHistory) {
  auto b = gimbal_bench();
  ASSERT_TRUE(b->bus->activate(kZeroUs));
  ASSERT_TRUE(b->bus->write_targets({2000.0, 1000.0, 2400.0}));
  std::vector<std::pair<double, Units>> seen;
  for (int i = 1; i <= 40; ++i) {
    const double t = i * 0.00137;
    b->clock.sleep_until(t);
    seen.emplace_back(t, b->bus->actual_units());
  }
  b->clock.sleep_until(0.06);
  for (const auto& [t, u] : seen) {
    EXPECT_EQ(b->bus->actual_units_at(t), u) << "t = " << t;
  }
}

TEST(SimServoBus, CreateRejectsABadConfigurationNamingTheField) {
  SimClock clock;
  const RigDescription rig = gimbal_rig();
  {
    SimServoBusConfig c = default_bus_config(rig);
    c.substep_s = 0.0;
    auto r = SimServoBus::create(rig, clock, c);
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().code, ErrorCode::out_of_range);
    EXPECT_NE(r.error().message.find("substep_s"), std::string::npos) << r.error().message;
  }
  {
    SimServoBusConfig c = default_bus_config(rig);
    c.servos[1].lag_time_constant_s = -0.01;
    auto r = SimServoBus::create(rig, clock, c);
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().code, ErrorCode::out_of_range);
    EXPECT_NE(r.error().message.find("joint 2 (elevation)"), std::string::npos)
        << r.error().message;
    EXPECT_NE(r.error().message.find("lag_time_constant_s"), std::string::npos);
  }
  {
    SimServoBusConfig c = default_bus_config(rig);
    c.servos[0].speed_factor = kNan;
    auto r = SimServoBus::create(rig, clock, c);
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().code, ErrorCode::non_finite);
  }
  {
    SimServoBusConfig c = default_bus_config(rig);
    c.initial_units = Units{1500.0, 1500.0, 2600.0};
    auto r = SimServoBus::create(rig, clock, c);
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().code, ErrorCode::out_of_range);
    EXPECT_NE(r.error().message.find("joint 3 (axial_rotation)"), std::string::npos);
  }
  {
    RigDescription broken = rig;
    broken.joints[0].max_speed_rad_s = 0.0;
    auto r = SimServoBus::create(broken, clock, default_bus_config(rig));
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().code, ErrorCode::out_of_range);
  }
}

}  // namespace
}  // namespace swingspin::sim
