// The Pololu Maestro serial protocol as pure functions over byte spans (no
// I/O). Source: Pololu Maestro Servo Controller User's Guide, document 0J40,
// section 5 "Serial Interface": 5.c "TTL Serial" / "Serial Protocols"
// (compact and Pololu protocols, the MSB rule for command and data bytes),
// 5.d "Cyclic Redundancy Check (CRC) Error Detection", 5.e "Serial Servo
// Commands"; the error bits of section 4.e "Errors"; the speed and
// acceleration units of section 4.b "Channel Settings".
//
// Framing (5.c): a command byte has its MSB set, a data byte carries 7 bits,
// so a 14-bit value goes as (v & 0x7F, (v >> 7) & 0x7F). Compact protocol:
// `cmd data...`. Pololu protocol: `0xAA device cmd&0x7F data...` (several
// Maestros on one line, each with its device number, default 12). With the
// Maestro's CRC enabled every packet ends with a CRC-7 over all of it (5.d).
// Replies carry no CRC.
//
// Execution context: every function here is noexcept and allocation-free
// (real-time safe) except describe_errors().
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace swingspin::drivers::maestro {

enum class Protocol : std::uint8_t {
  compact = 0,  ///< `cmd data...`: one Maestro on the line
  pololu = 1,   ///< `0xAA device cmd&0x7F data...`
};

/// How packets are framed on the line (must match the Maestro's serial
/// settings: the device number and "Enable CRC").
struct Framing {
  Protocol protocol = Protocol::compact;
  std::uint8_t device_number = 12;  ///< Pololu protocol only; 0..127
  bool crc = false;                 ///< append CRC-7 to every packet (5.d)
};

/// Command bytes of the compact protocol (5.e); the Pololu protocol sends
/// the same with the MSB cleared.
namespace command {
inline constexpr std::uint8_t kSetTarget = 0x84;
inline constexpr std::uint8_t kSetSpeed = 0x87;
inline constexpr std::uint8_t kSetAcceleration = 0x89;
inline constexpr std::uint8_t kGetPosition = 0x90;
inline constexpr std::uint8_t kGetMovingState = 0x93;      ///< Mini Maestro only
inline constexpr std::uint8_t kSetMultipleTargets = 0x9F;  ///< Mini Maestro only
inline constexpr std::uint8_t kGetErrors = 0xA1;
inline constexpr std::uint8_t kGoHome = 0xA2;
}  // namespace command

inline constexpr std::uint8_t kPololuStart = 0xAA;
inline constexpr std::uint8_t kDefaultDeviceNumber = 12;
/// The largest value two data bytes carry.
inline constexpr std::uint16_t kMax14Bit = 0x3FFF;
/// Channels of the largest Maestro (Mini Maestro 24: 0..23).
inline constexpr std::uint8_t kChannels = 24;
/// Acceleration limit range (4.b): 0..255, 0 = no limit.
inline constexpr std::uint16_t kMaxAcceleration = 255;
/// The longest encoding of a command with `data_bytes` data bytes after
/// its command byte: the Pololu protocol's header (AA, device number,
/// command) + the data + the CRC-7 byte (5.a, 5.d). The compact protocol
/// is two bytes shorter.
[[nodiscard]] constexpr std::size_t max_packet_bytes(std::size_t data_bytes) noexcept {
  return 3 + data_bytes + 1;
}
/// The longest packet: Set Multiple Targets of all 24 channels (count and
/// first channel, 24 targets of 2 bytes).
inline constexpr std::size_t kMaxPacketBytes = max_packet_bytes(2 + 2 * 24);
static_assert(kMaxPacketBytes == 54);

/// Reply lengths (5.e).
inline constexpr std::size_t kPositionReplyBytes = 2;
inline constexpr std::size_t kErrorsReplyBytes = 2;
inline constexpr std::size_t kMovingStateReplyBytes = 1;

/// CRC-7 of 5.d: polynomial x^7 + x^3 + 1 processed LSB first (the
/// manual's 0x91 constant), initial value 0, over every byte of the packet.
/// [AA 01 10 00] -> 0x6B.
[[nodiscard]] std::uint8_t crc7(std::span<const std::uint8_t> bytes) noexcept;

/// Pulse width (us) -> Maestro target (quarter-microseconds, rounded to the
/// nearest). nullopt for NaN, infinities, negative values and anything
/// above 14 bits (4095.75 us). 0 us is 0: "no pulses" (5.e Set Target).
[[nodiscard]] std::optional<std::uint16_t> quarter_us_from_us(double pulse_us) noexcept;
[[nodiscard]] constexpr double us_from_quarter_us(std::uint16_t quarter_us) noexcept {
  return static_cast<double>(quarter_us) / 4.0;
}

/// Speed and acceleration limits (4.b) from physical rates, at the default
/// 20 ms servo period: speed in (0.25 us)/(10 ms), acceleration in
/// (0.25 us)/(10 ms)/(80 ms); other periods scale the units (4.b), which
/// this driver does not model. Rounded up, so the Maestro's limit is never
/// below the rate (it is a backstop behind the planner's limits, never a
/// brake on a plan that respects them); at least 1, since 0 means no limit.
/// A rate beyond what the field can express (speed 16383, acceleration
/// 255) gives 0 (no limit): a lower limit would slow a valid plan. nullopt
/// for NaN, infinities and rates <= 0.
[[nodiscard]] std::optional<std::uint16_t> speed_from_us_per_s(double rate_us_s) noexcept;
[[nodiscard]] std::optional<std::uint16_t> acceleration_from_us_per_s2(double rate_us_s2) noexcept;

// --- encoders (5.e) -------------------------------------------------------
// Each writes one packet at the start of `out` and returns its length, or
// nullopt (out's contents then unspecified) when a value is out of range
// (a channel or device number above 127, a value above 14 bits, an
// acceleration above 255, a Set Multiple Targets past channel 23) or `out`
// is shorter than the packet.

/// Set Target `84 ch lo hi`: target in quarter-us, 0 = pulses off.
[[nodiscard]] std::optional<std::size_t> encode_set_target(const Framing& framing,
                                                           std::uint8_t channel,
                                                           std::uint16_t target_quarter_us,
                                                           std::span<std::uint8_t> out) noexcept;
/// Set Multiple Targets `9F n first lo hi ...` (Mini Maestro): targets of
/// channels first, first + 1, ...; 1..24 of them.
[[nodiscard]] std::optional<std::size_t> encode_set_multiple_targets(
    const Framing& framing, std::uint8_t first_channel,
    std::span<const std::uint16_t> targets_quarter_us, std::span<std::uint8_t> out) noexcept;
/// Set Speed `87 ch lo hi` (0 = no limit).
[[nodiscard]] std::optional<std::size_t> encode_set_speed(const Framing& framing,
                                                          std::uint8_t channel, std::uint16_t speed,
                                                          std::span<std::uint8_t> out) noexcept;
/// Set Acceleration `89 ch lo hi` (0..255, 0 = no limit).
[[nodiscard]] std::optional<std::size_t> encode_set_acceleration(
    const Framing& framing, std::uint8_t channel, std::uint16_t acceleration,
    std::span<std::uint8_t> out) noexcept;
/// Get Position `90 ch` -> 2 bytes (decode_position).
[[nodiscard]] std::optional<std::size_t> encode_get_position(const Framing& framing,
                                                             std::uint8_t channel,
                                                             std::span<std::uint8_t> out) noexcept;
/// Get Moving State `93` (Mini Maestro) -> 1 byte (decode_moving_state).
[[nodiscard]] std::optional<std::size_t> encode_get_moving_state(
    const Framing& framing, std::span<std::uint8_t> out) noexcept;
/// Get Errors `A1` -> 2 bytes (decode_errors); reading clears them.
[[nodiscard]] std::optional<std::size_t> encode_get_errors(const Framing& framing,
                                                           std::span<std::uint8_t> out) noexcept;
/// Go Home `A2`: every channel to its home position (or off), as the
/// Maestro's settings say.
[[nodiscard]] std::optional<std::size_t> encode_go_home(const Framing& framing,
                                                        std::span<std::uint8_t> out) noexcept;

// --- replies (5.e) --------------------------------------------------------

/// Get Position reply: the channel's current pulse in quarter-us, low byte
/// first. This is the Maestro's commanded pulse (after its speed and
/// acceleration ramps), not the servo's real position, which the Maestro
/// cannot see. nullopt above 14 bits (no target can get there: a reply
/// corrupted on the line).
[[nodiscard]] std::optional<std::uint16_t> decode_position(
    std::span<const std::uint8_t, kPositionReplyBytes> reply) noexcept;
/// Get Moving State reply: 0 (no servo moving) or 1; nullopt otherwise.
[[nodiscard]] std::optional<bool> decode_moving_state(std::uint8_t reply) noexcept;
/// Get Errors reply: the error bits, low byte first; nullopt when a bit
/// the manual does not define (9..15) is set.
[[nodiscard]] std::optional<std::uint16_t> decode_errors(
    std::span<const std::uint8_t, kErrorsReplyBytes> reply) noexcept;

// --- error bits (4.e) -----------------------------------------------------
namespace error_bit {
inline constexpr std::uint16_t kSerialSignal = 1U << 0U;
inline constexpr std::uint16_t kSerialOverrun = 1U << 1U;
inline constexpr std::uint16_t kSerialRxBufferFull = 1U << 2U;
inline constexpr std::uint16_t kSerialCrc = 1U << 3U;
inline constexpr std::uint16_t kSerialProtocol = 1U << 4U;
inline constexpr std::uint16_t kSerialTimeout = 1U << 5U;
inline constexpr std::uint16_t kScriptStack = 1U << 6U;
inline constexpr std::uint16_t kScriptCallStack = 1U << 7U;
inline constexpr std::uint16_t kScriptProgramCounter = 1U << 8U;
}  // namespace error_bit
inline constexpr std::uint16_t kDefinedErrorBits = 0x01FF;
/// Bits 0..4: bytes corrupted, lost or malformed on the line (the command
/// concerned was dropped by the Maestro), as opposed to the device's own
/// state (serial timeout, script errors).
inline constexpr std::uint16_t kLineErrorBits = 0x001F;

/// The manual's name of an error bit 0..8 ("serial CRC error"); empty for
/// other bits.
[[nodiscard]] std::string_view error_bit_name(unsigned bit) noexcept;
/// The names of the set bits, comma separated ("none" for 0), into `out`
/// (truncated to fit, always NUL-terminated when out is not empty).
/// Returns the length written, without the NUL.
std::size_t format_errors(std::uint16_t bits, std::span<char> out) noexcept;
/// Setup-time (allocates): as format_errors.
[[nodiscard]] std::string describe_errors(std::uint16_t bits);

}  // namespace swingspin::drivers::maestro
