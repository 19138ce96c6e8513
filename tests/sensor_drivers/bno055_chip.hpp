// The simulated BNO055 driven directly on a simulated clock, for the
// device tests: a capturing sink, requests at the line rate, mode changes
// with their datasheet waits, and the QUA reply of a rotation quantised by
// hand (datasheet BST-BNO055-DS000: 4.7, Table 3-6, 3.6.5.5).
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <memory>
#include <span>
#include <vector>

#include <Eigen/Geometry>

#include "bno055_earth.hpp"
#include "swingspin/core/rotation.hpp"
#include "swingspin/sim/sim_clock.hpp"
#include "swingspin/sim/sim_imu.hpp"
#include "swingspin/sim/wire/bno055_device.hpp"

namespace swingspin::sim::wire::bno055_chip {

using Bytes = std::vector<std::uint8_t>;
inline constexpr double kByte_s = 10.0 / 115200.0;  // 8N1

class Sink final : public ReplySink {
 public:
  void send(std::span<const std::uint8_t> bytes, double delay_s) override {
    out.insert(out.end(), bytes.begin(), bytes.end());
    delays.push_back(delay_s);
  }
  Bytes take() {
    Bytes b;
    b.swap(out);
    return b;
  }
  Bytes out;
  std::vector<double> delays;
};

inline Bno055DeviceConfig exact_config() {
  Bno055DeviceConfig c;
  c.rest_jitter_deg_rms = 0.0;  // bit-exact outputs
  return c;
}

struct Chip {
  explicit Chip(const Rotation& q_thorax_imu = Rotation::identity(),
                const Bno055DeviceConfig& config = exact_config(),
                const SimImuConfig& imu_config = {}) {
    auto i = SimImu::on_thorax(clock, q_thorax_imu, imu_config);
    EXPECT_TRUE(i.has_value());
    imu = std::move(i).value();
    dev = std::make_unique<Bno055Device>(*imu, config);
  }
  SimClock clock;
  std::unique_ptr<SimImu> imu;
  std::unique_ptr<Bno055Device> dev;
  Sink sink;

  /// Ticks every millisecond up to t_s, the clock moving with the device.
  void run_to(double t_s) {
    while (clock.now_s() < t_s - 1e-12) {
      clock.sleep_until(std::min(t_s, clock.now_s() + 0.001));
      dev->tick(clock.now_s(), sink);
    }
  }
  /// Sends bytes at the line rate and returns what came back.
  Bytes request(const Bytes& bytes) {
    for (const std::uint8_t b : bytes) {
      clock.sleep_until(clock.now_s() + kByte_s);
      dev->receive(b, clock.now_s(), sink);
    }
    return sink.take();
  }
  Bytes read(std::uint8_t reg, std::uint8_t len) { return request({0xAA, 0x01, reg, len}); }
  Bytes write(std::uint8_t reg, const Bytes& data) {
    Bytes r{0xAA, 0x00, reg, static_cast<std::uint8_t>(data.size())};
    r.insert(r.end(), data.begin(), data.end());
    return request(r);
  }
  /// OPR_MODE write and the wait of Table 3-6.
  void mode(std::uint8_t m, double wait_s) {
    EXPECT_EQ(write(0x3D, {m}), (Bytes{0xEE, 0x01}));
    run_to(clock.now_s() + wait_s);
  }
};

using bno055_test::q_earth_world_east;
using bno055_test::q_world_chip_flat_north;

/// The SimImu mounting that puts the chip at q (chip -> earth): q composed
/// after the chip lying flat, +Y north.
inline Rotation flat(const Rotation& q) {
  return q_world_chip_flat_north() * q;
}

inline std::int16_t q14(double v) {
  return static_cast<std::int16_t>(std::lround(v * 16384.0));
}

/// The QUA reply expected for a rotation of angle_rad about unit_axis:
/// w = cos(angle/2), (x, y, z) = sin(angle/2) axis, each round(v * 2^14).
inline Bytes qua_reply(const Eigen::Vector3d& unit_axis, double angle_rad) {
  const double c = std::cos(angle_rad / 2.0);
  const double s = std::sin(angle_rad / 2.0);
  Bytes r{0xBB, 0x08};
  for (const double v : {c, s * unit_axis.x(), s * unit_axis.y(), s * unit_axis.z()}) {
    const auto u = static_cast<std::uint16_t>(q14(v));
    r.push_back(static_cast<std::uint8_t>(u & 0xFFU));
    r.push_back(static_cast<std::uint8_t>(u >> 8U));
  }
  return r;
}

inline std::array<double, 4> qua_of(const Bytes& reply) {
  std::array<double, 4> q{};
  for (std::size_t i = 0; i < 4; ++i) {
    q[i] = static_cast<double>(static_cast<std::int16_t>(
               static_cast<std::uint16_t>(reply[2 + 2 * i] | (reply[3 + 2 * i] << 8U)))) /
           16384.0;
  }
  return q;
}

}  // namespace swingspin::sim::wire::bno055_chip
