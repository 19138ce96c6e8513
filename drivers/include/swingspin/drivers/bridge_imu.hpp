// The firmware bridge's MPU-6050 stream on the host: BridgeImuStream turns
// the firmware's ImuSample frames (firmware_bridge/PROTOCOL.md, ImuSample;
// register map RM-MPU-6000A-00 rev 4.2, sections 4.17-4.19) into raw
// samples in SI units on the host's clock and queues them; BridgeImu is
// the reader's face of it on a BridgeBus (bridge.hpp), for core's AHRS.
//
// Units: accel m/s^2 as specific force, gyro rad/s, both in the chip's
// axes (no magnetometer), with the scales the firmware's Hello announces
// (the protocol's defaults when it announces none).
//
// Timestamps: the MCU's microsecond clock of the burst, unwrapped, mapped
// onto the host's clock by an offset anchored at the first sample's arrival
// and slewed (by at most 0.1% of the time passed) towards the smallest
// (arrival - MCU time) seen, which itself leaks upwards by 100 ppm so a
// slow MCU crystal cannot make it stale. So t_s only increases, its
// spacing is the MCU's within 0.1%, and it converges on the measurement
// time plus the least transport latency. An offset 0.5 s off re-anchors
// (a firmware restart).
//
// Every sample is queued (up to kCapacity, the oldest dropped and counted
// beyond that).
//
// Threading and context: the bus's thread; noexcept and allocation-free
// (the queue lives in the object).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "bridge_protocol.h"
#include "swingspin/core/ahrs.hpp"
#include "swingspin/drivers/bridge_link.hpp"

namespace swingspin::drivers {

class BridgeImuStream {
 public:
  static constexpr std::size_t kCapacity = 512;

  /// A sample that arrived at host time `now_s`; `hello` gives the scales.
  /// Counts in `counters` (imu_samples, imu_samples_lost,
  /// imu_queue_overflows).
  void push(const bridge::ImuSample& sample, double now_s, const bridge::Hello& hello,
            BridgeCounters& counters) noexcept;
  /// The firmware restarted: its sample index and clock start again.
  void restart() noexcept {
    have_index_ = false;
    have_time_ = false;
  }
  /// The oldest sample not yet taken.
  [[nodiscard]] std::optional<RawImuSample> pop_oldest() noexcept;
  /// The newest sample; the older ones are dropped.
  [[nodiscard]] std::optional<RawImuSample> take_newest() noexcept;
  [[nodiscard]] std::size_t size() const noexcept { return count_; }

 private:
  std::array<RawImuSample, kCapacity> queue_{};
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  bool have_index_ = false;
  std::uint16_t last_index_ = 0;
  bool have_time_ = false;
  std::uint32_t last_us_ = 0;
  std::uint64_t mcu_us_ = 0;      ///< unwrapped MCU time of the newest sample
  double offset_s_ = 0.0;         ///< host time - MCU time, applied
  double offset_target_s_ = 0.0;  ///< the least (arrival - MCU time) seen, leaking
  double offset_at_s_ = 0.0;
};

class BridgeBus;

/// The bridge's MPU-6050 stream: raw samples for core's AHRS, from the
/// firmware at its configured rate (BridgeOptions::firmware.imu_period_ms).
/// Reading takes whatever input has arrived first (BridgeBus::poll()).
class BridgeImu {
 public:
  explicit BridgeImu(BridgeBus& bus) noexcept : bus_(bus) {}
  /// The oldest sample not yet taken; nullopt when none is waiting or the
  /// link is lost.
  [[nodiscard]] std::optional<RawImuSample> next() noexcept;
  /// The newest sample, dropping older ones; nullopt when none is waiting.
  [[nodiscard]] std::optional<RawImuSample> read() noexcept;
  /// The firmware's IMU state (bridge::imu_state) from its last Status;
  /// nullopt before one.
  [[nodiscard]] std::optional<std::uint8_t> state() const noexcept;
  /// Samples waiting.
  [[nodiscard]] std::size_t available() const noexcept;

 private:
  BridgeBus& bus_;
};

}  // namespace swingspin::drivers
