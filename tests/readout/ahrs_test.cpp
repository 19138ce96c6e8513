// The AHRS on simulated motion with known ground truth (SimRawImu on the
// reference rig): alignment, static and dynamic error, convergence from a
// wrong start, 6-axis behaviour, bias estimation, acceleration and magnetic
// rejection with recovery, bad input, allocation-free updates. The figures
// are printed ("[figure] ...") and recorded as test properties.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "readout/readout_fixtures.hpp"
#include "support/allocation_counter.hpp"
#include "swingspin/core/ahrs.hpp"

namespace swingspin::readout_test {
namespace {

void figure(const std::string& name, double value, const char* unit) {
  std::printf("[figure] %s = %.4g %s\n", name.c_str(), value, unit);
  ::testing::Test::RecordProperty(name, std::to_string(value));
}

Ahrs make_ahrs(const AhrsConfig& c = {}) {
  auto a = Ahrs::create(c);
  EXPECT_TRUE(a.has_value()) << (a ? "" : a.error().message);
  return a ? *a : *Ahrs::create(AhrsConfig{});
}

struct ErrorPoint {
  double t_s;
  double error_rad;    ///< full orientation error
  double tilt_rad;     ///< tilt only
  double heading_rad;  ///< signed turn about world up of estimate vs truth
};

/// Feeds every sample to the filter during `path`, recording the errors.
std::vector<ErrorPoint> track(Bench& bench, Ahrs& ahrs, const std::vector<Waypoint>& path) {
  std::vector<ErrorPoint> out;
  bench.run(path, [&] {
    while (auto s = bench.humerus().next()) {
      (void)ahrs.update(*s);
      const Rotation truth = bench.humerus().q_world_imu_at(s->t_s);
      const Rotation est = ahrs.q_world_imu();
      const Rotation diff = est * truth.inverse();  // world-side difference
      const Eigen::Vector3d v(diff.x(), diff.y(), diff.z());
      const double heading = 2.0 * std::atan2(v.y(), std::abs(diff.w())) * (diff.w() < 0 ? -1 : 1);
      out.push_back({s->t_s, est.angular_distance_rad(truth), tilt_error_rad(est, truth), heading});
    }
  });
  return out;
}

struct Stats {
  double rms = 0.0;
  double max = 0.0;
};
template <class Field>
Stats stats(const std::vector<ErrorPoint>& e, double from_s, double to_s, Field field) {
  Stats s;
  int n = 0;
  for (const ErrorPoint& p : e) {
    if (p.t_s < from_s || p.t_s > to_s) {
      continue;
    }
    const double v = field(p);
    s.rms += v * v;
    s.max = std::max(s.max, std::abs(v));
    ++n;
  }
  s.rms = n > 0 ? std::sqrt(s.rms / n) : 0.0;
  return s;
}
const auto kFull = [](const ErrorPoint& p) { return p.error_rad; };
const auto kTilt = [](const ErrorPoint& p) { return p.tilt_rad; };

TEST(Ahrs, FirstIdealSampleAlignsExactly) {
  sim::SimRawImuConfig c;
  c.q_mount_error = rotation_of(rot_y(0.7) * rot_x(-0.4) * rot_z(1.1));
  Bench bench(c);
  ASSERT_TRUE(bench.ok());
  Ahrs ahrs = make_ahrs();
  bench.rig().advance(0.01);
  const auto s = bench.humerus().next();
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(ahrs.update(*s), AhrsStep::aligned);
  EXPECT_LT(ahrs.q_world_imu().angular_distance_rad(bench.humerus().q_world_imu_at(s->t_s)), 1e-9);
  EXPECT_TRUE(ahrs.heading_referenced());
}

TEST(Ahrs, StaticErrorWithTypicalNoiseAndBiasIsSmall) {
  Bench bench(sim::typical_raw_imu_config(11));
  ASSERT_TRUE(bench.ok());
  Ahrs ahrs = make_ahrs();
  const auto e = track(bench, ahrs, {{{0, 0, 0}, 20.0}});
  const Stats s = stats(e, 10.0, 20.0, kFull);
  figure("ahrs.static.rms_deg", s.rms / kDeg, "deg");
  figure("ahrs.static.max_deg", s.max / kDeg, "deg");
  EXPECT_LT(s.rms, 0.2 * kDeg);
  EXPECT_LT(s.max, 0.4 * kDeg);
}

TEST(Ahrs, DynamicErrorThroughCodmansMovementStaysWithinAFewDegrees) {
  Bench bench(sim::typical_raw_imu_config(12));
  ASSERT_TRUE(bench.ok());
  Ahrs ahrs = make_ahrs();
  const double rest = 10.0;
  const auto e = track(bench, ahrs, codman_motion(rest));
  const double motion_end = rest + 0.6 + 3.0 + 0.6;
  const Stats s = stats(e, rest, motion_end, kFull);
  const Stats after = stats(e, motion_end + 1.0, motion_end + 2.0, kFull);
  figure("ahrs.codman.rms_deg", s.rms / kDeg, "deg");
  figure("ahrs.codman.max_deg", s.max / kDeg, "deg");
  figure("ahrs.codman.after_rest_rms_deg", after.rms / kDeg, "deg");
  EXPECT_LT(s.rms, 0.7 * kDeg);
  EXPECT_LT(s.max, 1.5 * kDeg);
  EXPECT_LT(after.rms, 0.7 * kDeg);
}

TEST(Ahrs, ConvergesFromAWrongStartWithinTheStartupPhase) {
  sim::SimRawImuConfig c = sim::typical_raw_imu_config(13);
  // The person faces 150 deg away from north and the sensor is strapped
  // 40 deg off about its X axis: far from the filter's identity start.
  c.q_world_thorax = axis_angle_deg(Eigen::Vector3d::UnitY(), 150.0);
  c.q_mount_error = axis_angle_deg(Eigen::Vector3d::UnitX(), 40.0);
  Bench bench(c);
  ASSERT_TRUE(bench.ok());
  AhrsConfig config;
  config.align_on_first_sample = false;
  Ahrs ahrs = make_ahrs(config);
  const auto e = track(bench, ahrs, {{{0, 0, 0}, 8.0}});
  ASSERT_FALSE(e.empty());
  figure("ahrs.convergence.initial_error_deg", e.front().error_rad / kDeg, "deg");
  double converged_s = -1.0;
  for (std::size_t i = e.size(); i-- > 0;) {
    if (e[i].error_rad > 1.0 * kDeg) {
      converged_s = i + 1 < e.size() ? e[i + 1].t_s : -1.0;
      break;
    }
  }
  figure("ahrs.convergence.time_to_1deg_s", converged_s, "s");
  EXPECT_GT(e.front().error_rad, 120.0 * kDeg);
  EXPECT_GT(converged_s, 0.0);
  EXPECT_LT(converged_s, 0.5 * ahrs.config().startup_period_s);
}

TEST(Ahrs, SixAxisModeKeepsTiltAndReportsBoundedHeadingDrift) {
  sim::SimRawImuConfig c = sim::typical_raw_imu_config(14);
  c.has_magnetometer = false;
  Bench bench(c);
  ASSERT_TRUE(bench.ok());
  Ahrs ahrs = make_ahrs();
  const double rest = 10.0;
  const auto e = track(bench, ahrs, codman_motion(rest));
  EXPECT_FALSE(ahrs.heading_referenced());
  const double end = e.back().t_s;
  const Stats tilt = stats(e, rest, end, kTilt);
  const auto heading_at = [&](double t) {
    for (const ErrorPoint& p : e) {
      if (p.t_s >= t) {
        return p.heading_rad;
      }
    }
    return e.back().heading_rad;
  };
  // The start heading is the levelling rotation's: compare with it.
  const double drift_motion = heading_at(end) - heading_at(rest);
  const double drift_rest = heading_at(rest) - heading_at(3.0);
  figure("ahrs.6axis.tilt_rms_deg", tilt.rms / kDeg, "deg");
  figure("ahrs.6axis.tilt_max_deg", tilt.max / kDeg, "deg");
  figure("ahrs.6axis.heading_drift_rest_3_to_10s_deg", drift_rest / kDeg, "deg");
  figure("ahrs.6axis.heading_drift_through_motion_deg", drift_motion / kDeg, "deg");
  EXPECT_LT(tilt.rms, 0.6 * kDeg);
  EXPECT_LT(tilt.max, 1.0 * kDeg);
  EXPECT_LT(std::abs(drift_rest), 1.0 * kDeg);
  EXPECT_LT(std::abs(drift_motion), 1.0 * kDeg);
}

TEST(Ahrs, EstimatesTheGyroBiasAtRestWithAndWithoutMagnetometer) {
  for (const bool mag : {true, false}) {
    sim::SimRawImuConfig c = sim::typical_raw_imu_config(15);
    c.gyro_bias_deg_s = Eigen::Vector3d(2.0, -1.5, 1.0);
    c.has_magnetometer = mag;
    Bench bench(c);
    ASSERT_TRUE(bench.ok());
    Ahrs ahrs = make_ahrs();
    double error_at_10s = 0.0;
    int ticks = 0;
    bench.run({{{0, 0, 0}, 10.0}}, [&] {
      while (auto s = bench.humerus().next()) {
        (void)ahrs.update(*s);
      }
      if (++ticks == 2000) {
        error_at_10s = (ahrs.gyro_bias_rad_s() - bench.humerus().gyro_bias_rad_s()).norm();
      }
    });
    const std::string name =
        mag ? "ahrs.bias_error_after_10s_9axis" : "ahrs.bias_error_after_10s_6axis";
    figure(name + "_deg_s", error_at_10s / kDeg, "deg/s");
    EXPECT_LT(error_at_10s, 0.05 * kDeg) << (mag ? "9-axis" : "6-axis");
    EXPECT_TRUE(ahrs.status().still);
  }
}

TEST(Ahrs, AccelerationRejectionEngagesDuringFastMovesAndNotAtRest) {
  sim::SimRawImuConfig c = sim::typical_raw_imu_config(16);
  c.p_humerus_imu_m = Eigen::Vector3d(0.0, -0.30, 0.04);  // at the elbow: larger accelerations
  Bench bench(c);
  ASSERT_TRUE(bench.ok());
  Ahrs ahrs = make_ahrs();
  int rejected_rest = 0;
  int rejected_motion = 0;
  bench.run({{{0, 0, 0}, 5.0}}, [&] {
    while (auto s = bench.humerus().next()) {
      (void)ahrs.update(*s);
      rejected_rest += (s->t_s > 3.5 && ahrs.status().accel_rejected) ? 1 : 0;
    }
  });
  bench.run({{{0, -120, 0}, 0.45}, {{0, 0, 0}, 0.45}, {{0, 0, 0}, 1.0}}, [&] {
    while (auto s = bench.humerus().next()) {
      (void)ahrs.update(*s);
      rejected_motion += ahrs.status().accel_rejected ? 1 : 0;
    }
  });
  figure("ahrs.rejection.rejected_samples_in_fast_moves", rejected_motion, "samples");
  EXPECT_EQ(rejected_rest, 0);
  EXPECT_GT(rejected_motion, 10);
  EXPECT_FALSE(ahrs.status().accel_rejected);  // still again
}

TEST(Ahrs, MagneticDisturbanceIsRejectedWhereAPlainFilterFollowsIt) {
  double heading_error_with = 0.0;
  double heading_error_without = 0.0;
  for (const bool rejection : {true, false}) {
    sim::SimRawImuConfig c = sim::typical_raw_imu_config(17);
    // 30 uT sideways for 5 s: the field turns about 50 deg, its dip by 12.
    c.mag_disturbance = sim::MagneticDisturbance{6.0, 11.0, Eigen::Vector3d(0.0, 0.0, 30.0)};
    Bench bench(c);
    ASSERT_TRUE(bench.ok());
    AhrsConfig config;
    config.magnetic_rejection = rejection;
    Ahrs ahrs = make_ahrs(config);
    const auto e = track(bench, ahrs, {{{0, 0, 0}, 12.0}});
    (rejection ? heading_error_with : heading_error_without) = stats(e, 6.0, 11.0, kFull).max;
    if (rejection) {
      EXPECT_TRUE(ahrs.heading_referenced());
    }
  }
  figure("ahrs.mag_disturbance.max_error_rejecting_deg", heading_error_with / kDeg, "deg");
  figure("ahrs.mag_disturbance.max_error_not_rejecting_deg", heading_error_without / kDeg, "deg");
  EXPECT_LT(heading_error_with, 1.0 * kDeg);
  EXPECT_GT(heading_error_without, 10.0 * kDeg);
}

TEST(Ahrs, RecoversWhenTheAccelerometerHasBeenRefusedTooLong) {
  sim::SimRawImuConfig c = sim::typical_raw_imu_config(18);
  c.q_mount_error = axis_angle_deg(Eigen::Vector3d::UnitZ(), 60.0);
  Bench bench(c);
  ASSERT_TRUE(bench.ok());
  AhrsConfig config;
  config.align_on_first_sample = false;
  config.startup_period_s = 0.0;  // no start-up phase: the angle test applies at once
  config.accel_recovery_s = 2.0;
  config.mag_recovery_s = 2.0;
  Ahrs ahrs = make_ahrs(config);
  bool recovering_seen = false;
  double error_at_1s = 0.0;
  bool rejected_at_1s = false;
  std::vector<ErrorPoint> e;
  bench.run({{{0, 0, 0}, 15.0}}, [&] {
    while (auto s = bench.humerus().next()) {
      (void)ahrs.update(*s);
      recovering_seen = recovering_seen || ahrs.status().accel_recovering;
      const double err =
          ahrs.q_world_imu().angular_distance_rad(bench.humerus().q_world_imu_at(s->t_s));
      if (std::abs(s->t_s - 1.0) < 1e-9) {
        error_at_1s = err;
        rejected_at_1s = ahrs.status().accel_rejected;
      }
      e.push_back({s->t_s, err, 0.0, 0.0});
    }
  });
  EXPECT_GT(error_at_1s, 30.0 * kDeg);
  EXPECT_TRUE(rejected_at_1s);
  EXPECT_TRUE(recovering_seen);
  EXPECT_LT(e.back().error_rad, 1.0 * kDeg);
  EXPECT_FALSE(ahrs.status().accel_recovering);  // back to normal once agreed
}

TEST(Ahrs, IgnoresNonFiniteAndOutOfOrderSamples) {
  Ahrs ahrs = make_ahrs();
  RawImuSample s;
  s.t_s = 1.0;
  s.accel_mps2 = Eigen::Vector3d(0, 9.8, 0);
  EXPECT_EQ(ahrs.update(s), AhrsStep::aligned);
  const Rotation before = ahrs.q_world_imu();
  RawImuSample bad = s;
  bad.t_s = 1.01;
  bad.gyro_rad_s.x() = std::nan("");
  EXPECT_EQ(ahrs.update(bad), AhrsStep::rejected_non_finite);
  bad = s;
  bad.t_s = 1.01;
  bad.mag_uT = Eigen::Vector3d(std::numeric_limits<double>::infinity(), 0, 0);
  EXPECT_EQ(ahrs.update(bad), AhrsStep::rejected_non_finite);
  bad = s;
  bad.gyro_rad_s = Eigen::Vector3d(1, 0, 0);
  EXPECT_EQ(ahrs.update(bad), AhrsStep::rejected_time);  // same time
  bad.t_s = 0.5;
  EXPECT_EQ(ahrs.update(bad), AhrsStep::rejected_time);
  EXPECT_TRUE(ahrs.q_world_imu().is_near(before, 0.0));
  ASSERT_TRUE(ahrs.last_t_s().has_value());
  EXPECT_EQ(*ahrs.last_t_s(), 1.0);
}

TEST(Ahrs, AGapSkipsIntegrationAndRestartsTheStartupPhase) {
  Ahrs ahrs = make_ahrs();
  RawImuSample s;
  s.accel_mps2 = Eigen::Vector3d(0, 9.8, 0);
  for (int k = 0; k < 1000; ++k) {
    s.t_s = 0.005 * k;
    (void)ahrs.update(s);
  }
  EXPECT_FALSE(ahrs.status().initialising);
  s.t_s += 0.5;
  s.gyro_rad_s = Eigen::Vector3d(0, 10.0, 0);  // would turn 5 rad if integrated over the gap
  const Rotation before = ahrs.q_world_imu();
  EXPECT_EQ(ahrs.update(s), AhrsStep::gap);
  EXPECT_TRUE(ahrs.q_world_imu().is_near(before, 0.0));
  EXPECT_TRUE(ahrs.status().initialising);
}

TEST(Ahrs, RefusesABadConfigurationNamingTheField) {
  AhrsConfig c;
  c.gain = -1.0;
  auto a = Ahrs::create(c);
  ASSERT_FALSE(a.has_value());
  EXPECT_EQ(a.error().code, ErrorCode::out_of_range);
  EXPECT_NE(a.error().message.find("gain"), std::string::npos);
  c = AhrsConfig{};
  c.startup_gain = 0.1;
  auto b = Ahrs::create(c);
  ASSERT_FALSE(b.has_value());
  EXPECT_NE(b.error().message.find("startup_gain"), std::string::npos);
  c = AhrsConfig{};
  c.max_gap_s = std::nan("");
  auto d = Ahrs::create(c);
  ASSERT_FALSE(d.has_value());
  EXPECT_EQ(d.error().code, ErrorCode::non_finite);
}

TEST(Ahrs, UpdateDoesNotAllocate) {
  Ahrs ahrs = make_ahrs();
  std::vector<RawImuSample> samples(2000);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    samples[k].t_s = 0.005 * static_cast<double>(k);
    samples[k].accel_mps2 = Eigen::Vector3d(0.1, 9.7, -0.2);
    samples[k].gyro_rad_s = Eigen::Vector3d(0.01, -0.02, 0.3);
    samples[k].mag_uT = Eigen::Vector3d(20.0, -40.0, 5.0);
  }
  const std::size_t before = control_test::allocation_count();
  for (const RawImuSample& s : samples) {
    (void)ahrs.update(s);
  }
  EXPECT_EQ(control_test::allocation_count(), before);
}

}  // namespace
}  // namespace swingspin::readout_test
