// The simulated BNO055's raw and derived data registers against datasheet
// BST-BNO055-DS000 rev 1.4: ACC 0x08, MAG 0x0E, GYR 0x14 (3.6.5.1-3.6.5.3),
// LIA 0x28 (3.6.5.6, Table 3-33), GRV 0x2E (3.6.5.7, Table 3-35), TEMP
// 0x34 (3.6.5.8, Table 3-37), in the units of UNIT_SEL (3.6.1, Table
// 3-11), for the sensors each operation mode runs (3.3, Table 3-5). At
// rest the expected counts are worked out by hand from g = 9.80665 m/s^2
// and the configured field; in motion they are checked against the
// orientation the chip reports (QUA) and the rig's geometry.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "../sim/sim_test_rigs.hpp"
#include "bno055_chip.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/sim/sim_rig.hpp"

namespace swingspin::sim::wire {
namespace {

using namespace bno055_chip;  // NOLINT(google-build-using-namespace): the tests' helpers

constexpr double kG = 9.80665;

/// The three signed 16-bit values of a 6-byte read.
std::array<int, 3> xyz(const Bytes& reply) {
  std::array<int, 3> v{};
  EXPECT_EQ(reply.size(), 8U);
  if (reply.size() != 8U) {
    return v;
  }
  for (std::size_t i = 0; i < 3; ++i) {
    v[i] = static_cast<std::int16_t>(
        static_cast<std::uint16_t>(reply[2 + 2 * i] | (reply[3 + 2 * i] << 8U)));
  }
  return v;
}

Eigen::Vector3d vec(const std::array<int, 3>& v, double lsb_per_unit) {
  return Eigen::Vector3d(v[0], v[1], v[2]) / lsb_per_unit;
}

Rotation q_of(const Bytes& qua) {
  const std::array<double, 4> q = qua_of(qua);
  return Rotation::from_unit(Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized());
}

TEST(Bno055Data, AtRestFlatTheDataIsGravityUpAndTheFieldNorthAndDown) {
  Chip c(q_world_chip_flat_north());
  c.mode(0x0C, 0.008);
  c.run_to(c.clock.now_s() + 0.02);
  // GRV and ACC: 9.80665 m/s^2 up, 100 LSB per m/s^2 -> 981; LIA 0.
  EXPECT_EQ(xyz(c.read(0x2E, 6)), (std::array<int, 3>{0, 0, 981}));
  EXPECT_EQ(xyz(c.read(0x08, 6)), (std::array<int, 3>{0, 0, 981}));
  EXPECT_EQ(xyz(c.read(0x28, 6)), (std::array<int, 3>{0, 0, 0}));
  // MAG: 50 uT north (+Y) inclined 60 deg down: (0, 25, -43.30) uT, 16 LSB
  // per uT -> (0, 400, -693).
  EXPECT_EQ(xyz(c.read(0x0E, 6)), (std::array<int, 3>{0, 400, -693}));
  EXPECT_EQ(xyz(c.read(0x14, 6)), (std::array<int, 3>{0, 0, 0}));
  EXPECT_EQ(c.read(0x34, 1), (Bytes{0xBB, 0x01, 23})) << "TEMP, deg C";
}

TEST(Bno055Data, TiltedTheVectorsTurnWithTheChip) {
  // 30 deg about the chip's X: gravity in chip axes is Rx(-30) (0, 0, g) =
  // (0, g sin 30, g cos 30) = (0, 4.903, 8.493) m/s^2 -> (0, 490, 849).
  Chip c(flat(Rotation::from_unit_axis_angle(Eigen::Vector3d::UnitX(), deg_to_rad(30.0))));
  c.mode(0x0C, 0.008);
  c.run_to(c.clock.now_s() + 0.02);
  EXPECT_EQ(xyz(c.read(0x2E, 6)), (std::array<int, 3>{0, 490, 849}));
  EXPECT_EQ(xyz(c.read(0x08, 6)), (std::array<int, 3>{0, 490, 849}));
}

TEST(Bno055Data, UnitSelPicksMgRpsAndFahrenheit) {
  Chip c(q_world_chip_flat_north());
  // Bit 0 mg, bit 1 rps, bit 4 deg F (Table 3-11), Android (bit 7).
  EXPECT_EQ(c.write(0x3B, {0x93}), (Bytes{0xEE, 0x01}));
  c.mode(0x0C, 0.008);
  c.run_to(c.clock.now_s() + 0.02);
  EXPECT_EQ(xyz(c.read(0x2E, 6)), (std::array<int, 3>{0, 0, 1000})) << "1 mg = 1 LSB";
  EXPECT_EQ(xyz(c.read(0x08, 6)), (std::array<int, 3>{0, 0, 1000}));
  // 23 deg C = 73.4 deg F; 1 LSB = 2 deg F: 37.
  EXPECT_EQ(c.read(0x34, 1), (Bytes{0xBB, 0x01, 37}));
}

TEST(Bno055Data, EachModeShowsTheSensorsItRunsAndFusionDataOnlyInFusionModes) {
  struct Case {
    std::uint8_t mode;
    bool acc, mag, gyr, fusion;
  };
  // Table 3-5.
  const Case cases[] = {{0x01, true, false, false, false}, {0x02, false, true, false, false},
                        {0x03, false, false, true, false}, {0x07, true, true, true, false},
                        {0x08, true, false, true, true},   {0x09, true, true, false, true},
                        {0x0C, true, true, true, true}};
  for (const Case& k : cases) {
    SCOPED_TRACE("OPR_MODE " + std::to_string(k.mode));
    Chip c(q_world_chip_flat_north());
    c.mode(k.mode, 0.008);
    c.run_to(c.clock.now_s() + 0.02);
    EXPECT_EQ(xyz(c.read(0x08, 6))[2], k.acc ? 981 : 0);
    EXPECT_EQ(xyz(c.read(0x0E, 6))[1], k.mag ? 400 : 0);
    EXPECT_EQ(xyz(c.read(0x2E, 6))[2], k.fusion ? 981 : 0);
    EXPECT_EQ(c.read(0x20, 2),
              (k.fusion ? Bytes{0xBB, 0x02, 0x00, 0x40} : Bytes{0xBB, 0x02, 0, 0}));
    EXPECT_EQ(c.read(0x39, 1), (Bytes{0xBB, 0x01, static_cast<std::uint8_t>(k.fusion ? 5 : 6)}));
  }
  // CONFIG mode: every output reads zero again (3.3.1).
  Chip c(q_world_chip_flat_north());
  c.mode(0x0C, 0.008);
  c.run_to(c.clock.now_s() + 0.02);
  c.mode(0x00, 0.02);
  EXPECT_EQ(xyz(c.read(0x08, 6)), (std::array<int, 3>{0, 0, 0}));
}

// In motion: the gimbal's plane-of-elevation joint turns the arm about the
// vertical at its rated 400 deg/s (no lag), the sensor 45 mm off that axis
// (the rig's p_humerus_imu_m x component; its y is along the axis).
class Bno055InMotion : public ::testing::Test {
 protected:
  void SetUp() override {
    sim::SimConfig config;
    config.lag_time_constant_s = 0.0;
    rig_ = sim::SimRig::create(sim_test::gimbal_rig(), config).value();
    Bno055DeviceConfig dc = exact_config();
    dev_ = std::make_unique<Bno055Device>(rig_->imu(), dc);
    ASSERT_TRUE(rig_->bus().activate(rig_->bus().actual_units()));
    request({0xAA, 0x00, 0x3D, 0x01, 0x0C});  // NDOF
    run(0.02);
    // Plane of elevation 0 -> 140 deg: 0.35 s at 400 deg/s.
    ServoBus::Units target = rig_->bus().actual_units();
    target[0] = sim_test::kGimbalZeroUs[0] + 1400.0;
    ASSERT_TRUE(rig_->bus().write_targets(target));
  }
  void run(double dt_s) {
    const double end = rig_->clock().now_s() + dt_s;
    while (rig_->clock().now_s() < end - 1e-12) {
      rig_->advance(0.001);
      dev_->tick(rig_->clock().now_s(), sink_);
    }
  }
  Bytes request(const Bytes& bytes) {
    for (const std::uint8_t b : bytes) {
      rig_->advance(kByte_s);
      dev_->receive(b, rig_->clock().now_s(), sink_);
    }
    return sink_.take();
  }
  /// One read of QUA through GRV (0x08..0x33) in one request: all from one
  /// output update.
  Bytes snapshot() { return request({0xAA, 0x01, 0x08, 0x2C}); }

  std::unique_ptr<sim::SimRig> rig_;
  std::unique_ptr<Bno055Device> dev_;
  Sink sink_;
};

Bytes part(const Bytes& snap, std::uint8_t reg, std::size_t len) {
  // push_back only: GCC 12 sees false overflows in vector::insert here.
  Bytes r;
  r.reserve(2 + len);
  r.push_back(0xBB);
  r.push_back(static_cast<std::uint8_t>(len));
  const std::size_t at = 2 + (reg - 0x08U);
  for (std::size_t i = 0; i < len && at + i < snap.size(); ++i) {
    r.push_back(snap[at + i]);
  }
  return r;
}

TEST_F(Bno055InMotion, GyrIsTheRateAboutTheVerticalInTheChipsAxes) {
  run(0.15);  // mid-move, at full speed
  const Bytes snap = snapshot();
  ASSERT_EQ(snap.size(), 2U + 0x2CU);
  const Rotation q = q_of(part(snap, 0x20, 8));  // earth <- chip
  const Eigen::Vector3d gyr_dps = vec(xyz(part(snap, 0x14, 6)), 16.0);
  // Earth-frame rate: 400 deg/s about up (the thorax's Y is the world's up).
  const Eigen::Vector3d expected = q.inverse() * Eigen::Vector3d(0.0, 0.0, 400.0);
  EXPECT_LT((gyr_dps - expected).norm(), 0.01 * 400.0 + 0.2)
      << gyr_dps.transpose() << " vs " << expected.transpose();
}

TEST_F(Bno055InMotion, LiaIsTheCentripetalAccelerationAndAccIsLiaPlusGrv) {
  run(0.15);
  const Bytes snap = snapshot();
  ASSERT_EQ(snap.size(), 2U + 0x2CU);
  const Rotation q = q_of(part(snap, 0x20, 8));
  const std::array<int, 3> acc = xyz(part(snap, 0x08, 6));
  const std::array<int, 3> lia = xyz(part(snap, 0x28, 6));
  const std::array<int, 3> grv = xyz(part(snap, 0x2E, 6));
  // LIA = ACC - GRV, each rounded on its own: within 1 LSB.
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(acc[i], lia[i] + grv[i], 1.0) << "axis " << i;
  }
  // GRV is g along the reported up.
  const Eigen::Vector3d grv_up = q * vec(grv, 100.0);
  EXPECT_NEAR(grv_up.z(), kG, 0.02);
  EXPECT_NEAR(grv_up.head<2>().norm(), 0.0, 0.02);
  // LIA: w^2 r toward the axis, horizontal: (6.981 rad/s)^2 * 0.045 m =
  // 2.193 m/s^2.
  const Eigen::Vector3d lia_earth = q * vec(lia, 100.0);
  const double w = deg_to_rad(400.0);
  EXPECT_NEAR(lia_earth.norm(), w * w * 0.045, 0.05);
  EXPECT_NEAR(lia_earth.z(), 0.0, 0.03);
}

}  // namespace
}  // namespace swingspin::sim::wire
