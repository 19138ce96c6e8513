// The simulated rig as a sample source: a rig session on the simulated
// backend moving through its scripted motion, read against the model's
// ground truth and an ISB extraction from the matrix written here.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "rig_test_support.hpp"
#include "swingspin/core/readout.hpp"
#include "swingspin/rig/readout.hpp"
#include "swingspin/rig/simulated_source.hpp"
#include "swingspin/sim/sim_clock.hpp"

namespace swingspin::rig {
namespace {

using namespace test;  // NOLINT(google-build-using-namespace): the tests' helpers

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
  // Never ahead of the wall clock (the rig time is computed from it); how
  // far behind depends on the machine's load, so no upper bound here: the
  // pace itself is asserted on a hand-moved clock below.
  EXPECT_GT(wall, 0.45);
  EXPECT_NEAR(static_cast<double>(c.samples.size()), 50.0, 3.0);
}

// The pace against a clock moved by hand: each poll moves the rig on by the
// wall time since the last times the pace, exactly (the fused sensor's
// 100 Hz samples counted from its own timestamps).
TEST(SimulatedReadout, EachPollMovesTheRigOnByTheWallTimeTimesThePace) {
  const RigDescription rig = gimbal();
  sim::SimClock wall;
  SimSourceOptions o;
  o.motion = "still";
  o.pace = 2.0;
  o.wall = &wall;
  auto source = simulated(rig, o);
  ASSERT_TRUE(source);
  std::vector<SourceSample> out;
  ASSERT_TRUE(source->poll(out));
  const double start_s = source->status().now_s;
  for (const double dt_s : {0.1, 0.12, 0.05}) {
    out.clear();
    const double before_s = source->status().now_s;
    ASSERT_TRUE(wall.advance(dt_s));
    ASSERT_TRUE(source->poll(out));
    const double after_s = source->status().now_s;
    // 200 Hz ticks: the rig reaches the target to within half a tick.
    EXPECT_NEAR(after_s - before_s, 2.0 * dt_s, 0.0025 + 1e-9) << "after " << dt_s << " s";
    ASSERT_FALSE(out.empty());
    for (const SourceSample& x : out) {
      EXPECT_GT(x.t_s, before_s - 0.01);
      EXPECT_LE(x.t_s, after_s + 1e-9);
    }
    // The fused sensor's 100 Hz: one sample per 10 ms of rig time.
    EXPECT_NEAR(static_cast<double>(out.size()), (after_s - before_s) / 0.01, 1.0);
  }
  EXPECT_NEAR(source->status().now_s - start_s, 2.0 * 0.27, 0.0025 + 1e-9);
  // Far behind (the process was suspended): the rig moves on by at most a
  // quarter second of its time in one poll, then keeps the pace from there.
  const double suspended_s = source->status().now_s;
  ASSERT_TRUE(wall.advance(5.0));
  out.clear();
  ASSERT_TRUE(source->poll(out));
  EXPECT_NEAR(source->status().now_s - suspended_s, 0.25, 0.0025 + 1e-9);
  const double resumed_s = source->status().now_s;
  ASSERT_TRUE(wall.advance(0.1));
  ASSERT_TRUE(source->poll(out));
  EXPECT_NEAR(source->status().now_s - resumed_s, 0.2, 0.0025 + 1e-9);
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

}  // namespace
}  // namespace swingspin::rig
