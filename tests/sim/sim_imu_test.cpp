// The simulated IMU against independent expectations: matrix products of
// the rig's chain and mounting, hand-computed poses of a servo moving at its
// rated speed (400 deg/s), and the statistics of seeded noise.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <vector>

#include "sim_reference.hpp"
#include "sim_test_rigs.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/sim/sim_rig.hpp"

namespace swingspin::sim {
namespace {

using sim_test::axis_angle_deg;
using sim_test::chain_matrix;
using sim_test::gimbal_rig;
using sim_test::matrix_of;
using sim_test::max_abs_diff;
using sim_test::rodrigues;
using sim_test::rotation_vector;
using sim_test::zxy_dynamixel_rig;

std::unique_ptr<SimRig> make_rig(const RigDescription& rig, const SimConfig& config) {
  auto r = SimRig::create(rig, config);
  EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().message);
  return std::move(r).value();
}

std::array<double, 3> radians(const std::array<double, 3>& deg) {
  return {deg_to_rad(deg[0]), deg_to_rad(deg[1]), deg_to_rad(deg[2])};
}

Eigen::Matrix3d ry_deg(double deg) {
  return rodrigues(Eigen::Vector3d::UnitY(), deg_to_rad(deg));
}

TEST(SimImu, IdealSensorReportsTheHumerusTimesItsMounting) {
  for (const RigDescription& rig : {gimbal_rig(), zxy_dynamixel_rig()}) {
    const std::array<double, 3> deg{20.0, -35.0, 15.0};
    SimConfig config;
    config.initial_angles_rad = radians(deg);
    auto sim = make_rig(rig, config);
    EXPECT_FALSE(sim->imu().read().has_value()) << "no sample before the first period";
    ASSERT_TRUE(sim->advance(0.01));
    const auto s = sim->imu().read();
    ASSERT_TRUE(s.has_value());
    EXPECT_NEAR(s->t_s, 0.01, 1e-12);
    EXPECT_LT(max_abs_diff(matrix_of(s->q_world_imu),
                           chain_matrix(rig, radians(deg)) * matrix_of(rig.q_humerus_imu)),
              1e-12)
        << rig.name;
    // The same identity holds through core's own types.
    EXPECT_TRUE(s->q_world_imu.is_near(sim->model().q_thorax_humerus() * rig.q_humerus_imu, 1e-12));
  }
}

TEST(SimImu, MountingErrorIsComposedAfterTheNominalMounting) {
  const RigDescription rig = gimbal_rig();
  SimConfig config;
  config.initial_angles_rad = radians({60.0, -80.0, -30.0});
  config.imu.q_mount_error = axis_angle_deg(Eigen::Vector3d(0.0, 0.0, 1.0), 5.0);
  auto sim = make_rig(rig, config);
  ASSERT_TRUE(sim->advance(0.05));
  const auto s = sim->imu().read();
  ASSERT_TRUE(s.has_value());
  const Eigen::Matrix3d expected = chain_matrix(rig, radians({60.0, -80.0, -30.0})) *
                                   matrix_of(rig.q_humerus_imu) *
                                   rodrigues(Eigen::Vector3d::UnitZ(), deg_to_rad(5.0));
  EXPECT_LT(max_abs_diff(matrix_of(s->q_world_imu), expected), 1e-12);
}

TEST(SimImu, ReportsInItsWorldFrame) {
  const RigDescription rig = zxy_dynamixel_rig();
  SimConfig config;
  config.initial_angles_rad = radians({10.0, -20.0, 30.0});
  config.imu.q_world_thorax = axis_angle_deg(Eigen::Vector3d::UnitY(), 30.0);
  auto sim = make_rig(rig, config);
  ASSERT_TRUE(sim->advance(0.02));
  const auto s = sim->imu().read();
  ASSERT_TRUE(s.has_value());
  const Eigen::Matrix3d expected =
      ry_deg(30.0) * chain_matrix(rig, radians({10.0, -20.0, 30.0})) * matrix_of(rig.q_humerus_imu);
  EXPECT_LT(max_abs_diff(matrix_of(s->q_world_imu), expected), 1e-12);
}

// Rotation vectors (degrees) of the noise of n consecutive samples of a
// still rig.
std::vector<Eigen::Vector3d> noise_samples(double noise_deg, std::uint64_t seed, int n) {
  const RigDescription rig = gimbal_rig();
  SimConfig config;
  config.initial_angles_rad = radians({30.0, -60.0, 20.0});
  config.imu.noise_deg_rms = noise_deg;
  config.imu.seed = seed;
  auto sim = make_rig(rig, config);
  const Eigen::Matrix3d truth =
      chain_matrix(rig, radians({30.0, -60.0, 20.0})) * matrix_of(rig.q_humerus_imu);
  std::vector<Eigen::Vector3d> out;
  for (int i = 1; i <= n; ++i) {
    EXPECT_TRUE(sim->advance(0.01));
    const auto s = sim->imu().read();
    EXPECT_TRUE(s.has_value());
    if (!s) {
      break;
    }
    out.push_back(rotation_vector(truth.transpose() * matrix_of(s->q_world_imu)) *
                  (180.0 / std::numbers::pi));
  }
  return out;
}

TEST(SimImu, NoiseHasTheConfiguredRmsOnEachAxis) {
  const double sigma = 0.5;
  const int n = 20000;
  const auto v = noise_samples(sigma, 42, n);
  ASSERT_EQ(v.size(), static_cast<std::size_t>(n));
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_sq = Eigen::Vector3d::Zero();
  Eigen::Matrix3d cross = Eigen::Matrix3d::Zero();
  for (const auto& x : v) {
    sum += x;
    sum_sq += x.cwiseProduct(x);
    cross += x * x.transpose();
  }
  const double count = static_cast<double>(n);
  for (int a = 0; a < 3; ++a) {
    const double rms = std::sqrt(sum_sq[a] / count);
    // The rms of 20000 gaussian draws is within 1% (2 standard errors of
    // sigma / sqrt(2 n)) of sigma; 3% leaves a wide margin.
    EXPECT_NEAR(rms, sigma, 0.03 * sigma) << "axis " << a;
    EXPECT_LT(std::abs(sum[a] / count), 4.0 * sigma / std::sqrt(count)) << "axis " << a;
    for (int b = 0; b < a; ++b) {
      const double corr = cross(a, b) / count / (sigma * sigma);
      EXPECT_LT(std::abs(corr), 0.05) << "axes " << a << ", " << b << " are independent";
    }
  }
}

TEST(SimImu, NoiseIsDeterministicForItsSeed) {
  const auto a = noise_samples(0.3, 7, 50);
  const auto b = noise_samples(0.3, 7, 50);
  const auto c = noise_samples(0.3, 8, 50);
  ASSERT_EQ(a.size(), 50U);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(SimImu, LatencyReportsThePoseOfLatencySecondsAgo) {
  const RigDescription rig = gimbal_rig();
  SimConfig config;
  config.imu.latency_s = 0.05;
  auto sim = make_rig(rig, config);
  ASSERT_TRUE(sim->bus().activate(sim->bus().actual_units()));
  // Axial rotation at its rated 400 deg/s from t = 0 (towards +90 deg).
  ASSERT_TRUE(sim->bus().write_targets({1100.0, 2300.0, 2400.0}));
  sim->clock().sleep_until(0.0599);
  EXPECT_FALSE(sim->imu().read().has_value()) << "the first sample arrives at 0.01 + 0.05 s";
  struct Case {
    double now_s;
    double stamp_s;
    double axial_deg;  // 400 deg/s * (stamp - latency)
  };
  for (const Case& c : {Case{0.06, 0.06, 4.0}, Case{0.1234, 0.12, 28.0}, Case{0.2, 0.2, 60.0}}) {
    sim->clock().sleep_until(c.now_s);
    const auto s = sim->imu().read();
    ASSERT_TRUE(s.has_value()) << c.now_s;
    EXPECT_NEAR(s->t_s, c.stamp_s, 1e-12) << c.now_s;
    EXPECT_LT(
        max_abs_diff(matrix_of(s->q_world_imu), ry_deg(c.axial_deg) * matrix_of(rig.q_humerus_imu)),
        1e-9)
        << c.now_s;
  }
}

TEST(SimImu, SamplesArriveAtTheSampleRate) {
  SimConfig config;
  config.imu.sample_rate_hz = 50.0;
  auto sim = make_rig(gimbal_rig(), config);
  std::vector<double> stamps;
  for (int ms = 0; ms <= 1000; ++ms) {
    sim->clock().sleep_until(ms * 1e-3);
    const auto s = sim->imu().read();
    if (ms < 20) {
      EXPECT_FALSE(s.has_value()) << ms << " ms";
      continue;
    }
    ASSERT_TRUE(s.has_value()) << ms << " ms";
    EXPECT_LE(s->t_s, ms * 1e-3 + 1e-12) << "never a sample from the future";
    EXPECT_GT(s->t_s, ms * 1e-3 - 0.02) << "the newest sample";
    if (stamps.empty() || s->t_s != stamps.back()) {
      stamps.push_back(s->t_s);
    }
  }
  ASSERT_EQ(stamps.size(), 50U);
  for (std::size_t k = 0; k < stamps.size(); ++k) {
    EXPECT_NEAR(stamps[k], 0.02 * static_cast<double>(k + 1), 1e-12);
  }
}

TEST(SimImu, DriftTurnsTheReportedWorldAtTheConfiguredRate) {
  const RigDescription rig = gimbal_rig();
  SimConfig config;
  config.imu.drift_rate_deg_s = 2.0;
  config.imu.drift_axis_world = Eigen::Vector3d(0.0, 3.0, 0.0);  // any length
  auto sim = make_rig(rig, config);
  ASSERT_TRUE(sim->advance(10.0));
  const auto s = sim->imu().read();
  ASSERT_TRUE(s.has_value());
  EXPECT_LT(max_abs_diff(matrix_of(s->q_world_imu), ry_deg(20.0) * matrix_of(rig.q_humerus_imu)),
            1e-12);
}

// A noisy, lagging sensor on a moving rig, read either every millisecond or
// only at the end.
OrientationSample last_sample(bool read_often) {
  SimConfig config;
  config.imu = typical_imu_config(99);
  auto sim = make_rig(gimbal_rig(), config);
  EXPECT_TRUE(sim->bus().activate(sim->bus().actual_units()));
  EXPECT_TRUE(sim->bus().write_targets({1600.0, 1500.0, 2000.0}));
  for (int ms = 1; ms <= 500; ++ms) {
    sim->clock().sleep_until(ms * 1e-3);
    if (read_often) {
      (void)sim->imu().read();
    }
  }
  const auto s = sim->imu().read();
  EXPECT_TRUE(s.has_value());
  return s.value_or(OrientationSample{});
}

TEST(SimImu, WhatIsReadDoesNotDependOnWhenItIsRead) {
  const OrientationSample sparse = last_sample(false);
  const OrientationSample dense = last_sample(true);
  EXPECT_EQ(sparse.t_s, dense.t_s);
  EXPECT_EQ(sparse.q_world_imu.wxyz(), dense.q_world_imu.wxyz());
}

TEST(SimImu, FaultedSensorHasNoSampleUntilCleared) {
  auto sim = make_rig(gimbal_rig(), {});
  ASSERT_TRUE(sim->advance(0.1));
  ASSERT_TRUE(sim->imu().read().has_value());
  EXPECT_FALSE(sim->imu().inject_fault(DeviceFault::none));
  ASSERT_TRUE(sim->imu().inject_fault(DeviceFault::timeout));
  EXPECT_EQ(sim->imu().fault(), DeviceFault::timeout);
  EXPECT_FALSE(sim->imu().read().has_value());
  ASSERT_TRUE(sim->imu().clear_fault().ok());
  EXPECT_EQ(sim->imu().fault(), DeviceFault::none);
  EXPECT_TRUE(sim->imu().read().has_value());
}

TEST(SimImu, CarriesItsCalibrationStatus) {
  SimConfig config;
  auto full = make_rig(gimbal_rig(), config);
  ASSERT_TRUE(full->advance(0.01));
  EXPECT_EQ(full->imu().read()->calibration, std::optional<std::uint8_t>(3));
  config.imu.calibration = std::nullopt;
  auto none = make_rig(gimbal_rig(), config);
  ASSERT_TRUE(none->advance(0.01));
  EXPECT_FALSE(none->imu().read()->calibration.has_value());
}

TEST(SimImu, ThoraxSensorReportsTheWorldThoraxWhateverTheArmDoes) {
  SimConfig config;
  config.imu.q_world_thorax = axis_angle_deg(Eigen::Vector3d::UnitY(), 20.0);
  config.thorax_imu = SimImuConfig{};
  config.q_thorax_thorax_imu = axis_angle_deg(Eigen::Vector3d::UnitX(), 90.0);
  auto sim = make_rig(gimbal_rig(), config);
  ASSERT_NE(sim->thorax_imu(), nullptr);
  ASSERT_TRUE(sim->bus().activate(sim->bus().actual_units()));
  ASSERT_TRUE(sim->bus().write_targets({2000.0, 1000.0, 2400.0}));
  const Eigen::Matrix3d expected =
      ry_deg(20.0) * rodrigues(Eigen::Vector3d::UnitX(), deg_to_rad(90.0));
  for (int i = 1; i <= 30; ++i) {
    ASSERT_TRUE(sim->advance(0.01));
    const auto s = sim->thorax_imu()->read();
    ASSERT_TRUE(s.has_value());
    EXPECT_LT(max_abs_diff(matrix_of(s->q_world_imu), expected), 1e-12) << i;
  }
  EXPECT_EQ(make_rig(gimbal_rig(), {})->thorax_imu(), nullptr);
}

TEST(SimImu, RejectsABadConfigurationNamingTheField) {
  const auto error_of = [](const SimImuConfig& imu) {
    SimConfig config;
    config.imu = imu;
    auto r = SimRig::create(gimbal_rig(), config);
    EXPECT_FALSE(r.has_value());
    return r ? Error{ErrorCode::parse, ""} : r.error();
  };
  SimImuConfig c;
  c.sample_rate_hz = 0.0;
  EXPECT_EQ(error_of(c).code, ErrorCode::out_of_range);
  EXPECT_NE(error_of(c).message.find("sample_rate_hz"), std::string::npos);
  c = {};
  c.latency_s = -0.001;
  EXPECT_NE(error_of(c).message.find("latency_s"), std::string::npos);
  c = {};
  c.noise_deg_rms = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(error_of(c).message.find("noise_deg_rms"), std::string::npos);
  c = {};
  c.drift_axis_world = Eigen::Vector3d::Zero();
  EXPECT_EQ(error_of(c).code, ErrorCode::zero_length);
  c = {};
  c.calibration = 4;
  EXPECT_NE(error_of(c).message.find("calibration"), std::string::npos);
}

TEST(SimImu, NeedsABusHistoryThatCoversItsLatency) {
  SimClock clock;
  SimServoBusConfig bus_config = default_bus_config(gimbal_rig());
  bus_config.history_s = 0.02;
  auto bus = SimServoBus::create(gimbal_rig(), clock, bus_config);
  ASSERT_TRUE(bus.has_value());
  const ShoulderModel model(**bus);
  SimImuConfig imu;
  imu.latency_s = 0.015;  // + 0.01 s period > 0.02 s
  auto r = SimImu::on_humerus(model, clock, imu);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::out_of_range);
  EXPECT_NE(r.error().message.find("history_s"), std::string::npos) << r.error().message;
  imu.latency_s = 0.005;
  EXPECT_TRUE(SimImu::on_humerus(model, clock, imu).has_value());
}

}  // namespace
}  // namespace swingspin::sim
