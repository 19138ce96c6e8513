// The device sources (BNO055, HID, the firmware bridge) and the choice of a
// source from the command line's options: a simulated BNO055 on a
// pseudo-terminal through the real driver, the errors naming the port, the
// world's vertical, options that conflict.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <memory>
#include <string>
#include <thread>

#include "rig_test_support.hpp"
#include "simulated_chip.hpp"
#include "swingspin/core/readout.hpp"
#include "swingspin/rig/bno055_source.hpp"
#include "swingspin/rig/bridge_source.hpp"
#include "swingspin/rig/device_source.hpp"
#include "swingspin/rig/hid_source.hpp"
#include "swingspin/rig/readout.hpp"
#include "swingspin/rig/source_options.hpp"

namespace swingspin::rig {
namespace {

using namespace test;  // NOLINT(google-build-using-namespace): the tests' helpers

// --- devices -------------------------------------------------------------------------

TEST(DeviceSources, AMissingSerialPortFailsNamingThePort) {
  auto s = open_bno055_source("/dev/swingspin-no-such-port", {});
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find("/dev/swingspin-no-such-port"), std::string::npos)
      << s.error().message;
}

// hidapi 0.13 crashes on paths that are not hidraw nodes: the driver opens
// only what a fresh enumeration lists, so this is refused by name.
TEST(DeviceSources, AHidPathThatIsNoSensorIsRefusedByName) {
  auto s = open_hid_source("/dev/null", {});
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find("/dev/null"), std::string::npos) << s.error().message;
}

// The "Done when" chain in process: a simulated BNO055 speaking its UART
// protocol on a pseudo-terminal, strapped on the rig's humerus; the real
// driver reads it; the rig is moved to 90 deg of forward flexion.
TEST(DeviceSources, ASimulatedBno055OnAPseudoTerminalShowsTheRigPose) {
  const RigDescription rig = gimbal();
  SimulatedChip chip;  // forward flexion: Ry(90) Rx(-90) Ry(-90) = Rz(90)
  auto source = open_bno055_source(chip.port(), {});
  ASSERT_TRUE(source.has_value()) << source.error().message;
  // The simulated chip reports the earth frame (Z up) as a real one does:
  // the source takes it as it would on hardware, whatever the port.
  EXPECT_EQ((*source)->up_world(), Eigen::Vector3d::UnitZ());
  ReadoutPipeline pipeline(nominal_mounting(rig, (*source)->up_world(), false));
  const Collected c = collect(**source, pipeline, 0.6);
  const Rotation truth = chip.truth();
  ASSERT_GT(c.samples.size(), 20U);
  const AnatomicalReadout& last = c.readouts.back();
  figure("readout.bno055_pty.error_deg", last.q_thorax_humerus.angular_distance_rad(truth) / kDeg,
         "deg");
  EXPECT_LT(last.q_thorax_humerus.angular_distance_rad(truth), 0.5 * kDeg);
  const AnatomicalReadout rig_pose = anatomical_readout(truth);
  EXPECT_NEAR(last.isb.plane_rad, rig_pose.isb.plane_rad, 0.5 * kDeg);
  EXPECT_NEAR(last.isb.elevation_rad, rig_pose.isb.elevation_rad, 0.5 * kDeg);
  // The hobby servos stop within their 5 us deadband (0.5 deg) of 90.
  EXPECT_NEAR(last.isb.plane_rad, 90 * kDeg, 1.0 * kDeg);
  EXPECT_NEAR(last.isb.elevation_rad, 90 * kDeg, 1.0 * kDeg);
  // Fresh: staleness is a state the stream reaches, not one to sample at
  // an instant (a loaded machine may hold the driver's reader past three
  // periods now and then). A stream that stayed stale fails the guard.
  std::vector<SourceSample> more;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while ((*source)->status().stale && std::chrono::steady_clock::now() < give_up) {
    more.clear();
    ASSERT_TRUE((*source)->poll(more));
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  EXPECT_FALSE((*source)->status().stale);
  EXPECT_EQ((*source)->status().sensor_calibration.has_value(), true);
}

// The same chain with the simulated subject facing magnetic north instead
// of east: the uncalibrated readout (whose Z-up thorax faces east) is off by
// the quarter turn, exactly as with a real chip, and a mounting that knows
// the subject's heading (what the heading calibration finds) is right again.
TEST(DeviceSources, ASimulatedSubjectFacingElsewhereNeedsTheHeadingAsOnHardware) {
  const RigDescription rig = gimbal();
  sim::wire::Bno055DeviceConfig config;
  config.world_x_heading_deg = 0.0;  // the thorax's forward to magnetic north
  SimulatedChip chip(config);
  auto source = open_bno055_source(chip.port(), {});
  ASSERT_TRUE(source.has_value()) << source.error().message;
  ASSERT_EQ((*source)->up_world(), Eigen::Vector3d::UnitZ());
  ReadoutPipeline nominal(nominal_mounting(rig, (*source)->up_world(), false));
  // The thorax facing north in the earth frame (X east, Y north, Z up):
  // its X forward -> north, Y up -> up, Z right -> east.
  SensorMounting facing_north = nominal_mounting(rig, (*source)->up_world(), false);
  Eigen::Matrix3d m;
  m.col(0) = Eigen::Vector3d(0.0, 1.0, 0.0);
  m.col(1) = Eigen::Vector3d(0.0, 0.0, 1.0);
  m.col(2) = Eigen::Vector3d(1.0, 0.0, 0.0);
  facing_north.q_world_thorax = Rotation::from_matrix(m).value();
  ReadoutPipeline known_heading(facing_north);
  const Collected c = collect(**source, nominal, 0.6);
  const Rotation truth = chip.truth();
  ASSERT_GT(c.samples.size(), 20U);
  const SourceSample& last = c.samples.back();
  const AnatomicalReadout wrong = c.readouts.back();
  const AnatomicalReadout right =
      known_heading.update({last.t_s, last.q_world_imu, last.q_world_thorax_imu});
  // Off by the subject's quarter turn (a rotation of 90 deg, conjugated by
  // the pose: its angle stays 90).
  EXPECT_NEAR(wrong.q_thorax_humerus.angular_distance_rad(truth), 90 * kDeg, 1.0 * kDeg);
  EXPECT_LT(right.q_thorax_humerus.angular_distance_rad(truth), 0.5 * kDeg);
  EXPECT_NEAR(right.isb.plane_rad, 90 * kDeg, 1.0 * kDeg);
  EXPECT_NEAR(right.isb.elevation_rad, 90 * kDeg, 1.0 * kDeg);
}

// --- the world, the options -----------------------------------------------------------

TEST(SourceChoice, TheNominalThoraxCarriesItsVerticalOntoTheWorldsUp) {
  const Rotation z_up = nominal_world_thorax(Eigen::Vector3d::UnitZ());
  EXPECT_TRUE((z_up * Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
  EXPECT_TRUE(nominal_world_thorax(Eigen::Vector3d::UnitY()).is_near(Rotation::identity(), 0.0));
  auto up = parse_world_up("z");
  ASSERT_TRUE(up.has_value());
  ASSERT_TRUE(up->has_value());
  EXPECT_EQ(**up, Eigen::Vector3d::UnitZ());
  EXPECT_FALSE(parse_world_up("x").has_value());
}

// A BNO055 reports in a Z-up world: an arm hanging with the sensor at its
// nominal mounting reads hanging through the Z-up nominal thorax.
TEST(SourceChoice, AZUpWorldReadsTheHangingArmAsHanging) {
  const RigDescription rig = gimbal();
  const SensorMounting m = nominal_mounting(rig, Eigen::Vector3d::UnitZ(), false);
  ReadoutPipeline pipeline(m);
  const Rotation q_world_imu = m.q_world_thorax * rig.q_humerus_imu;  // hanging
  const AnatomicalReadout r = pipeline.update({0.0, q_world_imu, std::nullopt});
  EXPECT_LT(r.isb.elevation_rad, 1e-9);
  EXPECT_EQ(r.isb.singularity, IsbSingularity::arm_at_side);
}

TEST(SourceChoice, ConflictingSourceOptionsAreNamed) {
  SourceOptions o;
  o.port = "/dev/ttyUSB0";
  o.hid = "";
  EXPECT_NE(conflicting_source_options(o).find("--port and --hid"), std::string::npos);
  o.bridge_port = "/dev/ttyACM0";
  EXPECT_NE(conflicting_source_options(o).find("--port, --hid and --bridge name three sensors"),
            std::string::npos)
      << conflicting_source_options(o);
  o.hid.reset();
  EXPECT_NE(conflicting_source_options(o).find("--port and --bridge name two sensors"),
            std::string::npos);
  o.bridge_port.clear();
  o.sim_options_given = true;
  EXPECT_NE(conflicting_source_options(o).find("do not apply"), std::string::npos);
  o.port.clear();
  EXPECT_TRUE(conflicting_source_options(o).empty());
}

TEST(SourceChoice, TheBridgeNeedsARigOnBridgeChannels) {
  const RigDescription rig =
      *rigfile::load_rig_file(std::string(SWINGSPIN_SOURCE_DIR) + "/rigs/gimbal_yxy_maestro.toml");
  auto s = open_bridge_source(rig, "/dev/swingspin-no-such-port", {});
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::out_of_range);
  EXPECT_NE(s.error().message.find("bridge_pwm"), std::string::npos) << s.error().message;
}

TEST(SourceChoice, AMissingBridgePortIsNamed) {
  const RigDescription rig =
      *rigfile::load_rig_file(std::string(SWINGSPIN_SOURCE_DIR) + "/rigs/gimbal_yxy.toml");
  auto s = open_bridge_source(rig, "/dev/swingspin-no-such-port", {});
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("/dev/swingspin-no-such-port"), std::string::npos)
      << s.error().message;
}

}  // namespace
}  // namespace swingspin::rig
