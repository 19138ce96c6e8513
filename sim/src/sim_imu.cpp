#include "swingspin/sim/sim_imu.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "rotation_vector.hpp"
#include "swingspin/core/angles.hpp"

namespace swingspin::sim {
namespace {

// Clock times within this fraction of a period of a sample's arrival count
// as at it (rounding of accumulated simulated time).
constexpr double kSampleSnap = 1e-6;

Error imu_error(ErrorCode code, const std::string& what) {
  return Error{code, "simulated IMU: " + what};
}

}  // namespace

SimImuConfig typical_imu_config(std::uint64_t seed) noexcept {
  SimImuConfig c;
  c.noise_deg_rms = 0.3;
  c.latency_s = 0.010;
  c.drift_rate_deg_s = 0.01;
  c.q_mount_error =
      Rotation::from_unit_axis_angle(Eigen::Vector3d(1.0, 2.0, 2.0) / 3.0, deg_to_rad(3.0));
  c.seed = seed;
  return c;
}

Status SimImu::check(const SimImuConfig& config) {
  if (!std::isfinite(config.sample_rate_hz) || !(config.sample_rate_hz > 0.0) ||
      config.sample_rate_hz > 10000.0) {
    return imu_error(ErrorCode::out_of_range, "sample_rate_hz must lie in (0, 10000], got " +
                                                  std::to_string(config.sample_rate_hz));
  }
  if (!std::isfinite(config.latency_s) || config.latency_s < 0.0 || config.latency_s > 1.0) {
    return imu_error(ErrorCode::out_of_range,
                     "latency_s must lie in [0, 1] s, got " + std::to_string(config.latency_s));
  }
  if (!std::isfinite(config.noise_deg_rms) || config.noise_deg_rms < 0.0 ||
      config.noise_deg_rms > 45.0) {
    return imu_error(ErrorCode::out_of_range, "noise_deg_rms must lie in [0, 45] deg, got " +
                                                  std::to_string(config.noise_deg_rms));
  }
  if (!std::isfinite(config.drift_rate_deg_s)) {
    return imu_error(ErrorCode::non_finite, "drift_rate_deg_s is not finite");
  }
  if (!config.drift_axis_world.allFinite()) {
    return imu_error(ErrorCode::non_finite, "drift_axis_world is not finite");
  }
  if (config.drift_axis_world.norm() == 0.0) {
    return imu_error(ErrorCode::zero_length, "drift_axis_world is the zero vector");
  }
  if (config.calibration && *config.calibration > 3) {
    return imu_error(ErrorCode::out_of_range,
                     "calibration must lie in 0..3, got " + std::to_string(*config.calibration));
  }
  return {};
}

Result<std::unique_ptr<SimImu>> SimImu::on_humerus(const ShoulderModel& model, const Clock& clock,
                                                   const SimImuConfig& config) {
  if (Status ok = check(config); !ok) {
    return ok.error();
  }
  const double needed_s = config.latency_s + 1.0 / config.sample_rate_hz;
  if (model.bus().history_s() < needed_s) {
    return imu_error(ErrorCode::out_of_range,
                     "the servo bus keeps " + std::to_string(model.bus().history_s()) +
                         " s of history; latency plus one sample period needs " +
                         std::to_string(needed_s) + " s (raise SimServoBusConfig::history_s)");
  }
  // The constructor is private: make_unique cannot reach it.
  return std::unique_ptr<SimImu>(new SimImu(&model, clock, model.rig().q_humerus_imu, config));
}

Result<std::unique_ptr<SimImu>> SimImu::on_thorax(const Clock& clock, const Rotation& q_thorax_imu,
                                                  const SimImuConfig& config) {
  if (Status ok = check(config); !ok) {
    return ok.error();
  }
  return std::unique_ptr<SimImu>(new SimImu(nullptr, clock, q_thorax_imu, config));
}

SimImu::SimImu(const ShoulderModel* model, const Clock& clock, const Rotation& q_body_imu,
               const SimImuConfig& config) noexcept
    : model_(model),
      clock_(clock),
      q_body_imu_(q_body_imu * config.q_mount_error),
      p_body_imu_m_(model != nullptr ? model->rig().p_humerus_imu_m : Eigen::Vector3d::Zero()),
      config_(config),
      drift_axis_world_(config.drift_axis_world.normalized()),
      t_start_s_(clock.now_s()),
      period_s_(1.0 / config.sample_rate_hz),
      noise_rad_rms_(deg_to_rad(config.noise_deg_rms)),
      rng_(config.seed) {}

Rotation SimImu::draw_noise() noexcept {
  const double x = normal_(rng_);
  const double y = normal_(rng_);
  const double z = normal_(rng_);
  const Eigen::Vector3d v = noise_rad_rms_ * Eigen::Vector3d(x, y, z);
  const double angle = v.norm();
  if (angle == 0.0) {
    return Rotation::identity();
  }
  return Rotation::from_unit_axis_angle(v / angle, angle);
}

OrientationSample SimImu::make_sample(std::int64_t index, const Rotation& noise) const noexcept {
  const double measured_s = t_start_s_ + static_cast<double>(index) * period_s_;
  const Rotation q_thorax_body =
      model_ != nullptr ? model_->q_thorax_humerus_at(measured_s) : Rotation::identity();
  const Rotation drift = Rotation::from_unit_axis_angle(
      drift_axis_world_, deg_to_rad(config_.drift_rate_deg_s) * (measured_s - t_start_s_));
  OrientationSample s;
  s.t_s = measured_s + config_.latency_s;
  s.q_world_imu = drift * config_.q_world_thorax * q_thorax_body * q_body_imu_ * noise;
  s.calibration = config_.calibration;
  return s;
}

std::optional<OrientationSample> SimImu::read() noexcept {
  if (fault_ != DeviceFault::none) {
    return std::nullopt;
  }
  const double r = (clock_.now_s() - config_.latency_s - t_start_s_) / period_s_;
  if (!(r + kSampleSnap >= 1.0)) {
    return std::nullopt;
  }
  const auto newest = static_cast<std::int64_t>(std::floor(r + kSampleSnap));
  if (newest > last_index_) {
    Rotation noise = Rotation::identity();
    if (noise_rad_rms_ > 0.0) {
      for (std::int64_t k = last_index_ + 1; k <= newest; ++k) {
        noise = draw_noise();
      }
    }
    last_sample_ = make_sample(newest, noise);
    last_index_ = newest;
  }
  return last_sample_;
}

ImuMotion SimImu::motion_at(double t_s) const noexcept {
  ImuMotion m;
  if (model_ == nullptr) {
    return m;  // the thorax stands still
  }
  constexpr double h = kImuDifferenceStep_s;
  const double c = std::min(t_s, clock_.now_s() - h);
  const Rotation before = model_->q_thorax_humerus_at(c - h);
  const Rotation centre = model_->q_thorax_humerus_at(c);
  const Rotation after = model_->q_thorax_humerus_at(c + h);
  const Eigen::Vector3d omega_body = detail::rotation_vector(before.inverse() * after) / (2.0 * h);
  m.omega_imu_rad_s = q_body_imu_.inverse() * omega_body;
  const Eigen::Vector3d second_difference =
      after * p_body_imu_m_ - 2.0 * (centre * p_body_imu_m_) + before * p_body_imu_m_;
  m.accel_world_m_s2 = config_.q_world_thorax * (second_difference / (h * h));
  return m;
}

bool SimImu::inject_fault(DeviceFault fault) noexcept {
  if (fault == DeviceFault::none) {
    return false;
  }
  fault_ = fault;
  return true;
}

DeviceStatus SimImu::status() const {
  DeviceStatus st;
  st.name = "simulated orientation sensor";
  st.state = state();
  st.fault = fault_;
  st.counters.samples = static_cast<std::uint64_t>(std::max<std::int64_t>(last_index_, 0));
  if (fault_ != DeviceFault::none) {
    st.last_error = "fault injected: " + std::string(to_string(fault_));
  }
  return st;
}

}  // namespace swingspin::sim
