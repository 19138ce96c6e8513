// Protocol 2.0 framing for the simulated Dynamixel (an internal header of
// sim/src/wire): finding instruction packets in the received bytes and
// building status packets. ROBOTIS e-Manual, "DYNAMIXEL Protocol 2.0":
// Instruction Packet, Status Packet, Byte Stuffing, CRC.
//
// Written from the e-Manual independently of the driver's codec
// (drivers/dynamixel_protocol), so the two check each other.
//
// Threading: a parser has one owner. Allocates (not for a control tick).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace swingspin::sim::wire::dxl_framing {

inline constexpr std::uint8_t kBroadcastId = 0xFE;
inline constexpr std::uint8_t kStatusInstruction = 0x55;
/// Header FF FF FD, reserved 00, id, two length bytes.
inline constexpr std::size_t kPrefixSize = 7;
/// The longest length field accepted; a longer one is taken for garbage.
inline constexpr std::size_t kMaxLength = 1024;

/// A whole, CRC-checked instruction packet.
struct Packet {
  std::uint8_t id = 0;
  std::uint8_t instruction = 0;
  std::vector<std::uint8_t> params;  ///< unstuffed
  std::vector<std::uint8_t> raw;     ///< as received (header .. CRC)
};

/// What the parser found.
struct Found {
  enum class Kind : std::uint8_t { packet, crc_error };
  Kind kind = Kind::packet;
  /// For crc_error only id and instruction are meaningful (from the
  /// damaged packet).
  Packet packet;
};

class PacketParser {
 public:
  void push(std::uint8_t byte) { rx_.push_back(byte); }
  [[nodiscard]] bool empty() const noexcept { return rx_.empty(); }
  /// The next packet or CRC failure in what has been pushed; nullopt when
  /// more bytes are needed. Bytes before a header are discarded (counted).
  /// After a CRC failure the search resumes one byte after its header, so
  /// a good packet hidden behind a corrupted length is still found.
  std::optional<Found> next();
  /// The line went quiet inside a packet: drop its first byte so that the
  /// search looks for a header behind it.
  void drop_one();
  /// Bytes discarded since the last call (garbage, resynchronisation).
  std::size_t take_discarded() noexcept;

 private:
  std::vector<std::uint8_t> rx_;
  std::size_t discarded_ = 0;
};

/// A status packet: header, id, length, 0x55, error, params stuffed, CRC.
std::vector<std::uint8_t> status_packet(std::uint8_t id, std::uint8_t error,
                                        std::span<const std::uint8_t> params);

}  // namespace swingspin::sim::wire::dxl_framing
