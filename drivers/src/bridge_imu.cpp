// BridgeImuStream and BridgeImu (bridge_imu.hpp): the firmware's MPU-6050
// samples in SI units on the host clock.
#include "swingspin/drivers/bridge_imu.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "swingspin/drivers/bridge.hpp"

namespace swingspin::drivers {
namespace {

namespace bp = swingspin::bridge;

/// The IMU time offset may grow by this fraction of elapsed time (a slow
/// MCU crystal is within 50 ppm).
constexpr double kOffsetLeak = 1e-4;
/// The applied IMU time offset moves by at most this fraction of elapsed
/// time towards its target.
constexpr double kOffsetSlew = 1e-3;
/// An offset this far from the applied one re-anchors it at once (the
/// firmware restarted, or the stream paused).
constexpr double kOffsetReanchorS = 0.5;

}  // namespace

void BridgeImuStream::push(const bp::ImuSample& s, double now, const bp::Hello& hello,
                           BridgeCounters& counters) noexcept {
  ++counters.imu_samples;
  if (have_index_) {
    const auto gap = static_cast<std::uint16_t>(s.index - last_index_ - 1U);
    counters.imu_samples_lost += gap;
  }
  have_index_ = true;
  last_index_ = s.index;
  std::uint32_t mcu_step_us = 0;
  if (have_time_) {
    mcu_step_us = static_cast<std::uint32_t>(s.t_us - last_us_);
    mcu_us_ += mcu_step_us;
  } else {
    mcu_us_ = s.t_us;
  }
  // MCU time -> host time (see the top of bridge_imu.hpp): the target
  // offset is the least (arrival - MCU time) seen, leaking upwards by
  // kOffsetLeak; the applied offset slews towards it by at most kOffsetSlew
  // of the MCU time passed, so sample spacing stays the MCU's within 0.1%.
  const double mcu_s = static_cast<double>(mcu_us_) * 1e-6;
  const double candidate = now - mcu_s;
  if (!have_time_ || std::abs(candidate - offset_s_) > kOffsetReanchorS) {
    offset_target_s_ = candidate;  // first sample, or a restart or long gap
    offset_s_ = candidate;
  } else {
    const double dt = std::max(0.0, now - offset_at_s_);
    offset_target_s_ = std::min(offset_target_s_ + kOffsetLeak * dt, candidate);
    const double step = kOffsetSlew * static_cast<double>(mcu_step_us) * 1e-6;
    offset_s_ += std::clamp(offset_target_s_ - offset_s_, -step, step);
  }
  offset_at_s_ = now;
  have_time_ = true;
  last_us_ = s.t_us;

  const double per_g = hello.accel_lsb_per_g != 0 ? hello.accel_lsb_per_g : bp::kAccelLsbPerG;
  const double per_dps =
      (hello.gyro_lsb_per_dps_x10 != 0 ? hello.gyro_lsb_per_dps_x10 : bp::kGyroLsbPerDpsX10) / 10.0;
  constexpr double kG0 = 9.80665;
  constexpr double kRadPerDeg = std::numbers::pi / 180.0;
  RawImuSample out;
  out.t_s = mcu_s + offset_s_;
  for (int i = 0; i < 3; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    out.accel_mps2[i] = static_cast<double>(s.accel[iu]) / per_g * kG0;
    out.gyro_rad_s[i] = static_cast<double>(s.gyro[iu]) / per_dps * kRadPerDeg;
  }
  if (count_ == kCapacity) {
    head_ = (head_ + 1) % kCapacity;  // drop the oldest
    --count_;
    ++counters.imu_queue_overflows;
  }
  queue_[(head_ + count_) % kCapacity] = out;
  ++count_;
}

std::optional<RawImuSample> BridgeImuStream::pop_oldest() noexcept {
  if (count_ == 0) {
    return std::nullopt;
  }
  const RawImuSample s = queue_[head_];
  head_ = (head_ + 1) % kCapacity;
  --count_;
  return s;
}

std::optional<RawImuSample> BridgeImuStream::take_newest() noexcept {
  if (count_ == 0) {
    return std::nullopt;
  }
  const RawImuSample s = queue_[(head_ + count_ - 1) % kCapacity];
  count_ = 0;
  return s;
}

std::optional<RawImuSample> BridgeImu::next() noexcept {
  static_cast<void>(bus_.poll());
  return bus_.imu_stream_.pop_oldest();
}

std::optional<RawImuSample> BridgeImu::read() noexcept {
  static_cast<void>(bus_.poll());
  return bus_.imu_stream_.take_newest();
}

std::optional<std::uint8_t> BridgeImu::state() const noexcept {
  if (!bus_.status_) {
    return std::nullopt;
  }
  return bus_.status_->imu_state;
}

std::size_t BridgeImu::available() const noexcept {
  return bus_.imu_stream_.size();
}

}  // namespace swingspin::drivers
