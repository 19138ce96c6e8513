// The Maestro protocol encoders and decoders against the byte vectors of
// the Pololu manual (0J40, section 5) and values computed by hand.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "fake_maestro.hpp"
#include "swingspin/drivers/maestro_protocol.hpp"

namespace swingspin::drivers::maestro {
namespace {

using Bytes = std::vector<std::uint8_t>;

constexpr Framing kCompact{};
constexpr Framing kPololu{Protocol::pololu, 12, false};

template <class Encode>
Bytes encoded(Encode&& encode) {
  std::array<std::uint8_t, kMaxPacketBytes> buf{};
  const std::optional<std::size_t> n = encode(std::span<std::uint8_t>(buf));
  if (!n) {
    return {};
  }
  return Bytes(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(*n));
}

TEST(MaestroProtocol, SetTargetOf1500UsOnChannel2IsTheManualsCompactExample) {
  const auto q = quarter_us_from_us(1500.0);
  ASSERT_TRUE(q.has_value());
  EXPECT_EQ(*q, 6000);
  EXPECT_EQ(encoded([&](auto out) { return encode_set_target(kCompact, 2, *q, out); }),
            (Bytes{0x84, 0x02, 0x70, 0x2E}));
}

TEST(MaestroProtocol, SetTargetInPololuProtocolCarriesDeviceNumberAndClearedMsb) {
  EXPECT_EQ(encoded([](auto out) { return encode_set_target(kPololu, 2, 6000, out); }),
            (Bytes{0xAA, 0x0C, 0x04, 0x02, 0x70, 0x2E}));
}

TEST(MaestroProtocol, TargetZeroMeansPulsesOff) {
  EXPECT_EQ(quarter_us_from_us(0.0), std::optional<std::uint16_t>(0));
  EXPECT_EQ(encoded([](auto out) { return encode_set_target(kCompact, 0, 0, out); }),
            (Bytes{0x84, 0x00, 0x00, 0x00}));
}

TEST(MaestroProtocol, QuarterMicrosecondsRoundToNearest) {
  EXPECT_EQ(quarter_us_from_us(1500.1), std::optional<std::uint16_t>(6000));   // 6000.4
  EXPECT_EQ(quarter_us_from_us(1500.13), std::optional<std::uint16_t>(6001));  // 6000.52
  EXPECT_EQ(quarter_us_from_us(4095.75), std::optional<std::uint16_t>(16383));
}

TEST(MaestroProtocol, NonFiniteNegativeOrBeyond14BitPulsesHaveNoTarget) {
  EXPECT_FALSE(quarter_us_from_us(std::numeric_limits<double>::quiet_NaN()).has_value());
  EXPECT_FALSE(quarter_us_from_us(std::numeric_limits<double>::infinity()).has_value());
  EXPECT_FALSE(quarter_us_from_us(-std::numeric_limits<double>::infinity()).has_value());
  EXPECT_FALSE(quarter_us_from_us(-1.0).has_value());
  EXPECT_FALSE(quarter_us_from_us(4096.0).has_value());  // 16384 quarter-us
}

TEST(MaestroProtocol, EncodersRefuseValuesThatDoNotFitTheirDataBytes) {
  std::array<std::uint8_t, kMaxPacketBytes> buf{};
  EXPECT_FALSE(encode_set_target(kCompact, 0, 16384, buf).has_value());
  EXPECT_FALSE(encode_set_target(kCompact, 128, 6000, buf).has_value());
  EXPECT_FALSE(encode_set_speed(kCompact, 0, 0x4000, buf).has_value());
  EXPECT_FALSE(encode_set_acceleration(kCompact, 0, 256, buf).has_value());
  EXPECT_FALSE(encode_get_position(kCompact, 200, buf).has_value());
  const Framing bad_device{Protocol::pololu, 128, false};
  EXPECT_FALSE(encode_get_errors(bad_device, buf).has_value());
  std::array<std::uint8_t, 3> tiny{};
  EXPECT_FALSE(encode_set_target(kCompact, 0, 6000, tiny).has_value());
}

TEST(MaestroProtocol, SetMultipleTargetsListsConsecutiveChannels) {
  // Channel 3 to 1500 us (6000 = 70 2E) and channel 4 to 2000 us (8000 =
  // 0x1F40: 40 3E).
  const std::array<std::uint16_t, 2> targets = {6000, 8000};
  EXPECT_EQ(
      encoded([&](auto out) { return encode_set_multiple_targets(kCompact, 3, targets, out); }),
      (Bytes{0x9F, 0x02, 0x03, 0x70, 0x2E, 0x40, 0x3E}));
  EXPECT_EQ(
      encoded([&](auto out) { return encode_set_multiple_targets(kPololu, 3, targets, out); }),
      (Bytes{0xAA, 0x0C, 0x1F, 0x02, 0x03, 0x70, 0x2E, 0x40, 0x3E}));
}

TEST(MaestroProtocol, SetMultipleTargetsRefusesEmptyListsAndChannelsPast23) {
  std::array<std::uint8_t, kMaxPacketBytes> buf{};
  const std::array<std::uint16_t, 2> two = {6000, 6000};
  EXPECT_FALSE(encode_set_multiple_targets(kCompact, 0, std::span<const std::uint16_t>{}, buf));
  EXPECT_FALSE(encode_set_multiple_targets(kCompact, 23, two, buf));
  std::array<std::uint16_t, 24> all{};
  all.fill(6000);
  std::array<std::uint8_t, kMaxPacketBytes> big{};
  const Framing pololu_crc{Protocol::pololu, 12, true};
  const auto n = encode_set_multiple_targets(pololu_crc, 0, all, big);
  ASSERT_TRUE(n.has_value());
  EXPECT_EQ(*n, kMaxPacketBytes);
}

TEST(MaestroProtocol, SetSpeedAndAccelerationSplitTheirValuesIntoSevenBitBytes) {
  // Speed 140 = 0x8C: 0C 01 (the manual's 3.5 us/ms example).
  EXPECT_EQ(encoded([](auto out) { return encode_set_speed(kCompact, 5, 140, out); }),
            (Bytes{0x87, 0x05, 0x0C, 0x01}));
  EXPECT_EQ(encoded([](auto out) { return encode_set_acceleration(kCompact, 0, 255, out); }),
            (Bytes{0x89, 0x00, 0x7F, 0x01}));
  EXPECT_EQ(encoded([](auto out) { return encode_set_acceleration(kPololu, 1, 4, out); }),
            (Bytes{0xAA, 0x0C, 0x09, 0x01, 0x04, 0x00}));
}

TEST(MaestroProtocol, QueriesAndGoHomeInBothProtocols) {
  EXPECT_EQ(encoded([](auto out) { return encode_get_position(kCompact, 2, out); }),
            (Bytes{0x90, 0x02}));
  EXPECT_EQ(encoded([](auto out) { return encode_get_position(kPololu, 2, out); }),
            (Bytes{0xAA, 0x0C, 0x10, 0x02}));
  EXPECT_EQ(encoded([](auto out) { return encode_get_moving_state(kCompact, out); }),
            (Bytes{0x93}));
  EXPECT_EQ(encoded([](auto out) { return encode_get_moving_state(kPololu, out); }),
            (Bytes{0xAA, 0x0C, 0x13}));
  EXPECT_EQ(encoded([](auto out) { return encode_get_errors(kCompact, out); }), (Bytes{0xA1}));
  EXPECT_EQ(encoded([](auto out) { return encode_get_errors(kPololu, out); }),
            (Bytes{0xAA, 0x0C, 0x21}));
  EXPECT_EQ(encoded([](auto out) { return encode_go_home(kCompact, out); }), (Bytes{0xA2}));
  EXPECT_EQ(encoded([](auto out) { return encode_go_home(kPololu, out); }),
            (Bytes{0xAA, 0x0C, 0x22}));
}

TEST(MaestroProtocol, MaxPacketBytesBoundsEveryEncodingAndIsReachedWithPololuAndCrc) {
  // 5.a-5.d: the Pololu protocol's header is AA, the device number and the
  // command with its MSB cleared; CRC-7 adds a byte; the compact protocol
  // is the command byte alone. Data bytes by command (section 5.e): Set
  // Target 3, Set Multiple Targets 2 + 2n, Get Position 1, Get Errors 0.
  const Framing longest{Protocol::pololu, 12, true};
  const Framing shortest{Protocol::compact, 0, false};
  const std::array<std::uint16_t, 3> three = {4000, 6000, 8000};
  for (const Framing& f : {longest, shortest}) {
    const std::size_t less = f.protocol == Protocol::pololu ? 0 : 2;
    const std::size_t crc = f.crc ? 0 : 1;
    EXPECT_EQ(encoded([&](auto out) { return encode_set_target(f, 5, 6000, out); }).size(),
              max_packet_bytes(3) - less - crc);
    EXPECT_EQ(
        encoded([&](auto out) { return encode_set_multiple_targets(f, 3, three, out); }).size(),
        max_packet_bytes(2 + 2 * 3) - less - crc);
    EXPECT_EQ(encoded([&](auto out) { return encode_get_position(f, 5, out); }).size(),
              max_packet_bytes(1) - less - crc);
    EXPECT_EQ(encoded([&](auto out) { return encode_get_errors(f, out); }).size(),
              max_packet_bytes(0) - less - crc);
  }
  const std::array<std::uint16_t, 24> all{};
  EXPECT_EQ(
      encoded([&](auto out) { return encode_set_multiple_targets(longest, 0, all, out); }).size(),
      kMaxPacketBytes);
}

TEST(MaestroProtocol, Crc7OfTheManualsExampleIs6B) {
  const std::array<std::uint8_t, 4> msg = {0xAA, 0x01, 0x10, 0x00};
  EXPECT_EQ(crc7(msg), 0x6B);
}

TEST(MaestroProtocol, CrcEnabledAppendsTheCrc7OfThePacket) {
  // Get Position of channel 0 on device 1 is the manual's CRC example.
  const Framing device1_crc{Protocol::pololu, 1, true};
  EXPECT_EQ(encoded([&](auto out) { return encode_get_position(device1_crc, 0, out); }),
            (Bytes{0xAA, 0x01, 0x10, 0x00, 0x6B}));
  // CRCs computed offline by the manual's bitwise algorithm.
  const Framing compact_crc{Protocol::compact, 12, true};
  EXPECT_EQ(encoded([&](auto out) { return encode_set_target(compact_crc, 0, 6000, out); }),
            (Bytes{0x84, 0x00, 0x70, 0x2E, 0x2B}));
  const Framing pololu_crc{Protocol::pololu, 12, true};
  EXPECT_EQ(encoded([&](auto out) { return encode_get_errors(pololu_crc, out); }),
            (Bytes{0xAA, 0x0C, 0x21, 0x78}));
}

TEST(MaestroProtocol, Crc7AgreesWithABitSerialReferenceOnSeededRandomPackets) {
  std::uint32_t state = 12345;
  for (int trial = 0; trial < 500; ++trial) {
    Bytes msg;
    const std::size_t n = 1 + (state % 40);
    for (std::size_t i = 0; i < n; ++i) {
      state = state * 1664525U + 1013904223U;
      msg.push_back(static_cast<std::uint8_t>(state >> 24U));
    }
    EXPECT_EQ(crc7(msg), servo_test::FakeMaestro::crc7_reference(msg.data(), msg.size()));
  }
}

TEST(MaestroProtocol, GetPositionReplyIsLittleEndianQuarterMicroseconds) {
  const std::array<std::uint8_t, 2> reply = {0x70, 0x17};  // 6000: 1500 us
  EXPECT_EQ(decode_position(reply), std::optional<std::uint16_t>(6000));
  EXPECT_DOUBLE_EQ(us_from_quarter_us(6000), 1500.0);
  const std::array<std::uint8_t, 2> too_big = {0xFF, 0x40};
  EXPECT_FALSE(decode_position(too_big).has_value());
}

TEST(MaestroProtocol, GetErrorsReplyGivesBitsAndRefusesUndefinedOnes) {
  const std::array<std::uint8_t, 2> crc_and_script_pc = {0x08, 0x01};
  EXPECT_EQ(decode_errors(crc_and_script_pc),
            std::optional<std::uint16_t>(error_bit::kSerialCrc | error_bit::kScriptProgramCounter));
  const std::array<std::uint8_t, 2> bit9 = {0x00, 0x02};
  EXPECT_FALSE(decode_errors(bit9).has_value());
}

TEST(MaestroProtocol, ErrorBitsAreNamedAsInTheManual) {
  EXPECT_EQ(describe_errors(0), "none");
  EXPECT_EQ(describe_errors(error_bit::kSerialCrc | error_bit::kSerialProtocol),
            "serial CRC error, serial protocol error");
  EXPECT_EQ(describe_errors(error_bit::kSerialTimeout), "serial timeout error");
  EXPECT_EQ(describe_errors(1U << 12U), "undefined bit 12");
  std::array<char, 12> small{};
  const std::size_t n = format_errors(error_bit::kScriptCallStack, small);
  EXPECT_EQ(n, 11U);
  EXPECT_EQ(std::string(small.data()), "script call");
}

TEST(MaestroProtocol, MovingStateIsZeroOrOne) {
  EXPECT_EQ(decode_moving_state(0), std::optional<bool>(false));
  EXPECT_EQ(decode_moving_state(1), std::optional<bool>(true));
  EXPECT_FALSE(decode_moving_state(2).has_value());
}

TEST(MaestroProtocol, SpeedAndAccelerationUnitsFromPhysicalRates) {
  // Speed unit 0.25 us / 10 ms = 25 us/s; acceleration unit 0.25 us / 10 ms
  // / 80 ms = 312.5 us/s^2.
  EXPECT_EQ(speed_from_us_per_s(3500.0), std::optional<std::uint16_t>(140));
  EXPECT_EQ(speed_from_us_per_s(4000.0), std::optional<std::uint16_t>(160));
  EXPECT_EQ(speed_from_us_per_s(4001.0), std::optional<std::uint16_t>(161));  // rounded up
  EXPECT_EQ(speed_from_us_per_s(1.0), std::optional<std::uint16_t>(1));       // never 0
  EXPECT_EQ(speed_from_us_per_s(1e9), std::optional<std::uint16_t>(0));       // beyond: no limit
  EXPECT_EQ(acceleration_from_us_per_s2(40000.0), std::optional<std::uint16_t>(128));
  EXPECT_EQ(acceleration_from_us_per_s2(79687.5), std::optional<std::uint16_t>(255));
  EXPECT_EQ(acceleration_from_us_per_s2(80000.0), std::optional<std::uint16_t>(0));
  EXPECT_FALSE(speed_from_us_per_s(0.0).has_value());
  EXPECT_FALSE(speed_from_us_per_s(std::nan("")).has_value());
  EXPECT_FALSE(acceleration_from_us_per_s2(-5.0).has_value());
}

}  // namespace
}  // namespace swingspin::drivers::maestro
