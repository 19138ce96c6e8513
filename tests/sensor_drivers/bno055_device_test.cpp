// The simulated BNO055 (sim/wire/bno055_device.hpp) byte for byte against
// datasheet BST-BNO055-DS000: the UART protocol and its error replies
// (section 4.7), the register map and its reset values (Table 4-2), operation
// modes and their switching times (3.3, Table 3-6), axis remap (3.4), units
// (3.6.1), the calibration profile (3.6.4), the earth frame and the Euler
// conventions (3.6.5, Table 3-13), the quaternion output (3.6.5.5) and the
// raw and derived data (3.6.5.1-3.6.5.7), checked against hand-quantised
// values of rotations built from their axis and angle; plus the injected
// faults. A chip mounted `flat(q)` is one whose own orientation in the
// earth frame is q (bno055_earth.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <vector>

#include <Eigen/Geometry>

#include "bno055_chip.hpp"
#include "bno055_earth.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/sim/sim_clock.hpp"
#include "swingspin/sim/sim_imu.hpp"
#include "swingspin/sim/wire/bno055_device.hpp"

namespace swingspin::sim::wire {
namespace {

using namespace bno055_chip;  // NOLINT(google-build-using-namespace): the tests' helpers

TEST(Bno055Device, AnswersChipIdAndTheIdBlock) {
  Chip c;
  EXPECT_EQ(c.read(0x00, 1), (Bytes{0xBB, 0x01, 0xA0}));
  // CHIP_ID, ACC_ID, MAG_ID, GYR_ID, SW_REV LSB/MSB, BL_REV (Table 4-2).
  EXPECT_EQ(c.read(0x00, 7), (Bytes{0xBB, 0x07, 0xA0, 0xFB, 0x32, 0x0F, 0x11, 0x03, 0x15}));
  EXPECT_EQ(c.sink.delays.back(), exact_config().reply_delay_s);
}

TEST(Bno055Device, StartsWithTheResetValues) {
  Chip c;
  EXPECT_EQ(c.read(0x07, 1), (Bytes{0xBB, 0x01, 0x00}));        // PAGE_ID
  EXPECT_EQ(c.read(0x3B, 1), (Bytes{0xBB, 0x01, 0x80}));        // UNIT_SEL
  EXPECT_EQ(c.read(0x3D, 1), (Bytes{0xBB, 0x01, 0x00}));        // OPR_MODE CONFIG
  EXPECT_EQ(c.read(0x39, 2), (Bytes{0xBB, 0x02, 0x00, 0x00}));  // SYS_STATUS idle, SYS_ERR 0
  EXPECT_EQ(c.read(0x41, 2), (Bytes{0xBB, 0x02, 0x24, 0x00}));  // AXIS_MAP P1
  EXPECT_EQ(c.read(0x36, 1), (Bytes{0xBB, 0x01, 0x0F}));        // ST_RESULT all passed
}

TEST(Bno055Device, WritesInConfigModeAreAcknowledgedAndReadBack) {
  Chip c;
  EXPECT_EQ(c.write(0x3B, {0x06}), (Bytes{0xEE, 0x01}));
  EXPECT_EQ(c.read(0x3B, 1), (Bytes{0xBB, 0x01, 0x06}));
  EXPECT_EQ(c.write(0x41, {0x21, 0x04}), (Bytes{0xEE, 0x01}));
  EXPECT_EQ(c.read(0x41, 2), (Bytes{0xBB, 0x02, 0x21, 0x04}));
}

TEST(Bno055Device, ReadOnlyRegistersAreWriteDisabled) {
  Chip c;
  EXPECT_EQ(c.write(0x00, {0x55}), (Bytes{0xEE, 0x05}));
  EXPECT_EQ(c.write(0x35, {0xFF}), (Bytes{0xEE, 0x05}));  // CALIB_STAT
  EXPECT_EQ(c.read(0x00, 1), (Bytes{0xBB, 0x01, 0xA0}));
}

TEST(Bno055Device, ReservedRegistersAreInvalidAddresses) {
  Chip c;
  EXPECT_EQ(c.read(0x3C, 1), (Bytes{0xEE, 0x04}));
  EXPECT_EQ(c.read(0x6B, 1), (Bytes{0xEE, 0x04}));
  EXPECT_EQ(c.read(0x7F, 2), (Bytes{0xEE, 0x04})) << "past the end of the map";
  EXPECT_EQ(c.write(0x3C, {0x00}), (Bytes{0xEE, 0x04}));
  // One rule for single and spanning requests (the datasheet is silent;
  // bno055_device.hpp): a range that touches a reserved register is
  // refused whole, reads and writes alike.
  EXPECT_EQ(c.read(0x3B, 3), (Bytes{0xEE, 0x04})) << "UNIT_SEL, reserved 0x3C, OPR_MODE";
  EXPECT_EQ(c.read(0x6A, 2), (Bytes{0xEE, 0x04})) << "the last profile byte and 0x6B";
  EXPECT_EQ(c.write(0x3B, {0x80, 0x00}), (Bytes{0xEE, 0x04}));
  EXPECT_EQ(c.read(0x3B, 1), (Bytes{0xBB, 0x01, 0x80})) << "nothing was written";
  // Around them, reads and spans work: UNIT_SEL alone, OPR_MODE..SYS_TRIGGER.
  EXPECT_EQ(c.read(0x3D, 3), (Bytes{0xBB, 0x03, 0x00, 0x00, 0x00}));
  // Page 1: 0x07 is PAGE_ID, 0x0E is reserved.
  EXPECT_EQ(c.write(0x07, {0x01}), (Bytes{0xEE, 0x01}));
  EXPECT_EQ(c.read(0x0E, 1), (Bytes{0xEE, 0x04}));
  EXPECT_EQ(c.read(0x0D, 3), (Bytes{0xEE, 0x04})) << "GYR_Config_1, reserved 0x0E, INT_MSK";
  EXPECT_EQ(c.read(0x0F, 2).size(), 4U) << "INT_MSK, INT_EN";
}

TEST(Bno055Device, LengthsOutsideOneTo128AreRefused) {
  Chip c;
  EXPECT_EQ(c.request({0xAA, 0x01, 0x00, 0x00}), (Bytes{0xEE, 0x09}));
  EXPECT_EQ(c.request({0xAA, 0x01, 0x00, 0x81}), (Bytes{0xEE, 0x08}));
  EXPECT_EQ(c.request({0xAA, 0x00, 0x3B, 0x00}), (Bytes{0xEE, 0x09}));
  // 128 passes the length check; a whole page spans reserved registers, so
  // it meets the address rule instead (04, not 08).
  EXPECT_EQ(c.read(0x00, 128), (Bytes{0xEE, 0x04}));
  const Bytes ids = c.read(0x00, 0x3C);  // CHIP_ID .. UNIT_SEL: no reserved register
  ASSERT_EQ(ids.size(), 2U + 0x3CU);
  EXPECT_EQ(ids[1], 0x3C);
  EXPECT_EQ(ids[2], 0xA0);
}

TEST(Bno055Device, AWrongStartByteIsAnsweredOncePerBurst) {
  Chip c;
  EXPECT_EQ(c.request({0x55, 0xAA, 0x01, 0x00, 0x01}), (Bytes{0xEE, 0x06}))
      << "the rest of the burst is dropped";
  c.run_to(c.clock.now_s() + 0.011);
  EXPECT_EQ(c.read(0x00, 1), (Bytes{0xBB, 0x01, 0xA0})) << "after a quiet line, normal again";
  EXPECT_EQ(c.request({0xAA, 0x02}), (Bytes{0xEE, 0x06})) << "a command byte other than 00/01";
}

TEST(Bno055Device, AStalledRequestTimesOutWithReceiveCharacterTimeout) {
  Chip c;
  EXPECT_EQ(c.request({0xAA, 0x01}), Bytes{});
  c.run_to(c.clock.now_s() + 0.009);
  EXPECT_EQ(c.sink.take(), Bytes{});
  c.run_to(c.clock.now_s() + 0.002);
  EXPECT_EQ(c.sink.take(), (Bytes{0xEE, 0x0A}));
  EXPECT_EQ(c.read(0x00, 1), (Bytes{0xBB, 0x01, 0xA0}));
}

TEST(Bno055Device, AnOversizedWritesDataIsDroppedWithItsError) {
  Chip c;
  Bytes req{0xAA, 0x00, 0x08, 0x82};
  req.insert(req.end(), 130, 0x11);
  EXPECT_EQ(c.request(req), (Bytes{0xEE, 0x08}));
}

TEST(Bno055Device, ModeSwitchesTakeTheirTimeAndTheChipIsBusyMeanwhile) {
  Chip c;
  EXPECT_EQ(c.write(0x3D, {0x0C}), (Bytes{0xEE, 0x01}));
  c.run_to(c.clock.now_s() + 0.003);
  EXPECT_EQ(c.read(0x3D, 1), (Bytes{0xEE, 0x07})) << "switching CONFIG -> NDOF (7 ms)";
  c.run_to(c.clock.now_s() + 0.005);
  EXPECT_EQ(c.read(0x3D, 1), (Bytes{0xBB, 0x01, 0x0C}));
  EXPECT_EQ(c.read(0x39, 1), (Bytes{0xBB, 0x01, 0x05})) << "fusion running";
  EXPECT_EQ(c.write(0x3D, {0x00}), (Bytes{0xEE, 0x01}));
  c.run_to(c.clock.now_s() + 0.018);
  EXPECT_EQ(c.read(0x3D, 1), (Bytes{0xEE, 0x07})) << "NDOF -> CONFIG takes 19 ms";
  c.run_to(c.clock.now_s() + 0.0015);
  EXPECT_EQ(c.read(0x3D, 1), (Bytes{0xBB, 0x01, 0x00}));
  EXPECT_EQ(c.read(0x39, 1), (Bytes{0xBB, 0x01, 0x00}));
}

TEST(Bno055Device, ConfigRegistersAreWritableOnlyInConfigMode) {
  Chip c;
  c.mode(0x0C, 0.008);
  EXPECT_EQ(c.write(0x3B, {0x06}), (Bytes{0xEE, 0x03}));
  EXPECT_EQ(c.write(0x41, {0x21, 0x04}), (Bytes{0xEE, 0x03}));
  EXPECT_EQ(c.write(0x55, {0x01}), (Bytes{0xEE, 0x03}));
  EXPECT_EQ(c.read(0x3B, 1), (Bytes{0xBB, 0x01, 0x80})) << "unchanged";
  EXPECT_EQ(c.write(0x07, {0x00}), (Bytes{0xEE, 0x01})) << "PAGE_ID: any mode";
  EXPECT_EQ(c.write(0x3D, {0x0D}), (Bytes{0xEE, 0x03})) << "no operation mode 0x0D";
}

TEST(Bno055Device, AWriteWithOneBadRegisterChangesNothing) {
  Chip c;
  // 0x3B UNIT_SEL, 0x3C reserved, 0x3D OPR_MODE.
  EXPECT_EQ(c.write(0x3B, {0x06, 0x00, 0x0C}), (Bytes{0xEE, 0x04}));
  EXPECT_EQ(c.read(0x3B, 1), (Bytes{0xBB, 0x01, 0x80}));
  EXPECT_EQ(c.dev->operating_mode(), 0x00);
}

TEST(Bno055Device, AChipLyingFlatWithItsYToTheNorthReadsTheIdentity) {
  // Section 3.6.5, Table 3-13: the output is relative to the earth, heading
  // 0 with +Y north, Z up.
  Chip c(q_world_chip_flat_north());
  c.mode(0x0C, 0.008);
  c.run_to(c.clock.now_s() + 0.02);
  EXPECT_EQ(c.read(0x20, 8), (Bytes{0xBB, 0x08, 0x00, 0x40, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(c.read(0x1A, 6), (Bytes{0xBB, 0x06, 0, 0, 0, 0, 0, 0})) << "heading 0, not 360";
  // The simulator's own identity (the chip's axes along the world's: its Y
  // up, its Z south) is a chip stood on its edge, 90 deg about its X: not
  // the identity a Y-up world would have it read.
  Chip d(Rotation::identity());
  d.mode(0x0C, 0.008);
  d.run_to(d.clock.now_s() + 0.02);
  const std::array<double, 4> q = qua_of(d.read(0x20, 8));
  EXPECT_NEAR(std::abs(q[0]), std::cos(std::numbers::pi / 4.0), 1e-4);
}

TEST(Bno055Device, FusionOutputIsTheChipsEarthOrientationQuantisedTo2Pow14) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, 2.0, 2.0) / 3.0;
  const double angle = deg_to_rad(40.0);
  Chip c(flat(Rotation::from_unit_axis_angle(axis, angle)));
  EXPECT_EQ(c.read(0x20, 8), (Bytes{0xBB, 0x08, 0, 0, 0, 0, 0, 0, 0, 0})) << "CONFIG: zero";
  c.mode(0x0C, 0.008);
  c.run_to(c.clock.now_s() + 0.02);
  EXPECT_EQ(c.read(0x20, 8), qua_reply(axis, angle));
  c.mode(0x00, 0.020);
  EXPECT_EQ(c.read(0x20, 8), (Bytes{0xBB, 0x08, 0, 0, 0, 0, 0, 0, 0, 0}))
      << "fusion registers read zero in CONFIG mode";
}

TEST(Bno055Device, AxisRemapTurnsTheOutputIntoTheRemappedFrame) {
  // Placement P0 (0x21, 0x04): X' = -y, Y' = x, Z' = z, a -90 deg turn about
  // z: with the chip at the earth's identity the output is that turn itself.
  Chip c(q_world_chip_flat_north());
  EXPECT_EQ(c.write(0x41, {0x21, 0x04}), (Bytes{0xEE, 0x01}));
  c.mode(0x0C, 0.008);
  c.run_to(c.clock.now_s() + 0.02);
  // w = cos 45 deg -> 11585 (0x2D41), z = -sin 45 deg -> -11585 (0xD2BF).
  EXPECT_EQ(c.read(0x20, 8), (Bytes{0xBB, 0x08, 0x41, 0x2D, 0, 0, 0, 0, 0xBF, 0xD2}));
}

TEST(Bno055Device, RemapComposesOnTheRightOfTheImuOrientation) {
  // q_out = q_earth_chip * q_chip_remapped, checked with rotation matrices.
  const Rotation q_imu = Rotation::from_unit_axis_angle(Eigen::Vector3d::UnitX(), deg_to_rad(30.0));
  Chip c(flat(q_imu));
  // "x,-z,y": X' = x, Y' = -z, Z' = y (config 0x18, sign 0x02).
  EXPECT_EQ(c.write(0x41, {0x18, 0x02}), (Bytes{0xEE, 0x01}));
  c.mode(0x08, 0.008);
  c.run_to(c.clock.now_s() + 0.02);
  const std::array<double, 4> q = qua_of(c.read(0x20, 8));
  Eigen::Matrix3d remap;
  remap << 1, 0, 0,  //
      0, 0, 1,       //
      0, -1, 0;      // columns: x, -z, y
  const Eigen::Matrix3d expected = q_imu.matrix() * remap;
  const Eigen::Matrix3d got =
      Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
  EXPECT_LT((got - expected).cwiseAbs().maxCoeff(), 2e-4);
}

TEST(Bno055Device, AnAxisMapWithARepeatedAxisIsIgnored) {
  Chip c;
  EXPECT_EQ(c.write(0x41, {0x00}), (Bytes{0xEE, 0x01})) << "section 3.4: not taken, no error";
  EXPECT_EQ(c.read(0x41, 1), (Bytes{0xBB, 0x01, 0x24}));
  EXPECT_EQ(c.write(0x41, {0x3F}), (Bytes{0xEE, 0x01}));
  EXPECT_EQ(c.read(0x41, 1), (Bytes{0xBB, 0x01, 0x24}));
}

TEST(Bno055Device, CalibrationStatusRisesOverTime) {
  Chip c;
  c.mode(0x0C, 0.007);
  const double t0 = c.clock.now_s();
  c.run_to(t0 + 0.5);
  // gyr: 0.5 s of 1 s -> 1; acc: of 3 s -> 0; mag: of 5 s -> 0; sys 0.
  EXPECT_EQ(c.read(0x35, 1), (Bytes{0xBB, 0x01, 0b00'01'00'00}));
  c.run_to(t0 + 2.1);
  // gyr 3, acc 2 (2.1/3*3 = 2.1), mag 1 (2.1/5*3 = 1.26), sys 1.
  EXPECT_EQ(c.read(0x35, 1), (Bytes{0xBB, 0x01, 0b01'11'10'01}));
  c.run_to(t0 + 5.01);
  EXPECT_EQ(c.read(0x35, 1), (Bytes{0xBB, 0x01, 0xFF}));
}

TEST(Bno055Device, ImuModeCalibratesWithoutTheMagnetometer) {
  Chip c;
  c.mode(0x08, 0.007);
  c.run_to(c.clock.now_s() + 3.01);
  EXPECT_EQ(c.read(0x35, 1), (Bytes{0xBB, 0x01, 0b11'11'11'00}));
}

TEST(Bno055Device, TheLearnedProfileIsReadableInConfigModeOnceCalibrated) {
  Chip c;
  c.mode(0x0C, 0.007);
  c.run_to(c.clock.now_s() + 5.1);
  c.mode(0x00, 0.019);
  Bytes expected{0xBB, 22};
  const auto learned = exact_config().learned_profile;
  expected.insert(expected.end(), learned.begin(), learned.end());
  EXPECT_EQ(c.read(0x55, 22), expected);
}

TEST(Bno055Device, ARestoredProfileIsStoredAndCalibratesQuickly) {
  Chip c;
  Bytes profile;
  for (std::uint8_t i = 0; i < 22; ++i) {
    profile.push_back(static_cast<std::uint8_t>(0x30 + i));
  }
  EXPECT_EQ(c.write(0x55, profile), (Bytes{0xEE, 0x01}));
  Bytes expected{0xBB, 22};
  expected.insert(expected.end(), profile.begin(), profile.end());
  EXPECT_EQ(c.read(0x55, 22), expected);
  c.mode(0x0C, 0.007);
  c.run_to(c.clock.now_s() + 0.21);
  EXPECT_EQ(c.read(0x35, 1), (Bytes{0xBB, 0x01, 0xFF}));
  c.run_to(c.clock.now_s() + 6.0);
  c.mode(0x00, 0.019);
  EXPECT_EQ(c.read(0x55, 22), expected) << "a restored profile is kept, not overwritten";
}

TEST(Bno055Device, ResetRebootsFor650msAndRestoresDefaults) {
  Chip c;
  EXPECT_EQ(c.write(0x3B, {0x06}), (Bytes{0xEE, 0x01}));
  EXPECT_EQ(c.write(0x3F, {0x20}), (Bytes{0xEE, 0x01}));
  EXPECT_TRUE(c.dev->booting());
  c.run_to(c.clock.now_s() + 0.3);
  EXPECT_EQ(c.read(0x00, 1), Bytes{}) << "booting: no answer";
  c.run_to(c.clock.now_s() + 0.36);
  EXPECT_FALSE(c.dev->booting());
  EXPECT_EQ(c.read(0x3B, 1), (Bytes{0xBB, 0x01, 0x80}));
}

TEST(Bno055Device, PageOneHasItsOwnMap) {
  Chip c;
  EXPECT_EQ(c.write(0x07, {0x01}), (Bytes{0xEE, 0x01}));
  EXPECT_EQ(c.read(0x07, 1), (Bytes{0xBB, 0x01, 0x01}));
  EXPECT_EQ(c.read(0x00, 1), (Bytes{0xEE, 0x04})) << "0x00 is reserved on page 1";
  EXPECT_EQ(c.read(0x08, 3), (Bytes{0xBB, 0x03, 0x0D, 0x6B, 0x38}));  // ACC/MAG/GYR config
  EXPECT_EQ(c.read(0x50, 16).size(), 18U);                            // UNIQUE_ID
  EXPECT_EQ(c.write(0x50, {0x00}), (Bytes{0xEE, 0x05}));
  EXPECT_EQ(c.write(0x07, {0x02}), (Bytes{0xEE, 0x03}));
  EXPECT_EQ(c.write(0x07, {0x00}), (Bytes{0xEE, 0x01}));
  EXPECT_EQ(c.read(0x00, 1), (Bytes{0xBB, 0x01, 0xA0}));
}

TEST(Bno055Device, HeadingIncreasesTurningClockwiseAndFollowsUnitSel) {
  // Table 3-13: heading 0..360, increasing turning clockwise (seen from
  // above, a negative turn about Z up). 30 deg clockwise: 30 deg = 480
  // (16 LSB/deg, Table 3-29) = 0x01E0; in radians 0.5236 * 900 = 471 =
  // 0x01D7.
  const Rotation cw = Rotation::from_unit_axis_angle(Eigen::Vector3d::UnitZ(), deg_to_rad(-30.0));
  Chip c(flat(cw));
  c.mode(0x0C, 0.008);
  c.run_to(c.clock.now_s() + 0.02);
  EXPECT_EQ(c.read(0x1A, 6), (Bytes{0xBB, 0x06, 0xE0, 0x01, 0, 0, 0, 0}));
  c.mode(0x00, 0.02);
  EXPECT_EQ(c.write(0x3B, {0x84}), (Bytes{0xEE, 0x01}));  // Android, radians
  c.mode(0x0C, 0.008);
  c.run_to(c.clock.now_s() + 0.02);
  EXPECT_EQ(c.read(0x1A, 6), (Bytes{0xBB, 0x06, 0xD7, 0x01, 0, 0, 0, 0}));
  // 30 deg anticlockwise is heading 330 deg: 5280 = 0x14A0.
  Chip d(flat(cw.inverse()));
  d.mode(0x0C, 0.008);
  d.run_to(d.clock.now_s() + 0.02);
  EXPECT_EQ(d.read(0x1A, 2), (Bytes{0xBB, 0x02, 0xA0, 0x14}));
}

TEST(Bno055Device, HeadingIsWrappedToZeroBefore360) {
  // 0.01 deg anticlockwise: 359.99 deg, 5759.84 LSB, which rounds to 5760 =
  // 360.0: the range is [0, 360), so it reads 0. 0.05 deg: 5759.2 -> 5759.
  for (const auto& [turn_deg, raw] : {std::pair{0.01, 0}, std::pair{0.05, 5759}}) {
    Chip c(flat(Rotation::from_unit_axis_angle(Eigen::Vector3d::UnitZ(), deg_to_rad(turn_deg))));
    c.mode(0x0C, 0.008);
    c.run_to(c.clock.now_s() + 0.02);
    const Bytes h = c.read(0x1A, 2);
    ASSERT_EQ(h.size(), 4U);
    EXPECT_EQ(h[2] | (h[3] << 8U), raw) << turn_deg << " deg";
  }
}

TEST(Bno055Device, PitchFollowsTheAndroidOrWindowsFormatAndRollIsTheSame) {
  // Table 3-13: pitch +180..-180 decreasing turning clockwise (Android,
  // UNIT_SEL bit 7, the reset value), -180..+180 increasing (Windows);
  // roll -90..+90 in both. Pitch is about X, roll about Y (the EUL order
  // heading, roll, pitch: 0x1A, 0x1C, 0x1E). 20 deg about +X
  // (anticlockwise seen from +X) is pitch +20 = 320 = 0x0140 (Android),
  // -20 = 0xFEC0 (Windows); 20 deg about +Y is roll +20 in both.
  const Rotation about_x =
      Rotation::from_unit_axis_angle(Eigen::Vector3d::UnitX(), deg_to_rad(20.0));
  const Rotation about_y =
      Rotation::from_unit_axis_angle(Eigen::Vector3d::UnitY(), deg_to_rad(20.0));
  for (const std::uint8_t unit_sel : {std::uint8_t{0x80}, std::uint8_t{0x00}}) {
    const bool android = unit_sel == 0x80;
    Chip c(flat(about_x));
    EXPECT_EQ(c.write(0x3B, {unit_sel}), (Bytes{0xEE, 0x01}));
    c.mode(0x0C, 0.008);
    c.run_to(c.clock.now_s() + 0.02);
    EXPECT_EQ(c.read(0x1A, 6), (android ? Bytes{0xBB, 0x06, 0, 0, 0, 0, 0x40, 0x01}
                                        : Bytes{0xBB, 0x06, 0, 0, 0, 0, 0xC0, 0xFE}))
        << "UNIT_SEL " << int{unit_sel};
    Chip d(flat(about_y));
    EXPECT_EQ(d.write(0x3B, {unit_sel}), (Bytes{0xEE, 0x01}));
    d.mode(0x0C, 0.008);
    d.run_to(d.clock.now_s() + 0.02);
    EXPECT_EQ(d.read(0x1A, 6), (Bytes{0xBB, 0x06, 0, 0, 0x40, 0x01, 0, 0}))
        << "UNIT_SEL " << int{unit_sel};
  }
}

TEST(Bno055Device, AnArmHangingWithTheChipsYUpTheArmReadsPitch90) {
  // The case: the chip's +Y up the hanging humerus (the world's Y,
  // up), its Z forward (the world's +X, east here): a real chip reads 90
  // deg of pitch (its Y turned from the horizontal to the vertical), not a
  // chip lying flat. Chip X = Y x Z = up x east = north.
  Eigen::Matrix3d m;
  m.col(0) = Eigen::Vector3d(0.0, 0.0, -1.0);  // chip X: world -Z = north
  m.col(1) = Eigen::Vector3d(0.0, 1.0, 0.0);   // chip Y: up
  m.col(2) = Eigen::Vector3d(1.0, 0.0, 0.0);   // chip Z: east
  Chip c(Rotation::from_unit(Eigen::Quaterniond(m)));
  c.mode(0x0C, 0.008);
  c.run_to(c.clock.now_s() + 0.02);
  const Bytes e = c.read(0x1A, 6);
  ASSERT_EQ(e.size(), 8U);
  const auto s16 = [&](std::size_t i) {
    return static_cast<std::int16_t>(static_cast<std::uint16_t>(e[2 + i] | (e[3 + i] << 8U)));
  };
  EXPECT_EQ(s16(4), 90 * 16) << "pitch";
  EXPECT_EQ(s16(2), 0) << "roll";
  // Tipped up from lying flat facing west (+Y west, X north): heading 270.
  EXPECT_EQ(s16(0), 270 * 16) << "heading";
}

TEST(Bno055Device, EveryNthReadIsABusOverRun) {
  Bno055DeviceConfig cfg = exact_config();
  cfg.faults.overrun_every_nth_read = 3;
  Chip c(Rotation::identity(), cfg);
  EXPECT_EQ(c.read(0x00, 1), (Bytes{0xBB, 0x01, 0xA0}));
  EXPECT_EQ(c.read(0x00, 1), (Bytes{0xBB, 0x01, 0xA0}));
  EXPECT_EQ(c.read(0x00, 1), (Bytes{0xEE, 0x07}));
  EXPECT_EQ(c.write(0x3B, {0x06}), (Bytes{0xEE, 0x01})) << "writes are not counted";
  EXPECT_EQ(c.read(0x00, 1), (Bytes{0xBB, 0x01, 0xA0}));
  EXPECT_EQ(c.read(0x00, 1), (Bytes{0xBB, 0x01, 0xA0}));
  EXPECT_EQ(c.read(0x00, 1), (Bytes{0xEE, 0x07}));
  EXPECT_EQ(c.dev->counters().overruns_injected, 2U);
}

TEST(Bno055Device, OverRunsAtARateFollowTheRate) {
  Bno055DeviceConfig cfg = exact_config();
  cfg.faults.overrun_rate = 0.25;
  Chip c(Rotation::identity(), cfg);
  int overruns = 0;
  constexpr int kReads = 2000;
  for (int i = 0; i < kReads; ++i) {
    overruns += c.read(0x00, 1) == Bytes{0xEE, 0x07} ? 1 : 0;
  }
  // Binomial(2000, 0.25): mean 500, sd 19.4; +-5 sd.
  EXPECT_GT(overruns, 403);
  EXPECT_LT(overruns, 597);
}

TEST(Bno055Device, AFrozenOutputStopsUpdatingWhileTheImuMoves) {
  SimImuConfig moving;
  moving.drift_rate_deg_s = 90.0;  // the reported world turns: the output changes
  Chip c(Rotation::identity(), exact_config(), moving);
  c.mode(0x0C, 0.008);
  c.run_to(c.clock.now_s() + 0.05);
  const Bytes a = c.read(0x20, 8);
  c.run_to(c.clock.now_s() + 0.02);
  const Bytes b = c.read(0x20, 8);
  EXPECT_NE(a, b);
  Bno055DeviceFaults f;
  f.frozen = true;
  c.dev->set_faults(f);
  c.run_to(c.clock.now_s() + 0.011);
  const Bytes frozen = c.read(0x20, 8);
  c.run_to(c.clock.now_s() + 0.2);
  EXPECT_EQ(c.read(0x20, 8), frozen);
  EXPECT_EQ(c.read(0x39, 1), (Bytes{0xBB, 0x01, 0x05})) << "and it still answers";
  c.dev->set_faults({});
  c.run_to(c.clock.now_s() + 0.011);
  EXPECT_NE(c.read(0x20, 8), frozen);
}

TEST(Bno055Device, AddedNoiseHasTheConfiguredSpread) {
  Bno055DeviceConfig cfg = exact_config();
  cfg.faults.noise_deg_rms = 2.0;
  Chip c(q_world_chip_flat_north(), cfg);
  c.mode(0x0C, 0.008);
  // The angle of a rotation vector of three N(0, s^2) components has
  // E[angle^2] = 3 s^2.
  double sum_sq = 0.0;
  constexpr int kSamples = 600;
  for (int i = 0; i < kSamples; ++i) {
    c.run_to(c.clock.now_s() + 0.01);
    const std::array<double, 4> q = qua_of(c.read(0x20, 8));
    const double angle = 2.0 * std::acos(std::min(1.0, std::abs(q[0])));
    sum_sq += angle * angle;
  }
  const double rms_deg = rad_to_deg(std::sqrt(sum_sq / kSamples));
  EXPECT_NEAR(rms_deg, 2.0 * std::sqrt(3.0), 0.3);
}

TEST(Bno055Device, ARestingChipStillFlickersByDefault) {
  Chip c(Rotation::identity(), Bno055DeviceConfig{});
  c.mode(0x0C, 0.008);
  c.run_to(c.clock.now_s() + 0.02);
  Bytes prev = c.read(0x20, 8);
  int repeats = 0;
  for (int i = 0; i < 50; ++i) {
    c.run_to(c.clock.now_s() + 0.01);
    const Bytes q = c.read(0x20, 8);
    repeats += q == prev ? 1 : 0;
    prev = q;
  }
  EXPECT_LT(repeats, 3) << "rest jitter " << Bno055DeviceConfig{}.rest_jitter_deg_rms << " deg";
}

TEST(Bno055Device, InvalidConfigsAreNamed) {
  Bno055DeviceConfig c;
  c.char_timeout_s = 0.0;
  const Status s = Bno055Device::check(c);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::out_of_range);
  EXPECT_NE(s.error().message.find("char_timeout_s"), std::string::npos);
  Bno055DeviceConfig n;
  n.faults.noise_deg_rms = std::nan("");
  EXPECT_EQ(Bno055Device::check(n).error().code, ErrorCode::non_finite);
  Bno055DeviceConfig z;
  z.faults.overrun_every_nth_read = 0;
  EXPECT_FALSE(Bno055Device::check(z).ok());
  EXPECT_TRUE(Bno055Device::check(Bno055DeviceConfig{}).ok());
}

TEST(Bno055Device, SpeaksAt115200AndIsNamedBno055) {
  Chip c;
  EXPECT_EQ(c.dev->baud(), 115200);
  EXPECT_EQ(c.dev->name(), "bno055");
}

}  // namespace
}  // namespace swingspin::sim::wire
