// Helpers of the Dynamixel device tests: byte vectors by the e-Manual's
// Protocol 2.0 layout (built with the tests' own CRC reference) and a
// fixture driving the device directly on simulated time.
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <numbers>

#include "swingspin/sim/wire/dynamixel_device.hpp"
#include "wire_test_support.hpp"

namespace swingspin::sim::wire::dxl_test {

namespace dxa = dynamixel_address;
using wire_test::Bytes;
using wire_test::CaptureSink;
using wire_test::cat;
using wire_test::dxl_instruction;
using wire_test::dynamixel_rig;
using wire_test::feed;
using wire_test::le;
using wire_test::make_rig;
using wire_test::run_for;
using wire_test::with_crc16;

inline constexpr double kCountsPerRad = 4096.0 / (2.0 * std::numbers::pi);

inline Bytes hex(const char* text) {
  Bytes out;
  unsigned v = 0;
  int digits = 0;
  for (const char* p = text; *p != '\0'; ++p) {
    const char c = *p;
    if (c == ' ') {
      continue;
    }
    v = v * 16 + static_cast<unsigned>(c <= '9' ? c - '0' : c - 'A' + 10);
    if (++digits == 2) {
      out.push_back(static_cast<std::uint8_t>(v));
      v = 0;
      digits = 0;
    }
  }
  return out;
}

inline Bytes write_instruction(std::uint8_t id, std::uint16_t address, const Bytes& data) {
  return dxl_instruction(id, 0x03, cat({le(address, 2), data}));
}

inline Bytes read_instruction(std::uint8_t id, std::uint16_t address, std::uint16_t length) {
  return dxl_instruction(id, 0x02, cat({le(address, 2), le(length, 2)}));
}

/// The status packet a servo should send, by the e-Manual's layout (no
/// stuffing needed for these params).
inline Bytes expected_status(std::uint8_t id, std::uint8_t error, const Bytes& params) {
  const std::size_t length = params.size() + 4;
  Bytes p = {0xFF,
             0xFF,
             0xFD,
             0x00,
             id,
             static_cast<std::uint8_t>(length),
             static_cast<std::uint8_t>(length >> 8U),
             0x55,
             error};
  p.insert(p.end(), params.begin(), params.end());
  return with_crc16(p);
}

class DynamixelDeviceTest : public ::testing::Test {
 protected:
  void make(const DynamixelDeviceConfig& config = {}, const sim::SimConfig& sim = {}) {
    device_.reset();
    rig_ = make_rig(dynamixel_rig(), sim);
    device_ = DynamixelDevice::create(rig_->bus(), config).value();
  }
  void SetUp() override { make(); }
  void send(const Bytes& bytes) { feed(*device_, *rig_, bytes, sink_); }
  void run(double dt_s) { run_for(*device_, *rig_, dt_s, sink_); }
  /// Sends and returns the one status that comes back (empty if none).
  Bytes exchange(const Bytes& bytes) {
    send(bytes);
    return sink_.take();
  }
  std::uint8_t error_of(const Bytes& status) { return status.size() > 8 ? status[8] : 0xFF; }

  std::unique_ptr<SimRig> rig_;
  std::unique_ptr<DynamixelDevice> device_;
  CaptureSink sink_;
};

}  // namespace swingspin::sim::wire::dxl_test
