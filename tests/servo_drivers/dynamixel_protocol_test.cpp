// Dynamixel Protocol 2.0 encoders and the status parser, against the
// example packets of the ROBOTIS e-Manual (protocol2), packets whose CRC was
// computed offline bit by bit, and a bit-serial CRC reference.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <random>
#include <vector>

#include "fake_dynamixel.hpp"
#include "swingspin/drivers/dynamixel_protocol.hpp"

namespace swingspin::drivers::dynamixel {
namespace {

using Bytes = std::vector<std::uint8_t>;

template <class Encode>
Bytes encoded(Encode&& encode) {
  std::array<std::uint8_t, 128> buf{};
  const std::optional<std::size_t> n = encode(std::span<std::uint8_t>(buf));
  if (!n) {
    return {};
  }
  return Bytes(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(*n));
}

std::vector<StatusPacket> parse_all(StatusParser& parser, const Bytes& bytes) {
  parser.append(bytes);
  std::vector<StatusPacket> out;
  while (auto p = parser.next()) {
    out.push_back(*p);
  }
  return out;
}

Bytes params_of(const StatusPacket& p) {
  return Bytes(p.params.begin(), p.params.end());
}

// e-Manual examples.
const Bytes kPingStatusId1 = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x07, 0x00,
                              0x55, 0x00, 0x06, 0x04, 0x26, 0x65, 0x5D};
const Bytes kReadStatusId1 = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x08, 0x00, 0x55,
                              0x00, 0xA6, 0x00, 0x00, 0x00, 0x8C, 0xC0};
const Bytes kReadStatusId2 = {0xFF, 0xFF, 0xFD, 0x00, 0x02, 0x08, 0x00, 0x55,
                              0x00, 0x1F, 0x08, 0x00, 0x00, 0xBA, 0xBE};
const Bytes kStatusOk = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x04, 0x00, 0x55, 0x00, 0xA1, 0x0C};

TEST(DynamixelProtocol, Crc16CheckValueIsFEE8) {
  const Bytes check = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(crc16(check), 0xFEE8);
}

TEST(DynamixelProtocol, Crc16AgreesWithABitSerialReferenceOnSeededRandomData) {
  std::uint32_t state = 987654321;
  for (int trial = 0; trial < 300; ++trial) {
    Bytes data;
    const std::size_t n = state % 300;
    for (std::size_t i = 0; i < n; ++i) {
      state = state * 1664525U + 1013904223U;
      data.push_back(static_cast<std::uint8_t>(state >> 24U));
    }
    EXPECT_EQ(crc16(data), servo_test::FakeDynamixelBus::crc_reference(data));
  }
}

TEST(DynamixelProtocol, Crc16ContinuesAcrossChunks) {
  const Bytes a = {0xFF, 0xFF, 0xFD, 0x00, 0x01};
  const Bytes b = {0x03, 0x00, 0x01};
  Bytes ab = a;
  ab.insert(ab.end(), b.begin(), b.end());
  EXPECT_EQ(crc16(b, crc16(a)), crc16(ab));
  EXPECT_EQ(crc16(ab), 0x4E19);  // the Ping example's CRC
}

TEST(DynamixelProtocol, PingOfId1IsTheManualsExample) {
  EXPECT_EQ(encoded([](auto out) { return encode_ping(1, out); }),
            (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01, 0x19, 0x4E}));
  EXPECT_EQ(encoded([](auto out) { return encode_ping(kBroadcastId, out); }),
            (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x03, 0x00, 0x01, 0x31, 0x42}));
}

TEST(DynamixelProtocol, ReadOfPresentPositionIsTheManualsExample) {
  EXPECT_EQ(
      encoded([](auto out) { return encode_read(1, 132, 4, out); }),
      (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x07, 0x00, 0x02, 0x84, 0x00, 0x04, 0x00, 0x1D, 0x15}));
}

TEST(DynamixelProtocol, WriteOfGoalPosition512IsTheManualsExample) {
  const Bytes goal = {0x00, 0x02, 0x00, 0x00};
  EXPECT_EQ(encoded([&](auto out) { return encode_write(1, 116, goal, out); }),
            (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x09, 0x00, 0x03, 0x74, 0x00, 0x00, 0x02, 0x00,
                   0x00, 0xCA, 0x89}));
}

TEST(DynamixelProtocol, SyncReadOfTwoIdsIsTheManualsExample) {
  const Bytes ids = {1, 2};
  EXPECT_EQ(encoded([&](auto out) { return encode_sync_read(132, 4, ids, out); }),
            (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x09, 0x00, 0x82, 0x84, 0x00, 0x04, 0x00, 0x01,
                   0x02, 0xCE, 0xFA}));
}

TEST(DynamixelProtocol, SyncWriteOfTwoGoalsIsTheManualsExample) {
  const Bytes ids = {1, 2};
  const Bytes data = {0x96, 0x00, 0x00, 0x00, 0xAA, 0x00, 0x00, 0x00};  // 150, 170
  EXPECT_EQ(encoded([&](auto out) { return encode_sync_write(116, 4, ids, data, out); }),
            (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x11, 0x00, 0x83, 0x74, 0x00, 0x04, 0x00,
                   0x01, 0x96, 0x00, 0x00, 0x00, 0x02, 0xAA, 0x00, 0x00, 0x00, 0x82, 0x87}));
}

TEST(DynamixelProtocol, RebootOfId1IsTheManualsExample) {
  EXPECT_EQ(encoded([](auto out) { return encode_reboot(1, out); }),
            (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x08, 0x2F, 0x4E}));
}

TEST(DynamixelProtocol, HeaderPatternInParametersIsStuffedAndCountedInLength) {
  // Write of FF FF FD 00 at 116: FD inserted after FF FF FD, LEN 10.
  const Bytes data = {0xFF, 0xFF, 0xFD, 0x00};
  EXPECT_EQ(encoded([&](auto out) { return encode_write(1, 116, data, out); }),
            (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x0A, 0x00, 0x03, 0x74, 0x00, 0xFF, 0xFF, 0xFD,
                   0xFD, 0x00, 0x21, 0xE7}));
  // Twice in a row.
  const Bytes twice = {0xFF, 0xFF, 0xFD, 0xFF, 0xFF, 0xFD};
  EXPECT_EQ(encoded([&](auto out) { return encode_write(1, 116, twice, out); }),
            (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x0D, 0x00, 0x03, 0x74, 0x00,
                   0xFF, 0xFF, 0xFD, 0xFD, 0xFF, 0xFF, 0xFD, 0xFD, 0x4F, 0x39}));
  // FF FD alone (one FF) is not the pattern.
  const Bytes one_ff = {0x00, 0xFF, 0xFD, 0x00};
  const Bytes e = encoded([&](auto out) { return encode_write(1, 116, one_ff, out); });
  EXPECT_EQ(e.size(), 16U);
}

TEST(DynamixelProtocol, NoInstructionIsLongerThanMaxInstructionBytesSays) {
  // The bound a driver sizes its buffers by: 10 bytes of frame (header,
  // reserved, id, LEN, INST, CRC), the parameters, and one stuffed FD per
  // FF FF FD among them, which can occur at most once per three bytes.
  // Counted here independently of the encoder, on Sync Writes of goal
  // positions to three ids (19 parameter bytes) with seeded random goals
  // and goals made of the header pattern.
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> pick(0, 3);
  const std::array<std::uint8_t, 4> bytes = {0x00, 0xFD, 0xFF, 0x12};
  const std::array<std::uint8_t, 3> ids = {1, 2, 3};
  std::size_t longest = 0;
  for (int round = 0; round < 3000; ++round) {
    std::array<std::uint8_t, 12> data{};
    for (std::size_t i = 0; i < data.size(); ++i) {
      data[i] = round == 0 ? std::array<std::uint8_t, 3>{0xFF, 0xFF, 0xFD}[i % 3]
                           : bytes[static_cast<std::size_t>(pick(rng))];
    }
    // The parameters as sent before stuffing: address, length, id + data.
    Bytes params = {0x74, 0x00, 0x04, 0x00};
    for (std::size_t j = 0; j < 3; ++j) {
      params.push_back(ids[j]);
      params.insert(params.end(), data.begin() + static_cast<std::ptrdiff_t>(4 * j),
                    data.begin() + static_cast<std::ptrdiff_t>(4 * j + 4));
    }
    std::size_t patterns = 0;
    for (std::size_t i = 0; i + 2 < params.size(); ++i) {
      if (params[i] == 0xFF && params[i + 1] == 0xFF && params[i + 2] == 0xFD) {
        ++patterns;
        i += 2;
      }
    }
    const Bytes e = encoded([&](auto out) { return encode_sync_write(116, 4, ids, data, out); });
    ASSERT_EQ(e.size(), 10 + params.size() + patterns) << "round " << round;
    EXPECT_LE(e.size(), max_instruction_bytes(params.size()));
    longest = std::max(longest, e.size());
  }
  EXPECT_GT(longest, 10 + 19U) << "stuffing occurred";
  EXPECT_EQ(max_instruction_bytes(19), 10 + 19 + 6U);
  // A Sync Read of three ids (7 parameter bytes) has no room for the
  // pattern: ids stop at 252.
  const Bytes sr = encoded([&](auto out) { return encode_sync_read(70, 1, ids, out); });
  EXPECT_EQ(sr.size(), 17U);
  EXPECT_LE(sr.size(), max_instruction_bytes(7));
}

TEST(DynamixelProtocol, EncodersRefuseBadIdsEmptyListsAndShortBuffers) {
  std::array<std::uint8_t, 64> buf{};
  EXPECT_FALSE(encode_read(253, 132, 4, buf).has_value());
  EXPECT_FALSE(encode_read(kBroadcastId, 132, 4, buf).has_value());
  EXPECT_FALSE(encode_ping(255, buf).has_value());
  EXPECT_FALSE(encode_sync_read(132, 4, std::span<const std::uint8_t>{}, buf).has_value());
  const Bytes ids = {1, 2};
  const Bytes short_data = {1, 2, 3};
  EXPECT_FALSE(encode_sync_write(116, 4, ids, short_data, buf).has_value());
  std::array<std::uint8_t, 9> tiny{};
  EXPECT_FALSE(encode_ping(1, tiny).has_value());
}

TEST(DynamixelProtocol, ParsesThePingStatusOfAnXM430) {
  StatusParser parser;
  const auto packets = parse_all(parser, kPingStatusId1);
  ASSERT_EQ(packets.size(), 1U);
  EXPECT_EQ(packets[0].id, 1);
  EXPECT_EQ(packets[0].error, 0);
  ASSERT_EQ(packets[0].params.size(), 3U);
  EXPECT_EQ(le16(packets[0].params), 1030);  // XM430-W350
  EXPECT_EQ(packets[0].params[2], 38);       // firmware 38
}

TEST(DynamixelProtocol, ParsesAnEmptyStatusAndAPresentPosition) {
  StatusParser parser;
  auto packets = parse_all(parser, kStatusOk);
  ASSERT_EQ(packets.size(), 1U);
  EXPECT_TRUE(packets[0].params.empty());
  packets = parse_all(parser, kReadStatusId1);
  ASSERT_EQ(packets.size(), 1U);
  EXPECT_EQ(le32(packets[0].params), 166U);
}

TEST(DynamixelProtocol, ParsesConsecutiveSyncReadStatuses) {
  StatusParser parser;
  Bytes both = kReadStatusId1;
  both.insert(both.end(), kReadStatusId2.begin(), kReadStatusId2.end());
  const auto packets = parse_all(parser, both);
  ASSERT_EQ(packets.size(), 2U);
  EXPECT_EQ(packets[0].id, 1);
  EXPECT_EQ(packets[1].id, 2);
  EXPECT_EQ(le32(packets[1].params), 2079U);  // 0x081F
}

TEST(DynamixelProtocol, ParsesAPacketArrivingOneByteAtATime) {
  StatusParser parser;
  std::size_t got = 0;
  for (std::size_t i = 0; i < kPingStatusId1.size(); ++i) {
    EXPECT_GE(parser.min_bytes_needed(), 1U);
    EXPECT_LE(parser.min_bytes_needed(), kPingStatusId1.size() - i);  // never asks for too many
    parser.append(std::span(&kPingStatusId1[i], 1));
    while (parser.next()) {
      ++got;
    }
  }
  EXPECT_EQ(got, 1U);
}

TEST(DynamixelProtocol, MinBytesNeededFollowsTheLengthField) {
  StatusParser parser;
  EXPECT_EQ(parser.min_bytes_needed(), kMinStatusBytes);
  parser.append(std::span(kReadStatusId1.data(), 7));
  EXPECT_FALSE(parser.next().has_value());
  EXPECT_EQ(parser.min_bytes_needed(), 8U);  // LEN 8 after the 7-byte prefix
}

TEST(DynamixelProtocol, GarbageBeforeAPacketIsDiscardedAndCounted) {
  StatusParser parser;
  Bytes bytes = {0x00, 0x13, 0xFF, 0xFF, 0x42, 0xFF, 0xFF, 0xFD};  // incl. a false start
  bytes.insert(bytes.end(), kStatusOk.begin(), kStatusOk.end());
  const auto packets = parse_all(parser, bytes);
  ASSERT_EQ(packets.size(), 1U);
  EXPECT_EQ(packets[0].id, 1);
  EXPECT_EQ(parser.discarded_bytes(), 8U);
}

TEST(DynamixelProtocol, ATruncatedPacketDoesNotHideTheNextOne) {
  StatusParser parser;
  Bytes bytes(kReadStatusId1.begin(), kReadStatusId1.begin() + 10);  // cut short
  bytes.insert(bytes.end(), kReadStatusId2.begin(), kReadStatusId2.end());
  const auto packets = parse_all(parser, bytes);
  ASSERT_EQ(packets.size(), 1U);
  EXPECT_EQ(packets[0].id, 2);
  EXPECT_GE(parser.rejected_packets(), 1U);
}

// A flip in LEN can make the parser wait for more bytes than the packet
// had; the idle filler that follows (as more line traffic would) lets it
// find the CRC wrong and resynchronise on the next packet.
TEST(DynamixelProtocol, EverySingleBitFlipIsDetectedAndTheNextPacketStillParses) {
  for (std::size_t byte = 0; byte < kReadStatusId1.size(); ++byte) {
    for (unsigned bit = 0; bit < 8; ++bit) {
      StatusParser parser;
      Bytes bytes = kReadStatusId1;
      bytes[byte] = static_cast<std::uint8_t>(bytes[byte] ^ (1U << bit));
      bytes.insert(bytes.end(), kReadStatusId2.begin(), kReadStatusId2.end());
      bytes.resize(bytes.size() + 300, 0x00);
      const auto packets = parse_all(parser, bytes);
      ASSERT_EQ(packets.size(), 1U) << "byte " << byte << " bit " << bit;
      EXPECT_EQ(packets[0].id, 2) << "byte " << byte << " bit " << bit;
      EXPECT_EQ(le32(packets[0].params), 2079U);
    }
  }
}

TEST(DynamixelProtocol, ABadCrcIsRejectedAsSuch) {
  StatusParser parser;
  Bytes bytes = kStatusOk;
  bytes.back() ^= 0x01;
  EXPECT_TRUE(parse_all(parser, bytes).empty());
  EXPECT_EQ(parser.rejected_packets(), 1U);
  EXPECT_EQ(parser.last_rejection(), Rejection::bad_crc);
}

TEST(DynamixelProtocol, StuffedStatusParametersAreUnstuffed) {
  // Status of id 1 with parameters FF FF FD 00, sent stuffed (CRC offline).
  const Bytes stuffed = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x09, 0x00, 0x55,
                         0x00, 0xFF, 0xFF, 0xFD, 0xFD, 0x00, 0xD8, 0x9C};
  StatusParser parser;
  const auto packets = parse_all(parser, stuffed);
  ASSERT_EQ(packets.size(), 1U);
  EXPECT_EQ(params_of(packets[0]), (Bytes{0xFF, 0xFF, 0xFD, 0x00}));
}

TEST(DynamixelProtocol, AnUnstuffedHeaderPatternInsideAPacketIsRejected) {
  // Valid CRC, but FF FF FD in the parameters without the stuffed FD.
  const Bytes bad = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x08, 0x00, 0x55,
                     0x00, 0xFF, 0xFF, 0xFD, 0x00, 0x97, 0xB6};
  StatusParser parser;
  EXPECT_TRUE(parse_all(parser, bad).empty());
  EXPECT_GE(parser.rejected_packets(), 1U);
  EXPECT_EQ(parser.last_rejection(), Rejection::bad_stuffing);
}

TEST(DynamixelProtocol, AnEchoedInstructionIsSkippedNotRejected) {
  Bytes bytes = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x07, 0x00,
                 0x02, 0x84, 0x00, 0x04, 0x00, 0x1D, 0x15};
  bytes.insert(bytes.end(), kReadStatusId1.begin(), kReadStatusId1.end());
  StatusParser parser;
  const auto packets = parse_all(parser, bytes);
  ASSERT_EQ(packets.size(), 1U);
  EXPECT_EQ(parser.skipped_instructions(), 1U);
  EXPECT_EQ(parser.rejected_packets(), 0U);
}

TEST(DynamixelProtocol, AlertBitAndErrorNumberAreSeparated) {
  const Bytes alert = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x04, 0x00, 0x55, 0x80, 0xA2, 0x8F};
  StatusParser parser;
  auto packets = parse_all(parser, alert);
  ASSERT_EQ(packets.size(), 1U);
  EXPECT_TRUE(packets[0].alert());
  EXPECT_EQ(packets[0].error_number(), 0);
  packets = parse_all(parser, servo_test::FakeDynamixelBus::status(3, 0x84, {}));
  ASSERT_EQ(packets.size(), 1U);
  EXPECT_TRUE(packets[0].alert());
  EXPECT_EQ(packets[0].error_number(), status_error::kDataRange);
  EXPECT_EQ(status_error_name(packets[0].error_number()), "data range error");
}

TEST(DynamixelProtocol, LengthsTooShortOrTooLongAreRejected) {
  StatusParser parser;
  Bytes short_len = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x02, 0x00, 0x55, 0x00};
  EXPECT_TRUE(parse_all(parser, short_len).empty());
  EXPECT_EQ(parser.last_rejection(), Rejection::bad_length);
  parser.reset();
  Bytes long_len = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0xFF, 0x7F, 0x55, 0x00};
  EXPECT_TRUE(parse_all(parser, long_len).empty());
  EXPECT_EQ(parser.last_rejection(), Rejection::too_long);
}

TEST(DynamixelProtocol, AStatusFromTheBroadcastIdIsRejected) {
  StatusParser parser;
  EXPECT_TRUE(parse_all(parser, servo_test::FakeDynamixelBus::status(kBroadcastId, 0, {})).empty());
  EXPECT_EQ(parser.last_rejection(), Rejection::bad_id);
}

TEST(DynamixelProtocol, HardwareErrorBitsAreNamed) {
  EXPECT_EQ(xseries::describe_hardware_errors(0x24), "overheating error, overload error");
  EXPECT_EQ(xseries::describe_hardware_errors(0x01), "input voltage error");
  EXPECT_EQ(xseries::describe_hardware_errors(0), "none");
  EXPECT_EQ(xseries::describe_hardware_errors(0x02), "undefined bit 1");
}

}  // namespace
}  // namespace swingspin::drivers::dynamixel
