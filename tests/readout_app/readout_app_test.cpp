// `swingspin readout` and `replay` in process: the sample sources on the
// simulated rig against the model's ground truth (and an ISB extraction
// from the matrix written here), the JSON schema, the frame, recording and
// replay, a simulated BNO055 on a pseudo-terminal through the real driver,
// and the errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "parse_readout.hpp"
#include "readout_cmd.hpp"
#include "sensor_source.hpp"
#include "swingspin/core/readout.hpp"
#include "swingspin/readout_io/recording.hpp"
#include "swingspin/rigfile/rigfile.hpp"
#include "swingspin/sim/sim_rig.hpp"
#include "swingspin/sim/wire/bno055_device.hpp"
#include "swingspin/sim/wire/wire_server.hpp"
#include "web/raw_http.hpp"

namespace swingspin::app {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

RigDescription gimbal() {
  auto rig = rigfile::load_rig_file(std::string(SWINGSPIN_SOURCE_DIR) + "/rigs/gimbal_yxy.toml");
  EXPECT_TRUE(rig.has_value()) << rig.error().message;
  return rig ? *rig : RigDescription{};
}

/// ISB angles of R = Ry(plane) Rx(-elevation) Ry(axial), multiplied out by
/// hand: R11 = cos e, R01 = -sin p sin e, R21 = -cos p sin e,
/// R10 = -sin e sin a, R12 = sin e cos a (valid for 0 < e < pi).
struct IsbReference {
  double plane_rad;
  double elevation_rad;
  double axial_rad;
};
IsbReference isb_reference(const Rotation& q) {
  const Eigen::Matrix3d r = q.matrix();
  return {std::atan2(-r(0, 1), -r(2, 1)), std::acos(std::clamp(r(1, 1), -1.0, 1.0)),
          std::atan2(-r(1, 0), r(1, 2))};
}

double wrap(double a) {
  return std::remainder(a, 2.0 * kPi);
}

struct Collected {
  std::vector<SourceSample> samples;
  std::vector<AnatomicalReadout> readouts;
};

/// Polls `source` for `seconds` of its time, running every sample through
/// the pipeline.
Collected collect(SampleSource& source, ReadoutPipeline& pipeline, double seconds) {
  Collected c;
  const double t0 = source.status().now_s;
  std::vector<SourceSample> batch;
  while (source.status().now_s - t0 < seconds && !source.status().finished) {
    batch.clear();
    const Status st = source.poll(batch);
    EXPECT_TRUE(st.ok()) << (st ? "" : st.error().message);
    if (!st) {
      break;
    }
    for (const SourceSample& s : batch) {
      c.samples.push_back(s);
      c.readouts.push_back(pipeline.update({s.t_s, s.q_world_imu, s.q_world_thorax_imu}));
    }
    if (source.paced()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  return c;
}

SimSourceOptions unpaced(const std::string& motion) {
  SimSourceOptions o;
  o.motion = motion;
  o.pace = 0.0;
  return o;
}

std::unique_ptr<SampleSource> simulated(const RigDescription& rig, const SimSourceOptions& o) {
  auto s = open_simulated_source(rig, o);
  EXPECT_TRUE(s.has_value()) << s.error().message;
  return s ? std::move(s).value() : nullptr;
}

void figure(const std::string& name, double value, const char* unit) {
  std::printf("[figure] %s = %.4g %s\n", name.c_str(), value, unit);
  ::testing::Test::RecordProperty(name, std::to_string(value));
}

// --- the simulated rig ---------------------------------------------------------------

// An ideal sensor at its nominal mounting: the readout's chain (sensor ->
// world -> thorax, mounting undone) must give the model's pose exactly, at
// every sample of the Codman movement; the ISB angles must agree with the
// hand-multiplied matrix extraction of the true pose; the end pose hangs
// turned 90 deg externally (singular at the side: only plane + axial is
// defined, and it is -90).
TEST(SimulatedReadout, FollowsTheRigPoseExactlyThroughCodmansMovement) {
  const RigDescription rig = gimbal();
  auto source = simulated(rig, unpaced("codman"));
  ASSERT_TRUE(source);
  ReadoutPipeline pipeline(nominal_mounting(rig, source->up_world(), false));
  const Collected c = collect(*source, pipeline, 13.0);
  ASSERT_GT(c.samples.size(), 1250U);  // 100 Hz

  double max_error = 0.0;
  double max_isb_error = 0.0;
  double max_elevation = 0.0;
  bool saw_codman_end = false;
  for (std::size_t i = 0; i < c.samples.size(); ++i) {
    const SourceSample& s = c.samples[i];
    const AnatomicalReadout& r = c.readouts[i];
    ASSERT_TRUE(s.truth_q_thorax_humerus.has_value());
    EXPECT_FALSE(r.calibrated);
    max_error =
        std::max(max_error, r.q_thorax_humerus.angular_distance_rad(*s.truth_q_thorax_humerus));
    const IsbReference ref = isb_reference(*s.truth_q_thorax_humerus);
    max_elevation = std::max(max_elevation, ref.elevation_rad);
    if (ref.elevation_rad > 5 * kDeg && ref.elevation_rad < 175 * kDeg) {
      max_isb_error = std::max({max_isb_error, std::abs(wrap(r.isb.plane_rad - ref.plane_rad)),
                                std::abs(r.isb.elevation_rad - ref.elevation_rad),
                                std::abs(wrap(r.isb.axial_rad - ref.axial_rad))});
    }
    if (r.isb.singularity == IsbSingularity::arm_at_side &&
        std::abs(wrap(r.isb.defined_rad + 90 * kDeg)) < 1 * kDeg) {
      saw_codman_end = true;
    }
  }
  figure("readout.sim_ideal.max_error_deg", max_error / kDeg, "deg");
  EXPECT_LT(max_error, 1e-6 * kDeg);
  EXPECT_LT(max_isb_error, 1e-6 * kDeg);
  EXPECT_GT(max_elevation, 89 * kDeg);  // the motion did move the arm
  EXPECT_TRUE(saw_codman_end);
}

// Typical sensor errors (0.3 deg noise, 10 ms latency, slow heading drift
// and a 3 deg mounting error), uncalibrated: the readout stays within the
// stated 5 deg of the rig's pose while the arm moves (docs/READOUT.md).
TEST(SimulatedReadout, TypicalSensorErrorsStayWithinTheUncalibratedTolerance) {
  const RigDescription rig = gimbal();
  SimSourceOptions o = unpaced("codman");
  o.typical_errors = true;
  auto source = simulated(rig, o);
  ASSERT_TRUE(source);
  ReadoutPipeline pipeline(nominal_mounting(rig, source->up_world(), false));
  const Collected c = collect(*source, pipeline, 13.0);
  double max_error = 0.0;
  double sum_sq = 0.0;
  for (std::size_t i = 0; i < c.samples.size(); ++i) {
    const double e =
        c.readouts[i].q_thorax_humerus.angular_distance_rad(*c.samples[i].truth_q_thorax_humerus);
    max_error = std::max(max_error, e);
    sum_sq += e * e;
  }
  const double rms = std::sqrt(sum_sq / static_cast<double>(c.samples.size()));
  figure("readout.sim_typical_uncalibrated.rms_deg", rms / kDeg, "deg");
  figure("readout.sim_typical_uncalibrated.max_deg", max_error / kDeg, "deg");
  EXPECT_LT(max_error, 5.0 * kDeg);
  EXPECT_GT(rms, 2.0 * kDeg);  // the 3 deg mounting error shows: nothing calibrated it away
}

// Raw accelerometer, gyroscope and magnetometer through the core AHRS:
// after its 3 s start-up the orientation follows the rig within 2 deg while
// the arm moves.
TEST(SimulatedReadout, RawSensorsThroughTheAhrsFollowTheRigAfterStartUp) {
  const RigDescription rig = gimbal();
  SimSourceOptions o = unpaced("codman");
  o.raw = true;
  auto source = simulated(rig, o);
  ASSERT_TRUE(source);
  EXPECT_DOUBLE_EQ(source->nominal_rate_hz(), 200.0);
  ReadoutPipeline pipeline(nominal_mounting(rig, source->up_world(), false));
  const Collected c = collect(*source, pipeline, 13.0);
  ASSERT_GT(c.samples.size(), 2500U);
  double max_error = 0.0;
  for (std::size_t i = 0; i < c.samples.size(); ++i) {
    const SourceSample& s = c.samples[i];
    ASSERT_TRUE(s.raw.has_value());
    if (s.t_s < 4.0) {
      continue;
    }
    EXPECT_EQ(s.sensor_calibration, std::optional<std::uint8_t>(3));
    max_error = std::max(
        max_error, c.readouts[i].q_thorax_humerus.angular_distance_rad(*s.truth_q_thorax_humerus));
  }
  figure("readout.sim_raw_ahrs.max_error_deg", max_error / kDeg, "deg");
  EXPECT_LT(max_error, 2.0 * kDeg);
  EXPECT_EQ(c.samples.front().sensor_calibration, std::optional<std::uint8_t>(0));  // converging
}

TEST(SimulatedReadout, TwoSensorsReadTheHumerusRelativeToTheSternum) {
  const RigDescription rig = gimbal();
  SimSourceOptions o = unpaced("flexion");
  o.two_sensors = true;
  auto source = simulated(rig, o);
  ASSERT_TRUE(source);
  ASSERT_TRUE(source->has_thorax_sensor());
  ReadoutPipeline pipeline(nominal_mounting(rig, source->up_world(), true));
  const Collected c = collect(*source, pipeline, 4.0);
  ASSERT_FALSE(c.samples.empty());
  double max_error = 0.0;
  double max_elevation = 0.0;
  for (std::size_t i = 0; i < c.samples.size(); ++i) {
    ASSERT_TRUE(c.samples[i].q_world_thorax_imu.has_value());
    EXPECT_EQ(c.readouts[i].thorax_source, ThoraxSource::thorax_sensor);
    max_error = std::max(max_error, c.readouts[i].q_thorax_humerus.angular_distance_rad(
                                        *c.samples[i].truth_q_thorax_humerus));
    max_elevation = std::max(max_elevation, c.readouts[i].isb.elevation_rad);
  }
  EXPECT_LT(max_error, 1e-6 * kDeg);
  EXPECT_GT(max_elevation, 89 * kDeg);
}

// Circumduction: the elbow goes round a cone of half-angle 30 deg about the
// forward axis, so while it circles the elevation stays within 60..120 deg.
TEST(SimulatedReadout, CircumductionSweepsTheConeAndStillHoldsTheArmHanging) {
  const RigDescription rig = gimbal();
  auto circle = simulated(rig, unpaced("circumduction"));
  ASSERT_TRUE(circle);
  ReadoutPipeline pipeline(nominal_mounting(rig, circle->up_world(), false));
  const Collected c = collect(*circle, pipeline, 9.0);
  double max_elevation = 0.0;
  for (const AnatomicalReadout& r : c.readouts) {
    max_elevation = std::max(max_elevation, r.isb.elevation_rad);
  }
  EXPECT_NEAR(max_elevation, 120 * kDeg, 1.0 * kDeg);

  auto still = simulated(rig, unpaced("still"));
  ASSERT_TRUE(still);
  ReadoutPipeline p2(nominal_mounting(rig, still->up_world(), false));
  const Collected s = collect(*still, p2, 2.0);
  ASSERT_FALSE(s.readouts.empty());
  for (const AnatomicalReadout& r : s.readouts) {
    EXPECT_EQ(r.isb.singularity, IsbSingularity::arm_at_side);
    EXPECT_LT(r.isb.elevation_rad, 1e-6);
  }
}

TEST(SimulatedReadout, PacedToTheWallClock) {
  const RigDescription rig = gimbal();
  SimSourceOptions o;
  o.motion = "still";
  o.pace = 1.0;
  auto source = simulated(rig, o);
  ASSERT_TRUE(source);
  ReadoutPipeline pipeline(nominal_mounting(rig, source->up_world(), false));
  const auto w0 = std::chrono::steady_clock::now();
  const Collected c = collect(*source, pipeline, 0.5);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  EXPECT_GT(wall, 0.45);
  EXPECT_LT(wall, 1.5);
  EXPECT_NEAR(static_cast<double>(c.samples.size()), 50.0, 3.0);
}

TEST(SimulatedSourceOptions, AnUnknownMotionSaysWhatIsAccepted) {
  auto s = open_simulated_source(gimbal(), unpaced("no-such-motion"));
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.error().code, ErrorCode::not_found);
  EXPECT_NE(s.error().message.find("codman, circumduction"), std::string::npos)
      << s.error().message;
}

TEST(SimulatedSourceOptions, AZeroMountingErrorAxisIsRefused) {
  SimSourceOptions o = unpaced("still");
  o.mount_error_deg = 10.0;
  o.mount_error_axis = Eigen::Vector3d::Zero();
  auto s = open_simulated_source(gimbal(), o);
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find("--mount-error-axis"), std::string::npos);
}

TEST(SimulatedSourceOptions, TheMisMountedSensorShowsAsTheInjectedError) {
  const RigDescription rig = gimbal();
  SimSourceOptions o = unpaced("still");
  o.mount_error_deg = 12.0;
  auto source = simulated(rig, o);
  ASSERT_TRUE(source);
  ASSERT_TRUE(source->true_q_humerus_imu().has_value());
  EXPECT_NEAR(source->true_q_humerus_imu()->angular_distance_rad(rig.q_humerus_imu), 12 * kDeg,
              1e-9);
  ReadoutPipeline pipeline(nominal_mounting(rig, source->up_world(), false));
  const Collected c = collect(*source, pipeline, 1.0);
  ASSERT_FALSE(c.readouts.empty());
  // Uncalibrated, the readout is off by exactly the mis-mounting.
  EXPECT_NEAR(c.readouts.back().q_thorax_humerus.angular_distance_rad(
                  *c.samples.back().truth_q_thorax_humerus),
              12 * kDeg, 1e-9);
}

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
  auto sim_rig = sim::SimRig::create(rig, {});
  ASSERT_TRUE(sim_rig.has_value()) << sim_rig.error().message;
  auto server = sim::wire::WireServer::create(std::move(sim_rig).value(), {});
  ASSERT_TRUE(server.has_value()) << server.error().message;
  sim::wire::WireServer& wire = **server;
  auto device =
      std::make_unique<sim::wire::Bno055Device>(wire.rig().imu(), sim::wire::Bno055DeviceConfig{});
  auto id = wire.add_device(std::move(device));
  ASSERT_TRUE(id.has_value()) << id.error().message;
  // Forward flexion: Ry(90) Rx(-90) Ry(-90) = Rz(90).
  wire.with_rig([&](sim::SimRig& r) {
    std::array<double, 3> units{};
    const std::array<double, 3> joints{90 * kDeg, -90 * kDeg, -90 * kDeg};
    for (std::size_t j = 0; j < 3; ++j) {
      units[j] = r.rig().joints[j].servo.to_units(joints[j]);
    }
    EXPECT_TRUE(r.bus().activate(units));
    return 0;
  });
  ASSERT_TRUE(wire.start().ok());
  auto source = open_bno055_source(wire.slave_path(*id), {});
  ASSERT_TRUE(source.has_value()) << source.error().message;
  // The simulated chip reports the earth frame (Z up) as a real one does:
  // the source takes it as it would on hardware, whatever the port.
  EXPECT_EQ((*source)->up_world(), Eigen::Vector3d::UnitZ());
  ReadoutPipeline pipeline(nominal_mounting(rig, (*source)->up_world(), false));
  const Collected c = collect(**source, pipeline, 0.6);
  const Rotation truth = wire.with_rig([](sim::SimRig& r) { return r.model().q_thorax_humerus(); });
  wire.stop();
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
  EXPECT_FALSE((*source)->status().stale);
  EXPECT_EQ((*source)->status().sensor_calibration.has_value(), true);
}

// The same chain with the simulated subject facing magnetic north instead
// of east: the uncalibrated readout (whose Z-up thorax faces east) is off by
// the quarter turn, exactly as with a real chip, and a mounting that knows
// the subject's heading (what the heading calibration finds) is right again.
TEST(DeviceSources, ASimulatedSubjectFacingElsewhereNeedsTheHeadingAsOnHardware) {
  const RigDescription rig = gimbal();
  auto sim_rig = sim::SimRig::create(rig, {});
  ASSERT_TRUE(sim_rig.has_value()) << sim_rig.error().message;
  auto server = sim::wire::WireServer::create(std::move(sim_rig).value(), {});
  ASSERT_TRUE(server.has_value()) << server.error().message;
  sim::wire::WireServer& wire = **server;
  sim::wire::Bno055DeviceConfig config;
  config.world_x_heading_deg = 0.0;  // the thorax's forward to magnetic north
  auto id = wire.add_device(std::make_unique<sim::wire::Bno055Device>(wire.rig().imu(), config));
  ASSERT_TRUE(id.has_value()) << id.error().message;
  wire.with_rig([&](sim::SimRig& r) {
    std::array<double, 3> units{};
    const std::array<double, 3> joints{90 * kDeg, -90 * kDeg, -90 * kDeg};  // forward flexion
    for (std::size_t j = 0; j < 3; ++j) {
      units[j] = r.rig().joints[j].servo.to_units(joints[j]);
    }
    EXPECT_TRUE(r.bus().activate(units));
    return 0;
  });
  ASSERT_TRUE(wire.start().ok());
  auto source = open_bno055_source(wire.slave_path(*id), {});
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
  const Rotation truth = wire.with_rig([](sim::SimRig& r) { return r.model().q_thorax_humerus(); });
  ASSERT_GT(c.samples.size(), 20U);
  const SourceSample& last = c.samples.back();
  const AnatomicalReadout wrong = c.readouts.back();
  const AnatomicalReadout right =
      known_heading.update({last.t_s, last.q_world_imu, last.q_world_thorax_imu});
  wire.stop();
  // Off by the subject's quarter turn (a rotation of 90 deg, conjugated by
  // the pose: its angle stays 90).
  EXPECT_NEAR(wrong.q_thorax_humerus.angular_distance_rad(truth), 90 * kDeg, 1.0 * kDeg);
  EXPECT_LT(right.q_thorax_humerus.angular_distance_rad(truth), 0.5 * kDeg);
  EXPECT_NEAR(right.isb.plane_rad, 90 * kDeg, 1.0 * kDeg);
  EXPECT_NEAR(right.isb.elevation_rad, 90 * kDeg, 1.0 * kDeg);
}

// --- pieces ----------------------------------------------------------------------------

TEST(ReadoutPieces, TheNominalThoraxCarriesItsVerticalOntoTheWorldsUp) {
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
TEST(ReadoutPieces, AZUpWorldReadsTheHangingArmAsHanging) {
  const RigDescription rig = gimbal();
  const SensorMounting m = nominal_mounting(rig, Eigen::Vector3d::UnitZ(), false);
  ReadoutPipeline pipeline(m);
  const Rotation q_world_imu = m.q_world_thorax * rig.q_humerus_imu;  // hanging
  const AnatomicalReadout r = pipeline.update({0.0, q_world_imu, std::nullopt});
  EXPECT_LT(r.isb.elevation_rad, 1e-9);
  EXPECT_EQ(r.isb.singularity, IsbSingularity::arm_at_side);
}

TEST(ReadoutPieces, ConflictingSourceOptionsAreNamed) {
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

TEST(ReadoutPieces, TheBridgeNeedsARigOnBridgeChannels) {
  const RigDescription rig =
      *rigfile::load_rig_file(std::string(SWINGSPIN_SOURCE_DIR) + "/rigs/gimbal_yxy_maestro.toml");
  auto s = open_bridge_source(rig, "/dev/swingspin-no-such-port", {});
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::out_of_range);
  EXPECT_NE(s.error().message.find("bridge_pwm"), std::string::npos) << s.error().message;
}

TEST(ReadoutPieces, AMissingBridgePortIsNamed) {
  const RigDescription rig =
      *rigfile::load_rig_file(std::string(SWINGSPIN_SOURCE_DIR) + "/rigs/gimbal_yxy.toml");
  auto s = open_bridge_source(rig, "/dev/swingspin-no-such-port", {});
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("/dev/swingspin-no-such-port"), std::string::npos)
      << s.error().message;
}

// The schema of docs/READOUT.md, checked on a hand-made pose: 90 deg of
// forward flexion, q = Rz(90) = [cos 45, 0, 0, sin 45] (w first).
TEST(ReadoutPieces, SampleJsonCarriesTheDocumentedSchemaWithWFirst) {
  const Rotation flexion = Rotation::from_axis_angle(Eigen::Vector3d::UnitZ(), kPi / 2).value();
  SourceSample s;
  s.t_s = 1.25;
  s.q_world_imu = flexion;
  s.sensor_calibration = 3;
  s.truth_q_thorax_humerus = flexion;
  ReadoutPipeline pipeline;
  const AnatomicalReadout r = pipeline.update({s.t_s, s.q_world_imu, std::nullopt});
  SourceStatus st;
  st.now_s = 1.26;
  const nlohmann::json j =
      nlohmann::json::parse(sample_json(s, r, st, SourceKind::simulated).dump());
  EXPECT_DOUBLE_EQ(j.at("t_s").get<double>(), 1.25);
  EXPECT_EQ(j.at("source"), "simulated");
  EXPECT_FALSE(j.at("calibrated").get<bool>());
  EXPECT_EQ(j.at("sensor_calibration"), 3);
  EXPECT_FALSE(j.at("stale").get<bool>());
  EXPECT_NEAR(j.at("age_s").get<double>(), 0.01, 1e-12);
  const double c45 = std::sqrt(0.5);
  const std::vector<double> q = j.at("q_thorax_humerus").get<std::vector<double>>();
  ASSERT_EQ(q.size(), 4U);
  EXPECT_NEAR(q[0], c45, 1e-12);
  EXPECT_NEAR(q[1], 0.0, 1e-12);
  EXPECT_NEAR(q[2], 0.0, 1e-12);
  EXPECT_NEAR(q[3], c45, 1e-12);
  EXPECT_EQ(j.at("q_world_imu").size(), 4U);
  EXPECT_FALSE(j.contains("q_world_thorax_imu"));
  EXPECT_NEAR(j.at("isb").at("plane_deg").get<double>(), 90.0, 1e-9);
  EXPECT_NEAR(j.at("isb").at("elevation_deg").get<double>(), 90.0, 1e-9);
  EXPECT_NEAR(j.at("isb").at("axial_deg").get<double>(), -90.0, 1e-9);
  EXPECT_EQ(j.at("isb").at("singularity"), "none");
  EXPECT_NEAR(j.at("swing_spin").at("swing_deg").get<double>(), 90.0, 1e-9);
  EXPECT_NEAR(j.at("swing_spin").at("spin_deg").get<double>(), 0.0, 1e-9);
  EXPECT_TRUE(j.at("swing_spin").at("spin_defined").get<bool>());
  EXPECT_EQ(j.at("swing_spin").at("swing_axis").size(), 3U);
  EXPECT_NEAR(j.at("globe").at("plane_deg").get<double>(), 90.0, 1e-9);
  EXPECT_NEAR(j.at("helical").at("angle_deg").get<double>(), 90.0, 1e-9);
  // The humerus's long axis (Y) now points backwards: Rz(90) Y = -X.
  const std::vector<double> y = j.at("axes").at("Y").get<std::vector<double>>();
  EXPECT_NEAR(y[0], -1.0, 1e-12);
  EXPECT_EQ(j.at("thorax_source"), "calibration");
  EXPECT_NEAR(j.at("truth").at("error_deg").get<double>(), 0.0, 1e-9);
  EXPECT_FALSE(j.contains("raw"));
  EXPECT_FALSE(j.contains("recorded"));
}

TEST(ReadoutPieces, AtTheSideTheJsonSaysWhatIsDefinedAndTheGlobeHasNoPlane) {
  const Rotation turned = Rotation::from_axis_angle(Eigen::Vector3d::UnitY(), -kPi / 2).value();
  ReadoutPipeline pipeline;
  const AnatomicalReadout r = pipeline.update({0.0, turned, std::nullopt});
  SourceSample s;
  s.q_world_imu = turned;
  const nlohmann::json j = sample_json(s, r, {}, SourceKind::replay);
  EXPECT_EQ(j.at("isb").at("singularity"), "arm_at_side");
  EXPECT_NEAR(j.at("isb").at("defined_deg").get<double>(), -90.0, 1e-9);
  EXPECT_TRUE(j.at("globe").at("plane_deg").is_null());
  EXPECT_TRUE(j.at("swing_spin").at("swing_axis").is_null());
}

FrameView a_view() {
  FrameView v;
  v.source = "simulated rig";
  v.calibration = "UNCALIBRATED: the nominal mounting";
  SourceSample s;
  s.t_s = 2.0;
  s.q_world_imu = Rotation::from_axis_angle(Eigen::Vector3d::UnitY(), -kPi / 2).value();
  ReadoutPipeline pipeline;
  v.readout = pipeline.update({s.t_s, s.q_world_imu, std::nullopt});
  v.sample = s;
  v.status.now_s = 2.5;
  v.status.age_s = 0.5;
  v.rate_hz = 100.0;
  v.nominal_rate_hz = 100.0;
  return v;
}

// In place: cursor home first, every line cleared to its end, the rest of
// the screen cleared last; no carriage-return tricks, no full clears.
TEST(ReadoutFrame, RedrawsInPlaceLineByLine) {
  const std::string f = render_frame(a_view());
  ASSERT_TRUE(f.starts_with("\x1b[H"));
  ASSERT_TRUE(f.ends_with("\x1b[J"));
  EXPECT_EQ(f.find("\x1b[2J"), std::string::npos);
  std::istringstream lines(f.substr(3, f.size() - 6));
  std::string line;
  int n = 0;
  while (std::getline(lines, line)) {
    EXPECT_TRUE(line.ends_with("\x1b[K")) << "line " << n << ": " << line;
    EXPECT_LT(line.size(), 130U) << line;
    ++n;
  }
  EXPECT_GE(n, 12);
  // Same number of lines before the first sample, so nothing is left over.
  FrameView empty;
  const std::string e = render_frame(empty);
  EXPECT_EQ(std::count(e.begin(), e.end(), '\n'), std::count(f.begin(), f.end(), '\n'));
}

TEST(ReadoutFrame, SaysUncalibratedStaleAndWhatIsDefinedAtTheSide) {
  FrameView v = a_view();
  v.status.stale = true;
  const std::string f = render_frame(v);
  EXPECT_NE(f.find("UNCALIBRATED"), std::string::npos);
  EXPECT_NE(f.find("STALE"), std::string::npos);
  EXPECT_NE(f.find("only plane + axial = -90.0 deg is defined"), std::string::npos) << f;
  EXPECT_NE(f.find("age  0.500 s"), std::string::npos) << f;
  const std::string line = render_line(v);
  EXPECT_NE(line.find("STALE"), std::string::npos);
  EXPECT_NE(line.find("UNCALIBRATED"), std::string::npos);
  EXPECT_TRUE(line.ends_with("\n"));
  EXPECT_EQ(std::count(line.begin(), line.end(), '\n'), 1);
}

// --- the loop, recording and replay ---------------------------------------------------

std::string temp_path(const std::string& name) {
  return ::testing::TempDir() + "swingspin_readout_app_" + name;
}

std::string slurp(std::FILE* f) {
  std::string text;
  char buf[8192];
  for (std::size_t n = 0; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) {
    text.append(buf, n);
  }
  return text;
}

std::string read_file(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    return {};
  }
  std::string text = slurp(f);
  std::fclose(f);
  return text;
}

struct Recorded {
  std::vector<nlohmann::json> lines;
  LoopResult result;
};

/// The loop in JSON mode into a temporary file, recording to `path`.
Recorded record_run(const std::string& path, double seconds, bool raw) {
  Recorded out;
  const RigDescription rig = gimbal();
  SimSourceOptions o = unpaced("codman");
  o.raw = raw;
  auto source = simulated(rig, o);
  if (!source) {
    return out;
  }
  ReadoutPipeline pipeline(nominal_mounting(rig, source->up_world(), false));
  readout_io::RecordingHeader header;
  header.source = source->description();
  header.mounting = pipeline.mounting();
  auto writer = readout_io::RecordingWriter::create(path, header);
  EXPECT_TRUE(writer.has_value()) << writer.error().message;
  LoopConfig config;
  config.json = true;
  config.duration_s = seconds;
  config.recorder = &*writer;
  std::FILE* f = std::tmpfile();
  auto result = run_display_loop(*source, pipeline, config, f);
  EXPECT_TRUE(result.has_value()) << result.error().message;
  EXPECT_TRUE(writer->close().ok());
  std::rewind(f);
  char buf[8192];
  std::string text;
  for (std::size_t n = 0; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) {
    text.append(buf, n);
  }
  std::fclose(f);
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    out.lines.push_back(nlohmann::json::parse(line));
  }
  out.result = *result;
  return out;
}

TEST(ReadoutLoop, JsonGivesOneParsableObjectPerSampleAndStopsAtTheDuration) {
  const std::string path = temp_path("json.csv");
  const Recorded r = record_run(path, 2.0, false);
  EXPECT_EQ(r.lines.size(), r.result.samples);
  EXPECT_NEAR(static_cast<double>(r.lines.size()), 200.0, 2.0);
  for (const nlohmann::json& j : r.lines) {
    ASSERT_TRUE(j.contains("isb"));
    ASSERT_TRUE(j.contains("truth"));
  }
  EXPECT_LT(r.result.truth_max_rad, 1e-6 * kDeg);
  EXPECT_EQ(r.result.frames, 0U);
  std::remove(path.c_str());
}

// Record, then replay through the same readout: the angles come out as
// they went in (the recording keeps every sample's quaternion to the bit
// and the mounting the readout used).
TEST(RecordAndReplay, ReplayReproducesTheRecordedAnglesSampleForSample) {
  const std::string path = temp_path("replay.csv");
  const Recorded live = record_run(path, 3.0, true);
  auto rec = readout_io::read_recording(path);
  ASSERT_TRUE(rec.has_value()) << rec.error().message;
  EXPECT_TRUE(rec->warnings.empty());
  ASSERT_EQ(rec->rows.size(), live.lines.size());
  ASSERT_TRUE(rec->rows.front().raw.has_value());
  ASSERT_TRUE(rec->header.mounting.has_value());
  ReadoutPipeline pipeline(*rec->header.mounting);
  auto source = open_replay_source(std::move(rec).value(), 0.0, path);
  ASSERT_TRUE(source.has_value()) << source.error().message;
  const Collected c = collect(**source, pipeline, 1e9);
  ASSERT_EQ(c.readouts.size(), live.lines.size());
  double max_diff = 0.0;
  for (std::size_t i = 0; i < c.readouts.size(); ++i) {
    const nlohmann::json& j = live.lines[i];
    EXPECT_DOUBLE_EQ(c.samples[i].t_s, j.at("t_s").get<double>());
    max_diff = std::max(
        {max_diff,
         std::abs(c.readouts[i].isb.plane_rad / kDeg - j.at("isb").at("plane_deg").get<double>()),
         std::abs(c.readouts[i].isb.elevation_rad / kDeg -
                  j.at("isb").at("elevation_deg").get<double>()),
         std::abs(c.readouts[i].isb.axial_rad / kDeg - j.at("isb").at("axial_deg").get<double>()),
         std::abs(c.readouts[i].swing_spin.spin_rad / kDeg -
                  j.at("swing_spin").at("spin_deg").get<double>())});
  }
  EXPECT_LT(max_diff, 1e-9);
  EXPECT_TRUE((*source)->status().finished);
  std::remove(path.c_str());
}

// A recording cut off mid-row (the program was killed): the complete rows
// replay, the cut one is skipped with a warning naming the line.
TEST(RecordAndReplay, ATruncatedRecordingReplaysItsCompleteRowsWithAWarning) {
  const std::string path = temp_path("cut.csv");
  const Recorded live = record_run(path, 1.0, false);
  std::string text = read_file(path);
  ASSERT_GT(text.size(), 100U);
  const std::size_t last_row = text.rfind('\n', text.size() - 2) + 1;
  text.resize(last_row + 10);  // ten characters into the last row
  auto rec = readout_io::parse_recording(text, path);
  ASSERT_TRUE(rec.has_value()) << rec.error().message;
  ASSERT_EQ(rec->warnings.size(), 1U);
  EXPECT_NE(rec->warnings[0].find(path + ":"), std::string::npos) << rec->warnings[0];
  EXPECT_EQ(rec->rows.size(), live.lines.size() - 1);
  ReadoutPipeline pipeline(*rec->header.mounting);
  auto source = open_replay_source(std::move(rec).value(), 0.0, path);
  ASSERT_TRUE(source.has_value());
  LoopConfig config;
  config.json = true;
  std::FILE* f = std::tmpfile();
  auto result = run_display_loop(**source, pipeline, config, f);
  std::fclose(f);
  ASSERT_TRUE(result.has_value()) << result.error().message;
  EXPECT_EQ(result->samples, live.lines.size() - 1);
  ASSERT_TRUE(result->recorded_max_diff_rad.has_value());
  EXPECT_LT(*result->recorded_max_diff_rad, 1e-9 * kDeg);
  std::remove(path.c_str());
}

TEST(RecordAndReplay, ReplayKeepsTheRecordedPace) {
  readout_io::Recording rec;
  for (int i = 0; i <= 50; ++i) {
    rec.rows.emplace_back().t_s = 10.0 + 0.02 * i;  // 1 s at 50 Hz
  }
  ReadoutPipeline pipeline;
  auto source = open_replay_source(std::move(rec), 4.0, "paced");
  ASSERT_TRUE(source.has_value());
  LoopConfig config;
  config.json = true;
  std::FILE* f = std::tmpfile();
  const auto w0 = std::chrono::steady_clock::now();
  auto result = run_display_loop(**source, pipeline, config, f);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  std::fclose(f);
  ASSERT_TRUE(result.has_value());
  EXPECT_EQ(result->samples, 51U);
  EXPECT_GT(wall, 0.22);  // 1 s of recording at 4x
  EXPECT_LT(wall, 0.8);
}

TEST(RecordAndReplay, AnEmptyRecordingOrANegativeSpeedIsRefused) {
  EXPECT_FALSE(open_replay_source(readout_io::Recording{}, 1.0, "empty").has_value());
  readout_io::Recording one;
  one.rows.emplace_back();
  auto s = open_replay_source(std::move(one), -1.0, "x");
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find("--speed"), std::string::npos);
}

// A frame display into a file: one frame per write, the cursor hidden
// first and shown again last.
TEST(ReadoutLoop, ATerminalDisplayRestoresTheCursorAndRefreshesAtItsRate) {
  const RigDescription rig = gimbal();
  SimSourceOptions o;
  o.motion = "codman";
  o.pace = 1.0;
  auto source = simulated(rig, o);
  ASSERT_TRUE(source);
  ReadoutPipeline pipeline(nominal_mounting(rig, source->up_world(), false));
  LoopConfig config;
  config.tty = true;
  config.rate_hz = 30.0;
  config.duration_s = 1.0;
  std::FILE* f = std::tmpfile();
  auto result = run_display_loop(*source, pipeline, config, f);
  ASSERT_TRUE(result.has_value()) << result.error().message;
  std::rewind(f);
  std::string text;
  char buf[8192];
  for (std::size_t n = 0; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) {
    text.append(buf, n);
  }
  std::fclose(f);
  EXPECT_TRUE(text.starts_with("\x1b[?25l\x1b[2J"));
  EXPECT_TRUE(text.ends_with("\x1b[?25h"));
  std::size_t frames = 0;
  for (std::size_t p = text.find("\x1b[H"); p != std::string::npos;
       p = text.find("\x1b[H", p + 1)) {
    ++frames;
  }
  EXPECT_EQ(frames, result->frames);
  const double hz = static_cast<double>(result->frames) / result->wall_s;
  figure("readout.display_refresh_hz", hz, "Hz");
  EXPECT_GT(hz, 20.0);
  EXPECT_LT(hz, 36.0);
}

// --- the command line -----------------------------------------------------------------

using test::parse_readout;
using test::Parsed;

TEST(ReadoutCommandLine, HidTakesAnOptionalPath) {
  Parsed none = parse_readout({});
  ASSERT_TRUE(none.ok);
  EXPECT_FALSE(none.options.source.hid.has_value());
  EXPECT_FALSE(none.options.source.sim_options_given);
  Parsed first = parse_readout({"--hid"});
  ASSERT_TRUE(first.ok);
  ASSERT_TRUE(first.options.source.hid.has_value());
  EXPECT_EQ(*first.options.source.hid, "");
  Parsed path = parse_readout({"--hid", "/dev/hidraw3", "--json"});
  ASSERT_TRUE(path.ok);
  EXPECT_EQ(path.options.source.hid.value_or("?"), "/dev/hidraw3");
  EXPECT_TRUE(path.options.json);
}

TEST(ReadoutCommandLine, SimulatedOptionsAreNotedAndRangesChecked) {
  Parsed p = parse_readout({"--motion", "still", "--mount-error-deg", "10", "--mount-error-axis",
                            "0", "1", "0", "--pace", "0"});
  ASSERT_TRUE(p.ok);
  EXPECT_TRUE(p.options.source.sim_options_given);
  EXPECT_EQ(p.options.source.sim.mount_error_axis, Eigen::Vector3d::UnitY());
  EXPECT_DOUBLE_EQ(p.options.source.sim.pace, 0.0);
  EXPECT_FALSE(parse_readout({"--rate-hz", "10"}).ok);
  EXPECT_FALSE(parse_readout({"--rate-hz", "150"}).ok);
  EXPECT_FALSE(parse_readout({"--world-up", "x"}).ok);
  EXPECT_FALSE(parse_readout({"--no-such-option"}).ok);
}

TEST(ReadoutCommand, ConflictingOptionsExitWithStatusTwo) {
  ReadoutOptions o;
  o.source.port = "/dev/ttyUSB0";
  o.source.hid = "";
  EXPECT_EQ(run_readout(o), 2);
}

TEST(ReadoutCommand, AMissingOrBadCalibrationFileExitsWithStatusOne) {
  ReadoutOptions o;
  o.calibration_path = temp_path("no-such-calibration.toml");
  EXPECT_EQ(run_readout(o), 1);
  const std::string bad = temp_path("bad-calibration.toml");
  std::ofstream(bad) << "[calibration]\nformat = 7\n";
  o.calibration_path = bad;
  EXPECT_EQ(run_readout(o), 1);
  std::remove(bad.c_str());
}

TEST(ReplayCommand, AMissingFileExitsWithStatusOne) {
  ReplayOptions o;
  o.path = temp_path("no-such-recording.csv");
  EXPECT_EQ(run_replay(o), 1);
}

}  // namespace
}  // namespace swingspin::app

// --- the browser view's publisher ---------------------------------------------------

namespace swingspin::app {
namespace {

TEST(WebPublisher, PacesSamplesKeepsTheNewestAndRepeatsTheLastMarkedStale) {
  web::WebViewOptions wo;
  wo.port = 0;
  auto view = web::WebView::start(wo);
  ASSERT_TRUE(view) << view.error().message;
  web::test::EventStreamReader page((*view)->port());
  ASSERT_TRUE(page.head().has_value());
  WebPublisher publisher(view->get(), "test", /*max_hz=*/2.0);
  ASSERT_TRUE(publisher.active());
  const AnatomicalReadout a =
      anatomical_readout(*Rotation::from_axis_angle(Eigen::Vector3d::UnitZ(), 0.5));
  publisher.offer(0.00, a);
  publisher.offer(0.01, a);  // within 1/2 s of the first: held back
  publisher.offer(0.02, a);  // replaces it
  EXPECT_EQ((*view)->stats().published, 1U);
  publisher.idle(false);  // not due yet
  EXPECT_EQ((*view)->stats().published, 1U);
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  publisher.idle(false);  // due: the held-back newest goes out
  EXPECT_EQ((*view)->stats().published, 2U);
  publisher.idle(false);  // nothing pending, not stale: nothing
  EXPECT_EQ((*view)->stats().published, 2U);
  publisher.idle(true);  // stale, but the last went out under 0.5 s ago
  EXPECT_EQ((*view)->stats().published, 2U);
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  publisher.idle(true);  // stale: the last again
  EXPECT_EQ((*view)->stats().published, 3U);
  publisher.offer(1.0, a);   // under 1/2 s after the stale repeat: held back
  publisher.offer(1.01, a);  // replaces it
  publisher.flush();         // the held-back newest, at the end
  EXPECT_EQ((*view)->stats().published, 4U);

  // What the page got: the four samples in order, the third marked stale.
  std::vector<nlohmann::json> samples;
  for (const web::test::SseEvent& e : page.read_until(
           4, [](const web::test::SseEvent& ev) { return ev.event.empty(); }, 5.0)) {
    if (e.event.empty()) {
      samples.push_back(nlohmann::json::parse(e.data));
    }
  }
  ASSERT_EQ(samples.size(), 4U);
  const std::vector<double> t = {0.00, 0.02, 0.02, 1.01};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(samples[i]["t_s"].get<double>(), t[i]) << i;
    EXPECT_EQ(samples[i]["stale"].get<bool>(), i == 2) << i;
    EXPECT_EQ(samples[i]["source"], "test");
  }
}

TEST(WebPublisher, WithoutAViewItDoesNothing) {
  WebPublisher publisher(nullptr, "none");
  EXPECT_FALSE(publisher.active());
  publisher.offer(0.0, anatomical_readout(Rotation::identity()));
  publisher.idle(true);
  publisher.flush();
}

}  // namespace
}  // namespace swingspin::app
