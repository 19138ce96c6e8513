// Dynamixel Protocol 2.0 as pure functions over byte spans (no I/O).
// Source: ROBOTIS e-Manual, "DYNAMIXEL Protocol 2.0" (emanual.robotis.com,
// docs/en/dxl/protocol2): "Instruction Packet", "Status Packet", "Byte
// Stuffing", "CRC", and the instruction sections Ping, Read, Write, Reboot,
// Sync Read, Sync Write; and the X-series control table (e.g. the XM430-W350
// page, "Control Table of EEPROM/RAM Area").
//
// Packets:
//   instruction  FF FF FD 00 ID LEN_L LEN_H INST PARAM... CRC_L CRC_H
//   status       FF FF FD 00 ID LEN_L LEN_H 55 ERR PARAM... CRC_L CRC_H
// LEN counts the bytes after it (INST, ERR, parameters after stuffing, and
// the two CRC bytes). Byte stuffing: wherever FF FF FD occurs from INST to
// the last parameter, an FD is inserted after it (LEN grows). The CRC-16
// (polynomial 0x8005, initial 0, not reflected: CRC-16/BUYPASS, check
// value 0xFEE8) covers everything from the header to the last parameter,
// after stuffing. Multi-byte values are little-endian.
//
// Execution context: everything here is noexcept and allocation-free
// (real-time safe) except the describe_* functions.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace swingspin::drivers::dynamixel {

inline constexpr std::uint8_t kBroadcastId = 0xFE;
/// The largest id a servo can have (253 is reserved, 254 broadcast).
inline constexpr std::uint8_t kMaxId = 252;

namespace instruction {
inline constexpr std::uint8_t kPing = 0x01;
inline constexpr std::uint8_t kRead = 0x02;
inline constexpr std::uint8_t kWrite = 0x03;
inline constexpr std::uint8_t kRegWrite = 0x04;
inline constexpr std::uint8_t kAction = 0x05;
inline constexpr std::uint8_t kFactoryReset = 0x06;
inline constexpr std::uint8_t kReboot = 0x08;
inline constexpr std::uint8_t kClear = 0x10;
inline constexpr std::uint8_t kStatus = 0x55;  ///< the INST byte of a status packet
inline constexpr std::uint8_t kSyncRead = 0x82;
inline constexpr std::uint8_t kSyncWrite = 0x83;
inline constexpr std::uint8_t kFastSyncRead = 0x8A;
inline constexpr std::uint8_t kBulkRead = 0x92;
inline constexpr std::uint8_t kBulkWrite = 0x93;
}  // namespace instruction

/// Header, reserved byte, id and length: the bytes before INST.
inline constexpr std::size_t kPrefixBytes = 7;
/// The longest instruction packet with `params` parameter bytes: the
/// prefix, INST, the parameters with the most stuffing they can need (one
/// extra FD for every FF FF FD, which takes three bytes), and the CRC.
[[nodiscard]] constexpr std::size_t max_instruction_bytes(std::size_t params) noexcept {
  return kPrefixBytes + 1 + params + params / 3 + 2;
}
/// The shortest status packet (no parameters).
inline constexpr std::size_t kMinStatusBytes = 11;
/// Parameters of a Ping status: model number (2) and firmware version (1).
inline constexpr std::size_t kPingStatusParams = 3;

/// CRC-16 of the e-Manual's "CRC" section, continuing from `crc`.
[[nodiscard]] std::uint16_t crc16(std::span<const std::uint8_t> bytes,
                                  std::uint16_t crc = 0) noexcept;

/// Writes one instruction packet into a caller's buffer: the header, then
/// parameters (stuffed as they go), then finish() fills in LEN and the CRC.
/// Overflowing `out` makes finish() return nullopt.
class InstructionWriter {
 public:
  InstructionWriter(std::span<std::uint8_t> out, std::uint8_t id,
                    std::uint8_t instruction_byte) noexcept;
  void u8(std::uint8_t value) noexcept;
  void u16(std::uint16_t value) noexcept;
  void u32(std::uint32_t value) noexcept;
  /// The packet's length, or nullopt when it did not fit (or LEN would
  /// exceed 16 bits).
  [[nodiscard]] std::optional<std::size_t> finish() noexcept;

 private:
  void put(std::uint8_t byte) noexcept;
  std::span<std::uint8_t> out_;
  std::size_t size_ = 0;
  int ff_run_ = 0;  ///< consecutive FF parameter bytes, for stuffing
  bool ok_ = true;
};

// --- encoders ---------------------------------------------------------------
// Each writes one packet at the start of `out` and returns its length, or
// nullopt when an argument is invalid (an id above 252 where a single servo
// is addressed; an empty id list; data of the wrong size) or `out` is too
// short.

/// Ping (0x01); `id` may be the broadcast id.
[[nodiscard]] std::optional<std::size_t> encode_ping(std::uint8_t id,
                                                     std::span<std::uint8_t> out) noexcept;
/// Read (0x02) `length` bytes from `address`.
[[nodiscard]] std::optional<std::size_t> encode_read(std::uint8_t id, std::uint16_t address,
                                                     std::uint16_t length,
                                                     std::span<std::uint8_t> out) noexcept;
/// Write (0x03) `data` at `address`; `id` may be the broadcast id.
[[nodiscard]] std::optional<std::size_t> encode_write(std::uint8_t id, std::uint16_t address,
                                                      std::span<const std::uint8_t> data,
                                                      std::span<std::uint8_t> out) noexcept;
/// Sync Read (0x82): `length` bytes at `address` from each id, which answer
/// one status packet each, in this order.
[[nodiscard]] std::optional<std::size_t> encode_sync_read(std::uint16_t address,
                                                          std::uint16_t length,
                                                          std::span<const std::uint8_t> ids,
                                                          std::span<std::uint8_t> out) noexcept;
/// Sync Write (0x83): `length` bytes at `address` to each id; `data` holds
/// ids.size() * length bytes, id by id. No status packet comes back.
[[nodiscard]] std::optional<std::size_t> encode_sync_write(std::uint16_t address,
                                                           std::uint16_t length,
                                                           std::span<const std::uint8_t> ids,
                                                           std::span<const std::uint8_t> data,
                                                           std::span<std::uint8_t> out) noexcept;
/// Reboot (0x08).
[[nodiscard]] std::optional<std::size_t> encode_reboot(std::uint8_t id,
                                                       std::span<std::uint8_t> out) noexcept;

// --- status packets -------------------------------------------------------

/// The ERR byte: bit 7 alert (the device has a hardware error: read
/// Hardware Error Status), bits 0..6 an error number.
inline constexpr std::uint8_t kAlertBit = 0x80;
namespace status_error {
inline constexpr std::uint8_t kResultFail = 1;
inline constexpr std::uint8_t kInstruction = 2;
inline constexpr std::uint8_t kCrc = 3;
inline constexpr std::uint8_t kDataRange = 4;
inline constexpr std::uint8_t kDataLength = 5;
inline constexpr std::uint8_t kDataLimit = 6;
inline constexpr std::uint8_t kAccess = 7;
}  // namespace status_error

/// The e-Manual's name of an error number ("data range error"); "unknown
/// error" for numbers it does not define, "none" for 0.
[[nodiscard]] std::string_view status_error_name(std::uint8_t number) noexcept;

/// One decoded status packet. `params` are unstuffed and point into the
/// parser that produced it: valid until the parser's next call.
struct StatusPacket {
  std::uint8_t id = 0;
  std::uint8_t error = 0;  ///< the ERR byte
  std::span<const std::uint8_t> params;
  [[nodiscard]] bool alert() const noexcept { return (error & kAlertBit) != 0; }
  [[nodiscard]] std::uint8_t error_number() const noexcept {
    return static_cast<std::uint8_t>(error & 0x7FU);
  }
};

/// Why the parser threw a candidate packet away.
enum class Rejection : std::uint8_t {
  none = 0,
  bad_length = 1,    ///< LEN too small for a packet of its kind
  too_long = 2,      ///< LEN beyond what this parser accepts (kMaxLength)
  bad_crc = 3,       ///< CRC mismatch
  bad_stuffing = 4,  ///< FF FF FD inside the packet not followed by the stuffed FD
  bad_id = 5,        ///< a status from an id no servo can have (253..255)
};

/// An incremental status-packet parser. Feed it bytes as they arrive
/// (append), then take packets (next) until it has none. It finds the
/// header anywhere (garbage before it is discarded and counted), checks LEN,
/// CRC and stuffing, and on any failure drops one byte and searches again
/// from there, so a corrupted packet never hides a good one that follows.
/// Instruction packets (an adapter's echo of what was sent) are skipped.
class StatusParser {
 public:
  /// The largest LEN accepted (a status of up to ~248 parameter bytes).
  static constexpr std::size_t kMaxLength = 256;
  static constexpr std::size_t kCapacity = 2 * (kPrefixBytes + kMaxLength);

  /// Appends received bytes. If they do not fit, the oldest bytes are
  /// discarded (counted) to make room.
  void append(std::span<const std::uint8_t> bytes) noexcept;
  /// The next complete, valid status packet, or nullopt when the bytes so
  /// far hold none.
  [[nodiscard]] std::optional<StatusPacket> next() noexcept;
  /// At least this many more bytes are needed before next() can give a
  /// packet (>= 1): read this many and no more, so a reader never waits for
  /// bytes that are not coming.
  [[nodiscard]] std::size_t min_bytes_needed() const noexcept;
  /// Forgets buffered bytes (not the counters).
  void reset() noexcept { size_ = 0; }

  [[nodiscard]] std::size_t buffered() const noexcept { return size_; }
  [[nodiscard]] std::uint64_t discarded_bytes() const noexcept { return discarded_; }
  [[nodiscard]] std::uint64_t rejected_packets() const noexcept { return rejected_; }
  /// The rejected packets whose CRC did not match (line noise).
  [[nodiscard]] std::uint64_t crc_rejected_packets() const noexcept { return crc_rejected_; }
  [[nodiscard]] std::uint64_t skipped_instructions() const noexcept { return skipped_; }
  [[nodiscard]] Rejection last_rejection() const noexcept { return last_rejection_; }

 private:
  void drop(std::size_t n) noexcept;
  void reject(Rejection why) noexcept;
  /// Discards bytes before the first (possible) header.
  void sync_to_header() noexcept;

  std::array<std::uint8_t, kCapacity> buf_{};
  std::size_t size_ = 0;
  std::array<std::uint8_t, kMaxLength> unstuffed_{};
  std::uint64_t discarded_ = 0;
  std::uint64_t rejected_ = 0;
  std::uint64_t crc_rejected_ = 0;
  std::uint64_t skipped_ = 0;
  Rejection last_rejection_ = Rejection::none;
};

/// Little-endian readers for status parameters (precondition: enough
/// bytes).
[[nodiscard]] inline std::uint16_t le16(std::span<const std::uint8_t> p) noexcept {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8U));
}
[[nodiscard]] inline std::uint32_t le32(std::span<const std::uint8_t> p) noexcept {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8U) |
         (static_cast<std::uint32_t>(p[2]) << 16U) | (static_cast<std::uint32_t>(p[3]) << 24U);
}

// --- X-series control table (e-Manual, e.g. XM430-W350) ----------------------
namespace xseries {
inline constexpr std::uint16_t kModelNumber = 0;            ///< 2 bytes
inline constexpr std::uint16_t kId = 7;                     ///< 1
inline constexpr std::uint16_t kBaudRate = 8;               ///< 1: 1 = 57600 (default), 3 = 1M
inline constexpr std::uint16_t kReturnDelayTime = 9;        ///< 1: 2 us units, default 250
inline constexpr std::uint16_t kOperatingMode = 11;         ///< 1: 3 = position control
inline constexpr std::uint16_t kMaxPositionLimit = 48;      ///< 4
inline constexpr std::uint16_t kMinPositionLimit = 52;      ///< 4
inline constexpr std::uint16_t kTorqueEnable = 64;          ///< 1
inline constexpr std::uint16_t kLed = 65;                   ///< 1
inline constexpr std::uint16_t kStatusReturnLevel = 68;     ///< 1: 0 ping only, 1 + read, 2 all
inline constexpr std::uint16_t kHardwareErrorStatus = 70;   ///< 1
inline constexpr std::uint16_t kProfileAcceleration = 108;  ///< 4
inline constexpr std::uint16_t kProfileVelocity = 112;      ///< 4
inline constexpr std::uint16_t kGoalPosition = 116;         ///< 4
inline constexpr std::uint16_t kMoving = 122;               ///< 1
inline constexpr std::uint16_t kPresentPosition = 132;      ///< 4, signed

inline constexpr std::uint8_t kPositionControlMode = 3;
/// Counts per turn in position mode (0..4095, 2048 centre).
inline constexpr int kCountsPerTurn = 4096;

/// Hardware Error Status bits.
inline constexpr std::uint8_t kInputVoltageError = 1U << 0U;
inline constexpr std::uint8_t kOverheatingError = 1U << 2U;
inline constexpr std::uint8_t kMotorEncoderError = 1U << 3U;
inline constexpr std::uint8_t kElectricalShockError = 1U << 4U;
inline constexpr std::uint8_t kOverloadError = 1U << 5U;

/// The e-Manual's name of a Hardware Error Status bit ("overheating
/// error"); empty for undefined bits.
[[nodiscard]] std::string_view hardware_error_bit_name(unsigned bit) noexcept;
/// The names of the set bits, comma separated ("none" for 0), into `out`
/// (truncated to fit, NUL-terminated when out is not empty). Returns the
/// length written, without the NUL.
std::size_t format_hardware_errors(std::uint8_t bits, std::span<char> out) noexcept;
/// Setup-time (allocates): as format_hardware_errors.
[[nodiscard]] std::string describe_hardware_errors(std::uint8_t bits);
/// The e-Manual's name of an operating mode ("position control").
[[nodiscard]] std::string_view operating_mode_name(std::uint8_t mode) noexcept;
}  // namespace xseries

}  // namespace swingspin::drivers::dynamixel
