#include "swingspin/sim/sim_raw_imu.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "rotation_vector.hpp"
#include "swingspin/core/angles.hpp"

namespace swingspin::sim {
namespace {

// Clock times within this fraction of a period of a sample's arrival count
// as at it (rounding of accumulated simulated time), as SimImu does.
constexpr double kSampleSnap = 1e-6;

Error raw_imu_error(ErrorCode code, const std::string& what) {
  return Error{code, "simulated raw IMU: " + what};
}

Status check_range(const char* field, double value, double lo, double hi, const char* unit) {
  if (!std::isfinite(value)) {
    return raw_imu_error(ErrorCode::non_finite, std::string(field) + " is not finite");
  }
  if (value < lo || value > hi) {
    return raw_imu_error(ErrorCode::out_of_range,
                         std::string(field) + " must lie in [" + std::to_string(lo) + ", " +
                             std::to_string(hi) + "] " + unit + ", got " + std::to_string(value));
  }
  return {};
}

Status check_finite(const char* field, const Eigen::Vector3d& v) {
  if (!v.allFinite()) {
    return raw_imu_error(ErrorCode::non_finite, std::string(field) + " is not finite");
  }
  return {};
}

}  // namespace

SimRawImuConfig typical_raw_imu_config(std::uint64_t seed) noexcept {
  SimRawImuConfig c;
  c.gyro_noise_deg_s_rms = 0.07;
  c.gyro_bias_deg_s = Eigen::Vector3d(0.4, -0.3, 0.5);
  c.gyro_bias_walk_deg_s_sqrt_s = 0.002;
  c.accel_noise_mps2_rms = 0.05;
  c.mag_noise_uT_rms = 0.4;
  c.q_mount_error =
      Rotation::from_unit_axis_angle(Eigen::Vector3d(1.0, 2.0, 2.0) / 3.0, deg_to_rad(3.0));
  c.seed = seed;
  return c;
}

Status SimRawImu::check(const SimRawImuConfig& c) {
  // The first failing check is the one reported.
  const std::array checks = {
      check_range("sample_rate_hz", c.sample_rate_hz, 1e-9, 10000.0, "Hz"),
      check_range("latency_s", c.latency_s, kRawImuDifferenceStep_s, 1.0, "s"),
      check_range("gyro_noise_deg_s_rms", c.gyro_noise_deg_s_rms, 0.0, 100.0, "deg/s"),
      check_finite("gyro_bias_deg_s", c.gyro_bias_deg_s),
      check_range("gyro_bias_walk_deg_s_sqrt_s", c.gyro_bias_walk_deg_s_sqrt_s, 0.0, 10.0,
                  "deg/s/sqrt(s)"),
      check_range("accel_noise_mps2_rms", c.accel_noise_mps2_rms, 0.0, 50.0, "m/s^2"),
      check_finite("accel_bias_mps2", c.accel_bias_mps2),
      check_range("mag_field_uT", c.mag_field_uT, 1e-9, 1000.0, "uT"),
      check_range("mag_inclination_deg", c.mag_inclination_deg, -90.0, 90.0, "deg"),
      check_range("mag_noise_uT_rms", c.mag_noise_uT_rms, 0.0, 100.0, "uT"),
  };
  for (const Status& s : checks) {
    if (!s) {
      return s;
    }
  }
  if (c.mag_disturbance) {
    const MagneticDisturbance& d = *c.mag_disturbance;
    if (!std::isfinite(d.start_s) || !std::isfinite(d.end_s) || !d.field_world_uT.allFinite()) {
      return raw_imu_error(ErrorCode::non_finite, "mag_disturbance is not finite");
    }
    if (d.end_s < d.start_s) {
      return raw_imu_error(ErrorCode::out_of_range,
                           "mag_disturbance ends (" + std::to_string(d.end_s) +
                               " s) before it starts (" + std::to_string(d.start_s) + " s)");
    }
  }
  if (c.p_humerus_imu_m) {
    if (Status s = check_finite("p_humerus_imu_m", *c.p_humerus_imu_m); !s) {
      return s;
    }
  }
  return {};
}

Result<std::unique_ptr<SimRawImu>> SimRawImu::on_humerus(const ShoulderModel& model,
                                                         const Clock& clock,
                                                         const SimRawImuConfig& config) {
  if (Status ok = check(config); !ok) {
    return ok.error();
  }
  const double needed_s = config.latency_s + 1.0 / config.sample_rate_hz + kRawImuDifferenceStep_s;
  if (model.bus().history_s() < needed_s) {
    return raw_imu_error(
        ErrorCode::out_of_range,
        "the servo bus keeps " + std::to_string(model.bus().history_s()) +
            " s of history; latency plus one sample period plus the difference step needs " +
            std::to_string(needed_s) + " s (raise SimServoBusConfig::history_s)");
  }
  const Eigen::Vector3d p = config.p_humerus_imu_m.value_or(model.rig().p_humerus_imu_m);
  // The constructor is private: make_unique cannot reach it.
  return std::unique_ptr<SimRawImu>(
      new SimRawImu(&model, clock, model.rig().q_humerus_imu, p, config));
}

Result<std::unique_ptr<SimRawImu>> SimRawImu::on_thorax(const Clock& clock,
                                                        const Rotation& q_thorax_imu,
                                                        const SimRawImuConfig& config) {
  if (Status ok = check(config); !ok) {
    return ok.error();
  }
  return std::unique_ptr<SimRawImu>(
      new SimRawImu(nullptr, clock, q_thorax_imu, Eigen::Vector3d::Zero(), config));
}

SimRawImu::SimRawImu(const ShoulderModel* model, const Clock& clock, const Rotation& q_body_imu,
                     const Eigen::Vector3d& p_body_imu_m, const SimRawImuConfig& config) noexcept
    : model_(model),
      clock_(clock),
      q_body_imu_(q_body_imu * config.q_mount_error),
      p_body_imu_m_(p_body_imu_m),
      config_(config),
      t_start_s_(clock.now_s()),
      period_s_(1.0 / config.sample_rate_hz),
      rng_(config.seed),
      bias_rad_s_(deg_to_rad(1.0) * config.gyro_bias_deg_s) {
  const double inclination_rad = deg_to_rad(config.mag_inclination_deg);
  mag_world_uT_ = config.mag_field_uT *
                  Eigen::Vector3d(std::cos(inclination_rad), -std::sin(inclination_rad), 0.0);
}

double SimRawImu::measured_s(std::int64_t index) const noexcept {
  return t_start_s_ + static_cast<double>(index) * period_s_;
}

std::int64_t SimRawImu::newest_readable() const noexcept {
  const double r = (clock_.now_s() - config_.latency_s - t_start_s_) / period_s_;
  if (!(r + kSampleSnap >= 1.0)) {
    return 0;
  }
  return static_cast<std::int64_t>(std::floor(r + kSampleSnap));
}

Rotation SimRawImu::q_world_imu_at(double t_s) const noexcept {
  const Rotation q_thorax_body =
      model_ != nullptr ? model_->q_thorax_humerus_at(t_s) : Rotation::identity();
  return config_.q_world_thorax * q_thorax_body * q_body_imu_;
}

RawImuSample SimRawImu::sample_at(double t_s) const noexcept {
  const Eigen::Vector3d g_world(0.0, -kStandardGravity_mps2, 0.0);
  RawImuSample s;
  s.t_s = t_s;
  const Rotation q_world_imu = q_world_imu_at(t_s);
  Eigen::Vector3d a_world = Eigen::Vector3d::Zero();
  if (model_ != nullptr) {
    constexpr double h = kRawImuDifferenceStep_s;
    const Rotation before = model_->q_thorax_humerus_at(t_s - h);
    const Rotation now = model_->q_thorax_humerus_at(t_s);
    const Rotation after = model_->q_thorax_humerus_at(t_s + h);
    const Eigen::Vector3d w_body = detail::rotation_vector(before.inverse() * after) / (2.0 * h);
    s.gyro_rad_s = q_body_imu_.inverse() * w_body;
    const Eigen::Vector3d second_difference =
        after * p_body_imu_m_ - 2.0 * (now * p_body_imu_m_) + before * p_body_imu_m_;
    a_world = config_.q_world_thorax * (second_difference / (h * h));
  }
  s.accel_mps2 = q_world_imu.inverse() * (a_world - g_world);
  if (config_.has_magnetometer) {
    s.mag_uT = q_world_imu.inverse() * mag_world_uT_;
  }
  return s;
}

std::optional<RawImuSample> SimRawImu::generate(std::int64_t index, bool make) noexcept {
  // Draw order is part of the contract (header): gyro, accel, mag, walk.
  Eigen::Vector3d gyro_noise;
  Eigen::Vector3d accel_noise;
  Eigen::Vector3d mag_noise = Eigen::Vector3d::Zero();
  for (int i = 0; i < 3; ++i) {
    gyro_noise[i] = normal_(rng_);
  }
  for (int i = 0; i < 3; ++i) {
    accel_noise[i] = normal_(rng_);
  }
  if (config_.has_magnetometer) {
    for (int i = 0; i < 3; ++i) {
      mag_noise[i] = normal_(rng_);
    }
  }
  Eigen::Vector3d walk;
  for (int i = 0; i < 3; ++i) {
    walk[i] = normal_(rng_);
  }
  const Eigen::Vector3d bias_now = bias_rad_s_;
  bias_rad_s_ += deg_to_rad(config_.gyro_bias_walk_deg_s_sqrt_s) * std::sqrt(period_s_) * walk;
  generated_ = index;
  if (!make) {
    return std::nullopt;
  }
  const double m = measured_s(index);
  RawImuSample s = sample_at(m);
  s.gyro_rad_s += bias_now + deg_to_rad(config_.gyro_noise_deg_s_rms) * gyro_noise;
  s.accel_mps2 += config_.accel_bias_mps2 + config_.accel_noise_mps2_rms * accel_noise;
  if (s.mag_uT) {
    if (config_.mag_disturbance && m >= config_.mag_disturbance->start_s &&
        m < config_.mag_disturbance->end_s) {
      *s.mag_uT += q_world_imu_at(m).inverse() * config_.mag_disturbance->field_world_uT;
    }
    *s.mag_uT += config_.mag_noise_uT_rms * mag_noise;
  }
  return s;
}

std::optional<RawImuSample> SimRawImu::read() noexcept {
  if (fault_ != DeviceFault::none) {
    return std::nullopt;
  }
  const std::int64_t newest = newest_readable();
  if (newest == 0) {
    return std::nullopt;
  }
  if (newest > generated_) {
    for (std::int64_t k = generated_ + 1; k < newest; ++k) {
      (void)generate(k, false);
    }
    last_ = generate(newest, true);
    delivered_ = newest;
  }
  return last_;
}

std::optional<RawImuSample> SimRawImu::next() noexcept {
  if (fault_ != DeviceFault::none) {
    return std::nullopt;
  }
  const std::int64_t newest = newest_readable();
  // The oldest measurement time the model can still differentiate.
  const double oldest_s = model_ != nullptr
                              ? clock_.now_s() - model_->bus().history_s() + kRawImuDifferenceStep_s
                              : -std::numeric_limits<double>::infinity();
  while (delivered_ < newest) {
    const std::int64_t k = delivered_ + 1;
    const bool reconstructable = measured_s(k) >= oldest_s;
    std::optional<RawImuSample> s = generate(k, reconstructable);
    delivered_ = k;
    if (s) {
      last_ = s;
      return s;
    }
    ++dropped_;
  }
  return std::nullopt;
}

bool SimRawImu::inject_fault(DeviceFault fault) noexcept {
  if (fault == DeviceFault::none) {
    return false;
  }
  fault_ = fault;
  return true;
}

}  // namespace swingspin::sim
