// SimImu: a simulated orientation sensor behind the OrientationSensor seam
// (core/include/swingspin/core/seams.hpp), strapped on the simulated
// humerus (or, for a second sensor, on the sternum), reporting what a real
// fused sensor would: its orientation in a world frame, with a mounting
// error, noise, heading-like drift and latency, at its own sample rate.
//
// What sample n reports. The sensor measures at m_n = t_start + n / rate
// (n = 1, 2, ...; t_start is the clock's time when the sensor was made) and
// the sample reaches the host latency_s later, stamped with that arrival
// time t_s = m_n + latency_s on the rig's clock. It holds
//   q_world_imu = D(m_n) * q_world_thorax * q_thorax_body(m_n)
//                 * q_body_imu * q_mount_error * N_n
// with
//   q_thorax_body   the humerus orientation from the ShoulderModel at m_n
//                   (identity for the sensor on the thorax, which stands
//                   still),
//   q_body_imu      the nominal mounting: the rig's q_humerus_imu, or the
//                   q_thorax_imu given for the thorax sensor,
//   q_mount_error   a fixed extra rotation, the sensor as really strapped
//                   relative to its nominal mounting (q_imu_nominal_imu),
//   N_n             white noise: the rotation whose rotation vector has
//                   three independent gaussian components (sensor
//                   coordinates) of noise_deg_rms each, drawn from a
//                   std::mt19937_64 seeded with `seed`, three draws per
//                   sample in order x, y, z, one sample after another
//                   (samples never read still draw, so what is read does
//                   not depend on when it is read),
//   D(m)            drift: a rotation of the reported world through
//                   drift_rate_deg_s * (m - t_start) about drift_axis_world
//                   (world coordinates; default vertical, the heading
//                   drift a gyro bias leaves in a fused sensor).
// read() gives the newest sample that has arrived by the clock's now (the
// same sample until the next one arrives), nullopt before the first (at
// t_start + 1 / rate + latency_s) and while faulted.
//
// motion_at(m) is the true motion behind the samples (no noise, drift or
// mounting error beyond q_mount_error): the angular velocity of the
// sensor in its own coordinates, omega_imu = q_imu_body * omega_body with
// omega_body = log(Q(a)^-1 Q(b)) / (b - a), and the linear acceleration of
// its location p(t) = Q(t) p_humerus_imu_m (the rig's; the glenohumeral
// centre fixed at the thorax origin) in world coordinates, q_world_thorax
// (p(b) - 2 p(c) + p(a)) / h^2, where Q = q_thorax_humerus_at, h =
// kImuDifferenceStep_s and [a, b] = [c - h, c + h] is centred on m but
// moved back to end at the clock's now at the latest (the model cannot look
// ahead). The thorax sensor does not move: both zero. A simulated device
// that reports rates and accelerations with the orientation (the BNO055)
// reads it.
//
// Threading: single-threaded use, like the bus the model reads. Execution
// context: the factories are setup-time (they validate and allocate); every
// other member is noexcept, allocation-free and lock-free (real-time safe;
// read() takes time proportional to the samples since the last read).
// Lifetimes: the clock and the model must outlive the sensor.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <random>

#include <Eigen/Core>

#include "swingspin/core/result.hpp"
#include "swingspin/core/rotation.hpp"
#include "swingspin/core/seams.hpp"
#include "swingspin/sim/shoulder_model.hpp"

namespace swingspin::sim {

/// Half-width of motion_at()'s differences (s).
inline constexpr double kImuDifferenceStep_s = 1e-3;

/// The true motion of a sensor (motion_at()).
struct ImuMotion {
  Eigen::Vector3d omega_imu_rad_s = Eigen::Vector3d::Zero();  ///< sensor coordinates
  Eigen::Vector3d accel_world_m_s2 =
      Eigen::Vector3d::Zero();  ///< world coordinates, gravity excluded
};

/// The sensor's parameters. The defaults are an ideal sensor at 100 Hz.
struct SimImuConfig {
  double sample_rate_hz = 100.0;  ///< (0, 10000]
  double latency_s = 0.0;         ///< [0, 1]
  double noise_deg_rms = 0.0;     ///< per axis, [0, 45]
  /// q_imu_nominal_imu: the sensor as strapped, relative to its nominal
  /// mounting.
  Rotation q_mount_error = Rotation::identity();
  double drift_rate_deg_s = 0.0;
  Eigen::Vector3d drift_axis_world = Eigen::Vector3d::UnitY();  ///< any non-zero length
  /// The world the sensor reports in, relative to the (still) thorax.
  Rotation q_world_thorax = Rotation::identity();
  std::uint64_t seed = 1;
  /// The calibration status the samples carry (0..3), or none.
  std::optional<std::uint8_t> calibration = 3;
};

/// Figures of a typical fused 9-axis sensor on a strap, assumed for
/// demonstrations (not from a datasheet): 0.3 deg rms noise, 10 ms latency,
/// 0.01 deg/s heading drift, and a 3 deg mounting error about an oblique
/// axis; 100 Hz, the given seed.
SimImuConfig typical_imu_config(std::uint64_t seed = 1) noexcept;

class SimImu final : public OrientationSensor {
 public:
  /// A sensor on the humerus of `model`, at the rig's q_humerus_imu.
  /// Errors (out_of_range, non_finite, zero_length) name the field; also
  /// out_of_range when the model's bus keeps less history than the
  /// sensor's latency plus one sample period needs.
  static Result<std::unique_ptr<SimImu>> on_humerus(const ShoulderModel& model, const Clock& clock,
                                                    const SimImuConfig& config);
  /// A sensor on the sternum (the thorax stands still), mounted at
  /// q_thorax_imu: it reports q_world_thorax (with its own errors).
  static Result<std::unique_ptr<SimImu>> on_thorax(const Clock& clock, const Rotation& q_thorax_imu,
                                                   const SimImuConfig& config);

  /// The newest sample (see above).
  [[nodiscard]] std::optional<OrientationSample> read() noexcept override;
  [[nodiscard]] DeviceFault fault() const noexcept override { return fault_; }

  /// Latches a fault: read() gives nullopt until clear_fault() (or
  /// reconnect(), the same for a simulated sensor). False (no effect) for
  /// DeviceFault::none.
  bool inject_fault(DeviceFault fault) noexcept;

  // --- the seam's lifecycle face ------------------------------------------
  /// Inactive while no fault is injected, else Fault.
  [[nodiscard]] DeviceState state() const noexcept override {
    return fault_ == DeviceFault::none ? DeviceState::inactive : DeviceState::fault;
  }
  /// Clears an injected fault (link_lost too: the simulated link is always
  /// there); always ok.
  Status clear_fault() noexcept override {
    fault_ = DeviceFault::none;
    return {};
  }
  /// As clear_fault().
  Status reconnect() noexcept override { return clear_fault(); }
  /// "simulated orientation sensor", its state and fault, and the samples
  /// made so far.
  [[nodiscard]] DeviceStatus status() const override;

  /// The true motion at measurement time t_s (see above). t_s must lie
  /// within the servo bus's history (the model clamps times outside it).
  [[nodiscard]] ImuMotion motion_at(double t_s) const noexcept;
  /// When the sample that arrives at t_s was measured (t_s - latency_s).
  [[nodiscard]] double measured_s(double arrival_t_s) const noexcept {
    return arrival_t_s - config_.latency_s;
  }

  [[nodiscard]] double period_s() const noexcept { return period_s_; }
  [[nodiscard]] const SimImuConfig& config() const noexcept { return config_; }

 private:
  SimImu(const ShoulderModel* model, const Clock& clock, const Rotation& q_body_imu,
         const SimImuConfig& config) noexcept;
  static Status check(const SimImuConfig& config);
  [[nodiscard]] Rotation draw_noise() noexcept;
  [[nodiscard]] OrientationSample make_sample(std::int64_t index,
                                              const Rotation& noise) const noexcept;

  const ShoulderModel* model_;  ///< null for the thorax sensor
  const Clock& clock_;
  Rotation q_body_imu_;           ///< nominal mounting composed with the mounting error
  Eigen::Vector3d p_body_imu_m_;  ///< the sensor's location (humerus coordinates)
  SimImuConfig config_;
  Eigen::Vector3d drift_axis_world_;
  double t_start_s_;
  double period_s_;
  double noise_rad_rms_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::int64_t last_index_ = 0;  ///< the newest sample made; 0: none yet
  OrientationSample last_sample_;
  DeviceFault fault_ = DeviceFault::none;
};

}  // namespace swingspin::sim
