// SimClock and SimRig: time moves only when told, the parts share one
// clock, the configuration reaches them, and two runs with the same inputs
// are identical to the bit.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "sim_reference.hpp"
#include "sim_test_rigs.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/sim/sim.hpp"

namespace swingspin::sim {
namespace {

using sim_test::gimbal_rig;
using sim_test::kGimbalZeroUs;
using sim_test::zxy_dynamixel_rig;
using Units = ServoBus::Units;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

std::unique_ptr<SimRig> make_rig(const RigDescription& rig, const SimConfig& config = {}) {
  auto r = SimRig::create(rig, config);
  EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().message);
  return std::move(r).value();
}

TEST(SimClock, StartsAtZeroAndMovesOnlyWhenTold) {
  SimClock clock;
  EXPECT_EQ(clock.now_s(), 0.0);
  EXPECT_EQ(clock.now_s(), 0.0);
  EXPECT_TRUE(clock.advance(0.25));
  EXPECT_EQ(clock.now_s(), 0.25);
  Clock& seam = clock;
  seam.sleep_until(1.5);
  EXPECT_EQ(seam.now_s(), 1.5) << "sleep_until returns at once with the time at its deadline";
}

TEST(SimClock, NeverGoesBack) {
  SimClock clock;
  ASSERT_TRUE(clock.advance(2.0));
  clock.sleep_until(1.0);
  EXPECT_EQ(clock.now_s(), 2.0);
  clock.sleep_until(kNan);
  EXPECT_EQ(clock.now_s(), 2.0);
  EXPECT_FALSE(clock.advance(-0.1));
  EXPECT_FALSE(clock.advance(kNan));
  EXPECT_FALSE(clock.advance(std::numeric_limits<double>::infinity()));
  EXPECT_EQ(clock.now_s(), 2.0);
  EXPECT_TRUE(clock.advance(0.0));
}

TEST(SimRig, WiresEveryPartToOneClock) {
  auto sim = make_rig(gimbal_rig());
  EXPECT_EQ(sim->clock().now_s(), 0.0);
  EXPECT_EQ(&sim->bus().clock(), &sim->clock());
  EXPECT_EQ(&sim->model().bus(), &sim->bus());
  EXPECT_EQ(sim->rig().name, gimbal_rig().name);
  EXPECT_EQ(sim->bus().actual_units(),
            (Units{kGimbalZeroUs[0], kGimbalZeroUs[1], kGimbalZeroUs[2]}));
  ASSERT_TRUE(sim->bus().activate(sim->bus().actual_units()));
  ASSERT_TRUE(
      sim->bus().write_targets({kGimbalZeroUs[0] + 400.0, kGimbalZeroUs[1], kGimbalZeroUs[2]}));
  ASSERT_TRUE(sim->advance(0.05));
  EXPECT_EQ(sim->clock().now_s(), 0.05);
  // 4000 us/s for 0.05 s is 200 us, 20 degrees of plane of elevation.
  EXPECT_NEAR(rad_to_deg(sim->model().joint_angles_rad()[0]), 20.0, 1e-9);
  EXPECT_TRUE(sim->imu().read().has_value());
  EXPECT_FALSE(sim->advance(-1.0));
  EXPECT_EQ(sim->clock().now_s(), 0.05);
}

TEST(SimRig, StartsTheServosAtTheInitialAngles) {
  SimConfig config;
  config.initial_angles_rad = {deg_to_rad(10.0), deg_to_rad(-20.0), deg_to_rad(30.0)};
  auto sim = make_rig(zxy_dynamixel_rig(), config);
  const Units u = sim->bus().actual_units();
  EXPECT_NEAR(u[0], 2048.0 + 10.0 * sim_test::kCountsPerDeg, 1e-9);
  EXPECT_NEAR(u[1], 2048.0 + 20.0 * sim_test::kCountsPerDeg, 1e-9) << "direction -1";
  EXPECT_NEAR(u[2], 2048.0 + 30.0 * sim_test::kCountsPerDeg, 1e-9);
  EXPECT_EQ(sim->bus().read_positions(), (Units{2162.0, 2276.0, 2389.0}));
}

TEST(SimRig, PassesTheServoParametersToTheBus) {
  SimConfig config;
  config.speed_factor = 0.75;
  config.lag_time_constant_s = 0.0;
  config.deadband_units = 2.0;
  config.substep_s = 1e-3;
  auto sim = make_rig(gimbal_rig(), config);
  const SimServoBusConfig& bus = sim->bus().config();
  EXPECT_EQ(bus.substep_s, 1e-3);
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_EQ(bus.servos[j].speed_factor, 0.75);
    EXPECT_EQ(bus.servos[j].lag_time_constant_s, 0.0);
    EXPECT_EQ(bus.servos[j].deadband_units, 2.0);
    EXPECT_NEAR(sim->bus().rated_speed_units_s(j), 3000.0, 1e-9);
  }
  // Absent optionals take the defaults of the bus kind.
  auto dxl = make_rig(zxy_dynamixel_rig());
  EXPECT_EQ(dxl->bus().config().servos[0].deadband_units, 1.0);
  EXPECT_EQ(dxl->bus().config().servos[0].lag_time_constant_s, 0.010);
  EXPECT_TRUE(dxl->bus().has_position_feedback());
}

TEST(SimRig, RejectsInitialAnglesOutsideTheServoRange) {
  SimConfig config;
  config.initial_angles_rad = {deg_to_rad(150.0), 0.0, 0.0};  // 2600 us
  auto r = SimRig::create(gimbal_rig(), config);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::out_of_range);
  EXPECT_NE(r.error().message.find("joint 1 (plane_of_elevation)"), std::string::npos)
      << r.error().message;
  config.initial_angles_rad = {0.0, kNan, 0.0};
  auto n = SimRig::create(gimbal_rig(), config);
  ASSERT_FALSE(n.has_value());
  EXPECT_EQ(n.error().code, ErrorCode::non_finite);
}

TEST(SimRig, RejectsAnInvalidRig) {
  RigDescription rig = gimbal_rig();
  rig.joints[1].axis_thorax = rig.joints[0].axis_thorax;  // two parallel adjacent axes
  auto r = SimRig::create(rig);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::coplanar_frame);
}

// A loop that sleeps on absolute deadlines and one that advances by ticks
// see the same physics.
TEST(SimRig, ALoopSleepingOnTheClockSeesTheSamePhysicsAsAdvance) {
  auto a = make_rig(gimbal_rig());
  auto b = make_rig(gimbal_rig());
  for (SimRig* s : {a.get(), b.get()}) {
    ASSERT_TRUE(s->bus().activate(s->bus().actual_units()));
    ASSERT_TRUE(s->bus().write_targets({2000.0, 1200.0, 900.0}));
  }
  for (int tick = 1; tick <= 50; ++tick) {
    ASSERT_TRUE(a->advance(0.01));
    b->clock().sleep_until(tick * 0.01);
  }
  EXPECT_NEAR(a->clock().now_s(), b->clock().now_s(), 1e-12);
  const Units ua = a->bus().actual_units();
  const Units ub = b->bus().actual_units();
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_NEAR(ua[j], ub[j], 1e-9);
  }
}

struct Trace {
  std::vector<Units> positions;
  std::vector<std::array<double, 4>> humerus_wxyz;
  std::vector<std::array<double, 4>> thorax_wxyz;
  std::vector<double> stamps;
};

Trace run(std::uint64_t seed) {
  SimConfig config;
  config.imu = typical_imu_config(seed);
  config.thorax_imu = typical_imu_config(seed + 1);
  auto sim = make_rig(gimbal_rig(), config);
  Trace t;
  EXPECT_TRUE(sim->bus().activate(sim->bus().actual_units()));
  for (int tick = 0; tick < 200; ++tick) {
    // A wandering command, within range.
    const double s = std::sin(0.05 * tick);
    EXPECT_TRUE(
        sim->bus().write_targets({1500.0 + 600.0 * s, 1800.0 - 500.0 * s * s, 1500.0 + 300.0 * s}));
    EXPECT_TRUE(sim->advance(0.01));
    t.positions.push_back(sim->bus().actual_units());
    const auto h = sim->imu().read();
    const auto th = sim->thorax_imu()->read();
    // The typical sensors' first samples arrive after 0.01 s + 10 ms.
    EXPECT_EQ(h.has_value() && th.has_value(), tick >= 1) << tick;
    if (h && th) {
      t.humerus_wxyz.push_back(h->q_world_imu.wxyz());
      t.thorax_wxyz.push_back(th->q_world_imu.wxyz());
      t.stamps.push_back(h->t_s);
    }
  }
  return t;
}

TEST(SimRig, TwoRunsWithTheSameInputsAreIdentical) {
  const Trace a = run(5);
  const Trace b = run(5);
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.humerus_wxyz, b.humerus_wxyz);
  EXPECT_EQ(a.thorax_wxyz, b.thorax_wxyz);
  EXPECT_EQ(a.stamps, b.stamps);
  const Trace c = run(6);
  EXPECT_EQ(a.positions, c.positions) << "the seed changes the sensors, not the servos";
  EXPECT_NE(a.humerus_wxyz, c.humerus_wxyz);
}

}  // namespace
}  // namespace swingspin::sim
