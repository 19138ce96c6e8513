// Protocol 2.0 framing (ROBOTIS e-Manual, "DYNAMIXEL Protocol 2.0":
// Instruction Packet, Status Packet, Byte Stuffing, CRC) and the pure
// protocol functions declared in dynamixel_device.hpp.
#include "dynamixel_framing.hpp"

#include <algorithm>
#include <iterator>

#include "swingspin/sim/wire/dynamixel_device.hpp"

namespace swingspin::sim::wire {

std::uint16_t dynamixel_crc16(std::span<const std::uint8_t> bytes) noexcept {
  // "CRC": polynomial 0x8005, MSB first, from 0, no final XOR.
  unsigned crc = 0;
  for (std::uint8_t b : bytes) {
    crc ^= static_cast<unsigned>(b) << 8U;
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc & 0x8000U) != 0U ? (crc << 1U) ^ 0x8005U : crc << 1U;
      crc &= 0xFFFFU;
    }
  }
  return static_cast<std::uint16_t>(crc);
}

std::optional<int> dynamixel_baud(std::uint8_t index) noexcept {
  constexpr int kRates[] = {9600, 57600, 115200, 1000000, 2000000, 3000000, 4000000, 4500000};
  if (index >= std::size(kRates)) {
    return std::nullopt;
  }
  return kRates[index];
}

namespace {

// How much of FF FF FD the stream ends in (0..3) after byte b.
int header_match(int match, std::uint8_t b) noexcept {
  if (b == 0xFF) {
    return std::min(match + 1, 2);
  }
  return b == 0xFD && match == 2 ? 3 : 0;
}

constexpr std::uint8_t kHeader[4] = {0xFF, 0xFF, 0xFD, 0x00};

}  // namespace

std::vector<std::uint8_t> dynamixel_stuff(std::span<const std::uint8_t> bytes) {
  std::vector<std::uint8_t> out;
  out.reserve(bytes.size() + bytes.size() / 3);
  int match = 0;
  for (std::uint8_t b : bytes) {
    out.push_back(b);
    match = header_match(match, b);
    if (match == 3) {
      out.push_back(0xFD);
      match = 0;
    }
  }
  return out;
}

std::vector<std::uint8_t> dynamixel_unstuff(std::span<const std::uint8_t> bytes) {
  std::vector<std::uint8_t> out;
  out.reserve(bytes.size());
  int match = 0;
  for (std::uint8_t b : bytes) {
    if (match == 3) {
      match = 0;
      if (b == 0xFD) {
        continue;  // the stuffed FD
      }
    }
    out.push_back(b);
    match = header_match(match, b);
  }
  return out;
}

namespace dxl_framing {

std::optional<Found> PacketParser::next() {
  for (;;) {
    // Garbage before a header is discarded: keep the longest prefix of the
    // buffer that can still begin FF FF FD 00.
    std::size_t drop = 0;
    while (drop < rx_.size()) {
      const std::size_t n = std::min<std::size_t>(4, rx_.size() - drop);
      if (std::equal(rx_.begin() + static_cast<std::ptrdiff_t>(drop),
                     rx_.begin() + static_cast<std::ptrdiff_t>(drop + n), std::begin(kHeader))) {
        break;
      }
      ++drop;
    }
    if (drop > 0) {
      discarded_ += drop;
      rx_.erase(rx_.begin(), rx_.begin() + static_cast<std::ptrdiff_t>(drop));
    }
    if (rx_.size() < kPrefixSize) {
      return std::nullopt;
    }
    const std::size_t length = rx_[5] | (static_cast<std::size_t>(rx_[6]) << 8U);
    if (length < 3 || length > kMaxLength) {
      drop_one();  // no packet has this length: not a header
      continue;
    }
    const std::size_t total = kPrefixSize + length;
    if (rx_.size() < total) {
      return std::nullopt;
    }
    const std::span<const std::uint8_t> raw(rx_.data(), total);
    const auto received = static_cast<std::uint16_t>(raw[total - 2] | (raw[total - 1] << 8U));
    Found f;
    f.packet.id = raw[4];
    f.packet.instruction = raw[7];
    if (dynamixel_crc16(raw.first(total - 2)) != received) {
      f.kind = Found::Kind::crc_error;
      // Resynchronise just after this header: a good packet may hide
      // behind a corrupted length.
      drop_one();
      return f;
    }
    f.kind = Found::Kind::packet;
    f.packet.params = dynamixel_unstuff(raw.subspan(8, total - 10));
    f.packet.raw.assign(raw.begin(), raw.end());
    rx_.erase(rx_.begin(), rx_.begin() + static_cast<std::ptrdiff_t>(total));
    return f;
  }
}

void PacketParser::drop_one() {
  if (!rx_.empty()) {
    ++discarded_;
    rx_.erase(rx_.begin());
  }
}

std::size_t PacketParser::take_discarded() noexcept {
  const std::size_t n = discarded_;
  discarded_ = 0;
  return n;
}

std::vector<std::uint8_t> status_packet(std::uint8_t id, std::uint8_t error,
                                        std::span<const std::uint8_t> params) {
  std::vector<std::uint8_t> body;
  body.reserve(params.size() + 2);
  body.push_back(kStatusInstruction);
  body.push_back(error);
  body.insert(body.end(), params.begin(), params.end());
  const std::vector<std::uint8_t> stuffed = dynamixel_stuff(body);
  const std::size_t length = stuffed.size() + 2;
  std::vector<std::uint8_t> packet;
  packet.reserve(kPrefixSize + length);
  // push_back only: GCC 12 sees false overflows in vector::insert here.
  for (std::uint8_t b : kHeader) {
    packet.push_back(b);
  }
  packet.push_back(id);
  packet.push_back(static_cast<std::uint8_t>(length & 0xFFU));
  packet.push_back(static_cast<std::uint8_t>(length >> 8U));
  for (std::uint8_t b : stuffed) {
    packet.push_back(b);
  }
  const std::uint16_t crc = dynamixel_crc16(packet);
  packet.push_back(static_cast<std::uint8_t>(crc & 0xFFU));
  packet.push_back(static_cast<std::uint8_t>(crc >> 8U));
  return packet;
}

}  // namespace dxl_framing
}  // namespace swingspin::sim::wire
