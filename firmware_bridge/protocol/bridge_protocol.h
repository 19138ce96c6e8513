// The firmware bridge's wire protocol: the one definition shared by the AVR
// firmware (firmware_bridge/src) and the host driver (drivers/src/bridge*).
// PROTOCOL.md (next to this folder) documents every byte with examples.
//
// Written in the subset both compilers accept: avr-g++ 5.4 (C++14 at most,
// no libstdc++: C headers only, no std::, no exceptions, no new) and the
// host's C++20 with the project's strict warnings. Everything here is a pure
// function over caller-owned buffers: no allocation, no globals, no I/O,
// bounded time, safe in an interrupt-free main loop and on the host's
// control tick alike.
//
// Framing (PROTOCOL.md, "Framing"): a frame is
//   COBS( version | type | seq | payload... | crc16_lo | crc16_hi ) 0x00
// COBS (Cheshire and Baker, "Consistent Overhead Byte Stuffing", IEEE/ACM
// Trans. Networking 7(2), 1999) removes every 0x00 from the body so 0x00
// marks the end of a frame unambiguously; a receiver resynchronises at the
// next 0x00 after any garbage. The CRC is CRC-16/CCITT-FALSE (poly 0x1021,
// init 0xFFFF, not reflected, no final xor; check value 0x29B1 over
// "123456789") over version, type, seq and payload, sent little-endian.
// All multi-byte fields are little-endian.
#ifndef SWINGSPIN_BRIDGE_PROTOCOL_H
#define SWINGSPIN_BRIDGE_PROTOCOL_H

#include <stddef.h>  // NOLINT(modernize-deprecated-headers): shared with avr-g++
#include <stdint.h>  // NOLINT(modernize-deprecated-headers)

namespace swingspin {
namespace bridge {

// --- sizes and fixed facts -----------------------------------------------

/// The protocol version carried in every frame; a receiver drops frames of
/// any other version (counted as bad messages).
constexpr uint8_t kProtocolVersion = 1;
constexpr uint8_t kHeaderSize = 3;  ///< version, type, seq
constexpr uint8_t kCrcSize = 2;
constexpr uint8_t kMaxPayload = 56;
/// The largest decoded frame (header + payload + CRC).
constexpr uint8_t kMaxFrame = kHeaderSize + kMaxPayload + kCrcSize;
constexpr uint8_t kMinFrame = kHeaderSize + kCrcSize;
/// The largest COBS-encoded frame without its 0x00 delimiter (one code
/// byte of overhead: frames are shorter than 254 bytes).
constexpr uint8_t kMaxEncoded = kMaxFrame + 1;
/// The largest frame on the wire, delimiter included.
constexpr uint8_t kMaxWire = kMaxEncoded + 1;
constexpr uint8_t kDelimiter = 0x00;

/// Servo pulses are in ticks of 0.5 us (Timer1 at 16 MHz / 8).
constexpr uint16_t kTickNs = 500;
constexpr uint8_t kMaxChannels = 16;
/// Bounds every pulse limit must lie within: 500..2500 us.
constexpr uint16_t kAbsMinTicks = 1000;
constexpr uint16_t kAbsMaxTicks = 5000;
/// Firmware defaults for every channel: 1000..2000 us.
constexpr uint16_t kDefaultMinTicks = 2000;
constexpr uint16_t kDefaultMaxTicks = 4000;
/// Frame period bounds (333 Hz .. about 41.7 Hz) and default (50 Hz).
constexpr uint16_t kMinFrameUs = 3000;
constexpr uint16_t kMaxFrameUs = 24000;
constexpr uint16_t kDefaultFrameUs = 20000;
/// A frame must be at least this much longer than every channel's maximum
/// pulse (the firmware's time to start the next frame).
constexpr uint16_t kFrameMarginUs = 500;
/// Heartbeat timeout bounds and default.
constexpr uint16_t kMinHeartbeatMs = 20;
constexpr uint16_t kMaxHeartbeatMs = 5000;
constexpr uint16_t kDefaultHeartbeatMs = 250;
/// IMU sample period bounds and default (100 Hz).
constexpr uint8_t kMinImuPeriodMs = 2;
constexpr uint8_t kMaxImuPeriodMs = 100;
constexpr uint8_t kDefaultImuPeriodMs = 10;
/// The MPU-6050 ranges the firmware configures (RM-MPU-6000A-00 rev 4.2,
/// sections 4.4 and 4.5: GYRO_CONFIG FS_SEL = 1, ACCEL_CONFIG AFS_SEL = 1).
constexpr uint16_t kAccelLsbPerG = 8192;     ///< +-4 g
constexpr uint16_t kGyroLsbPerDpsX10 = 655;  ///< +-500 deg/s: 65.5 LSB per deg/s
/// The payload of WatchdogSelftest must be this value ("WDOG").
constexpr uint32_t kWatchdogSelftestMagic = 0x474F4457UL;

// --- message types ---------------------------------------------------------

/// Host -> device commands (0x01..0x7F) and device -> host messages
/// (0x80..0xFF). Stable numbers.
namespace msg {
constexpr uint8_t kHelloRequest = 0x01;      ///< empty -> Hello
constexpr uint8_t kSetPulses = 0x02;         ///< SetPulses -> Ack
constexpr uint8_t kSetLimits = 0x03;         ///< SetLimits -> Ack
constexpr uint8_t kSetConfig = 0x04;         ///< Config -> Ack
constexpr uint8_t kHeartbeat = 0x05;         ///< empty -> no reply
constexpr uint8_t kEstop = 0x06;             ///< empty -> Ack
constexpr uint8_t kClear = 0x07;             ///< Clear -> Ack
constexpr uint8_t kGetStatus = 0x08;         ///< empty -> Status
constexpr uint8_t kOutputsOff = 0x09;        ///< empty -> Ack
constexpr uint8_t kWatchdogSelftest = 0x7E;  ///< magic -> Ack, then a watchdog reset
constexpr uint8_t kHello = 0x81;
constexpr uint8_t kAck = 0x82;
constexpr uint8_t kStatus = 0x83;
constexpr uint8_t kImuSample = 0x84;
}  // namespace msg

/// Ack result codes (stable numbers).
namespace result {
constexpr uint8_t kOk = 0;
constexpr uint8_t kClamped = 1;          ///< applied, with a value clamped to its limits
constexpr uint8_t kBadLength = 2;        ///< payload length wrong for the type
constexpr uint8_t kBadChannel = 3;       ///< channel beyond the board's count
constexpr uint8_t kBadValue = 4;         ///< a field outside its documented range
constexpr uint8_t kRefusedEstop = 5;     ///< e-stop latched: clear it first
constexpr uint8_t kRefusedFailsafe = 6;  ///< failsafe latched: clear it first
constexpr uint8_t kUnknownType = 7;
/// A stop command (Estop, OutputsOff) with a payload: acted on all the same
/// (a stop is never dropped), the wrong length counted (firmware 1.1).
constexpr uint8_t kStoppedBadLength = 8;
}  // namespace result

/// Status flags (Status::flags bits).
namespace flag {
constexpr uint8_t kOutputsOn = 0x01;       ///< at least one channel pulsing
constexpr uint8_t kFailsafeActive = 0x02;  ///< latched until Clear
constexpr uint8_t kEstopLatched = 0x04;    ///< latched until Clear
constexpr uint8_t kImuOk = 0x08;           ///< the IMU answers and streams
constexpr uint8_t kImuStreaming = 0x10;    ///< the host asked for the stream
constexpr uint8_t kFailsafeArmed = 0x20;   ///< heartbeat watched (outputs on)
}  // namespace flag

/// Why the failsafe is active (Status::failsafe_reason).
namespace failsafe {
constexpr uint8_t kNone = 0;
constexpr uint8_t kHeartbeatTimeout = 1;
constexpr uint8_t kWatchdogReset = 2;  ///< the firmware was reset by its watchdog
}  // namespace failsafe

/// What the outputs do when the failsafe trips (Config::safe_state).
namespace safe_state {
constexpr uint8_t kHold = 0;  ///< keep pulsing the last command
constexpr uint8_t kOff = 1;   ///< stop pulses (at the end of the frame)
}  // namespace safe_state

/// Clear::what bits.
namespace clear {
constexpr uint8_t kFailsafe = 0x01;
constexpr uint8_t kEstop = 0x02;
}  // namespace clear

/// Status::imu_state values.
namespace imu_state {
constexpr uint8_t kProbing = 0;
constexpr uint8_t kConfiguring = 1;
constexpr uint8_t kRunning = 2;
constexpr uint8_t kMissing = 3;  ///< no ACK, or transfers failing
constexpr uint8_t kWrongId = 4;  ///< WHO_AM_I was not 0x68
}  // namespace imu_state

/// Hello::mcu values.
namespace mcu {
constexpr uint8_t kAtmega328p = 1;
constexpr uint8_t kAtmega2560 = 2;
}  // namespace mcu

/// Hello::reset_cause bits (the AVR's MCUSR, ATmega328P datasheet
/// DS40002061B section 10.9.1; the 2560 adds JTRF).
namespace reset_cause {
constexpr uint8_t kPowerOn = 0x01;   ///< PORF
constexpr uint8_t kExternal = 0x02;  ///< EXTRF
constexpr uint8_t kBrownOut = 0x04;  ///< BORF
constexpr uint8_t kWatchdog = 0x08;  ///< WDRF
constexpr uint8_t kJtag = 0x10;      ///< JTRF
}  // namespace reset_cause

// --- checksums and byte stuffing -----------------------------------------

/// CRC-16/CCITT-FALSE of `len` bytes (init 0xFFFF). crc16_update continues
/// a running CRC by one byte.
uint16_t crc16_update(uint16_t crc, uint8_t byte);
uint16_t crc16_ccitt_false(const uint8_t* data, size_t len);

/// COBS-encodes `len` bytes of `src` into `dst` (no delimiter). Returns the
/// encoded length, or 0 when `cap` is smaller than the worst case
/// (len + len / 254 + 1). `src` and `dst` must not overlap.
size_t cobs_encode(const uint8_t* src, size_t len, uint8_t* dst, size_t cap);
/// Decodes one COBS block (without its delimiter). Returns the decoded
/// length and sets *ok; *ok is false (and the return 0) when the block is
/// malformed (a 0x00 inside it, a code byte pointing past its end) or does
/// not fit in `cap`. `src` and `dst` must not overlap.
size_t cobs_decode(const uint8_t* src, size_t len, uint8_t* dst, size_t cap, bool* ok);

// --- frames ------------------------------------------------------------------

/// A decoded, CRC-checked frame.
struct Frame {
  uint8_t type;
  uint8_t seq;
  uint8_t len;  ///< payload bytes
  uint8_t payload[kMaxPayload];
};

/// Builds the wire bytes of a frame: COBS body and the 0x00 delimiter.
/// Returns the number of bytes written (at most kMaxWire), or 0 when `len`
/// > kMaxPayload or the frame does not fit in `cap`.
size_t encode_frame(uint8_t type, uint8_t seq, const uint8_t* payload, size_t len, uint8_t* out,
                    size_t cap);

/// What a receiver made of the bytes so far.
enum class RxEvent : uint8_t {
  none = 0,       ///< nothing complete yet (or an empty frame: 0x00 0x00)
  frame = 1,      ///< a valid frame is in *out
  oversize = 2,   ///< more than kMaxEncoded bytes before a delimiter
  bad_cobs = 3,   ///< the COBS block is malformed
  too_short = 4,  ///< decoded to fewer than kMinFrame bytes
  bad_crc = 5,    ///< the CRC does not match
  bad_version = 6,
};

/// Decodes one encoded frame (the bytes before a delimiter) into *out.
/// Returns RxEvent::frame, or the reason it was dropped.
RxEvent decode_frame(const uint8_t* encoded, size_t len, Frame* out);

/// Accumulates received bytes and decodes a frame at each delimiter. Bytes
/// after an oversize frame are discarded up to the next delimiter. Holds
/// kMaxEncoded bytes; no allocation.
class FrameReceiver {
 public:
  FrameReceiver() : len_(0), overflow_(false) {}
  /// Feeds one byte; returns what completed with it (*out is written only
  /// for RxEvent::frame).
  RxEvent push(uint8_t byte, Frame* out);
  /// Forgets a partial frame.
  void reset() {
    len_ = 0;
    overflow_ = false;
  }

 private:
  uint8_t buf_[kMaxEncoded];
  uint8_t len_;
  bool overflow_;
};

// --- little-endian fields ----------------------------------------------------

inline void put_u16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v & 0xFFU);
  p[1] = static_cast<uint8_t>(v >> 8);
}
inline void put_u32(uint8_t* p, uint32_t v) {
  p[0] = static_cast<uint8_t>(v & 0xFFU);
  p[1] = static_cast<uint8_t>((v >> 8) & 0xFFU);
  p[2] = static_cast<uint8_t>((v >> 16) & 0xFFU);
  p[3] = static_cast<uint8_t>(v >> 24);
}
inline uint16_t get_u16(const uint8_t* p) {
  return static_cast<uint16_t>(p[0] | static_cast<uint16_t>(p[1] << 8));
}
inline uint32_t get_u32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
         (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}
inline int16_t get_i16(const uint8_t* p) {
  const uint16_t u = get_u16(p);
  return u >= 0x8000U ? static_cast<int16_t>(static_cast<int32_t>(u) - 65536L)
                      : static_cast<int16_t>(u);
}
inline void put_i16(uint8_t* p, int16_t v) {
  put_u16(p, static_cast<uint16_t>(v));
}

// --- messages ------------------------------------------------------------
// Each message has a pack_* (writes the payload, returns its length; the
// buffer must hold kMaxPayload) and a parse_* (checks the frame's type and
// exact payload length and, where noted, the value ranges a receiver can
// check without knowing the board; returns false on any mismatch).

/// SetPulses: channels first .. first + count - 1 get ticks[0 .. count-1].
/// ticks 0 stops that channel's pulses; any other value is clamped to the
/// channel's limits. Payload: first u8, count u8 (1..kMaxChannels), then
/// count x u16. (Whether the channels exist is the firmware's check.)
struct SetPulses {
  uint8_t first;
  uint8_t count;
  uint16_t ticks[kMaxChannels];
};
uint8_t pack_set_pulses(const SetPulses& m, uint8_t* payload);
bool parse_set_pulses(const Frame& f, SetPulses* m);

/// SetLimits: one channel's pulse range, kAbsMinTicks <= min < max <=
/// kAbsMaxTicks. Payload: channel u8, min u16, max u16.
struct SetLimits {
  uint8_t channel;
  uint16_t min_ticks;
  uint16_t max_ticks;
};
uint8_t pack_set_limits(const SetLimits& m, uint8_t* payload);
bool parse_set_limits(const Frame& f, SetLimits* m);

/// SetConfig: frame period, heartbeat timeout, safe state, IMU stream.
/// Payload: frame_us u16, heartbeat_ms u16, safe_state u8, imu_stream u8
/// (0 or 1), imu_period_ms u8. Ranges as the k*Min/k*Max constants.
struct Config {
  uint16_t frame_us;
  uint16_t heartbeat_ms;
  uint8_t safe_state;
  uint8_t imu_stream;
  uint8_t imu_period_ms;
};
Config default_config();
uint8_t pack_config(const Config& m, uint8_t* payload);
/// Also checks every range (false when any field is outside it).
bool parse_config(const Frame& f, Config* m);

/// Clear: what to clear (clear::kFailsafe | clear::kEstop, at least one).
uint8_t pack_clear(uint8_t what, uint8_t* payload);
bool parse_clear(const Frame& f, uint8_t* what);

uint8_t pack_watchdog_selftest(uint8_t* payload);
/// True only for the exact magic.
bool parse_watchdog_selftest(const Frame& f);

/// Hello: who the firmware is, and why it last reset.
struct Hello {
  uint8_t protocol_version;
  uint8_t fw_major;
  uint8_t fw_minor;
  uint8_t mcu;
  uint8_t channels;
  uint8_t reset_cause;
  uint16_t tick_ns;
  uint16_t accel_lsb_per_g;
  uint16_t gyro_lsb_per_dps_x10;
};
uint8_t pack_hello(const Hello& m, uint8_t* payload);
bool parse_hello(const Frame& f, Hello* m);

/// Ack: the command (type, seq) and its result.
struct Ack {
  uint8_t type;
  uint8_t seq;
  uint8_t result;
};
uint8_t pack_ack(const Ack& m, uint8_t* payload);
bool parse_ack(const Frame& f, Ack* m);

/// Status: state and fault counters. Counters are free-running modulo
/// 2^16 from the last reset (a host takes differences).
struct Status {
  uint8_t flags;
  uint8_t failsafe_reason;
  uint8_t imu_state;
  uint8_t reset_cause;
  uint32_t uptime_ms;
  uint16_t heartbeat_age_ms;  ///< since the last valid frame, saturating
  uint16_t channels_on;       ///< bit i: channel i pulsing
  uint16_t rx_frames;         ///< valid frames received
  uint16_t crc_errors;
  uint16_t framing_errors;  ///< oversize, malformed COBS, too short
  uint16_t bad_messages;    ///< wrong version, unknown type, bad length
  uint16_t uart_overruns;   ///< hardware overrun or receive ring full
  uint16_t uart_frame_errors;
  uint16_t seq_gaps;    ///< host frames missing by their sequence numbers
  uint16_t tx_dropped;  ///< frames not sent: transmit ring full
  uint16_t i2c_errors;  ///< NACKs and bus errors
  uint16_t i2c_timeouts;
  uint16_t imu_samples;
  uint16_t clamped;     ///< pulse commands clamped to limits
  uint16_t late_edges;  ///< servo edges the scheduler reached late
};
uint8_t pack_status(const Status& m, uint8_t* payload);
bool parse_status(const Frame& f, Status* m);

/// ImuSample: one MPU-6050 burst (ACCEL_XOUT_H .. GYRO_ZOUT_L, RM section
/// 4.17-4.19, in register order) with the MCU time the burst read started.
struct ImuSample {
  uint32_t t_us;   ///< MCU microseconds, wraps at 2^32
  uint16_t index;  ///< sample counter, wraps
  int16_t accel[3];
  int16_t temp;
  int16_t gyro[3];
};
uint8_t pack_imu_sample(const ImuSample& m, uint8_t* payload);
bool parse_imu_sample(const Frame& f, ImuSample* m);

}  // namespace bridge
}  // namespace swingspin

#endif  // SWINGSPIN_BRIDGE_PROTOCOL_H
