// MaestroDevice: a simulated Pololu Maestro servo controller on the wire,
// byte for byte as the Pololu Maestro Servo Controller User's Guide
// (document 0J40) defines its serial interface:
//  - 5.c command protocols: compact (command byte, data bytes), Pololu
//    (0xAA, device number, command with its MSB cleared, data) and Mini SSC
//    (0xFF, servo number, 8-bit target), mixed freely on one line;
//  - 5.d the optional 7-bit CRC (polynomial 0x91, bits LSB first) after
//    every packet except Mini SSC; a bad CRC is never acted on;
//  - 5.e servo commands: Set Target (quarter-microseconds; 0 = pulses off),
//    Set Multiple Targets (Mini Maestro), Set Speed (0.25 us / 10 ms),
//    Set Acceleration (0.25 us / 10 ms / 80 ms), Set PWM (Mini Maestro;
//    accepted, no effect here), Get Position (the pulse being sent, ramped
//    by the speed and acceleration limits: not where the servo is), Get
//    Moving State (the guide: Mini Maestro; answered on the Micro too,
//    without the Micro firmware's bug), Get Errors (2 bytes little-endian;
//    reading clears), Go Home;
//  - 5.f script commands: Stop Script, Restart Script (accepted: there is
//    no script), Get Script Status (always stopped);
//  - 4.e errors: serial protocol error (bit 4: a data byte where a command
//    byte belongs, an unknown command, a packet cut short by another
//    command byte, a channel number the device does not have), CRC error
//    (bit 3), serial timeout (bit 5, when configured). As the guide says,
//    every error also sends all channels to their home (factory setting:
//    pulses off). The serial signal, overrun and RX-buffer errors (bits
//    0..2) come from UART hardware that a pty does not have: never set.
//
// The pulse ramp. A real Maestro updates each channel's pulse every 10 ms:
// with a speed limit s it moves by at most s quarter-microseconds an
// update; with an acceleration limit a the speed changes by at most a/8
// quarter-microseconds per update per update (the guide's units), braking
// so as to stop at the target; neither limit applies to the first target
// after pulses were off (the Maestro does not know where the servo is).
// With speed and acceleration both 0 a new target is the position at once
// (guide 5.e, Set Speed), so Get Position shows it before the next update.
// Pololu publishes the units, not the firmware's arithmetic: this is a
// trapezoid in those units, checked against them, not a bit-exact copy.
//
// The physical servo follows the ramped pulse, as on the real board:
// channels map to the rig's joints whose servos are hobby servos (bus
// maestro or bridge_pwm) by ServoMapping::channel; the pulse (us) is the
// joint's servo units on the SimServoBus. Channels not in the rig are
// accepted and ramped and answer Get Position like any other; they move
// nothing. A stalled joint (set_stalled) stops moving; the Maestro cannot
// know (hobby servos give no feedback) and answers as if nothing happened.
//
// Not modelled: channels as digital outputs or inputs, scripts, the USB
// control transfers, the UART errors, the servo period (pulses are not
// generated, only their widths).
//
// Threading: as WireDevice (the wire server's thread; other threads inside
// WireServer::with_rig). create() is setup-time; the rest may allocate
// (replies, the command log) and is not for a control tick.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "swingspin/core/result.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/sim/sim_servo_bus.hpp"
#include "swingspin/sim/wire/faults.hpp"
#include "swingspin/sim/wire/wire_device.hpp"

namespace swingspin::sim::wire {

/// The Maestro's error register bits (0J40 section 4.e).
namespace maestro_error {
inline constexpr std::uint16_t kSerialSignal = 1U << 0U;
inline constexpr std::uint16_t kSerialOverrun = 1U << 1U;
inline constexpr std::uint16_t kSerialRxBufferFull = 1U << 2U;
inline constexpr std::uint16_t kSerialCrc = 1U << 3U;
inline constexpr std::uint16_t kSerialProtocol = 1U << 4U;
inline constexpr std::uint16_t kSerialTimeout = 1U << 5U;
}  // namespace maestro_error

/// CRC-7 of 0J40 section 5.d: polynomial 0x91, bits taken LSB first, from
/// 0; the result is the byte to append (MSB clear). [AA 01 10 00] -> 0x6B.
std::uint8_t maestro_crc7(std::span<const std::uint8_t> bytes) noexcept;

/// Where Go Home and every error send a channel (the guide's "home" per
/// channel): pulses off (the factory setting), left as it is ("ignore"),
/// or a pulse (reached under the speed and acceleration limits).
struct MaestroHome {
  enum class Mode : std::uint8_t { off, ignore, pulse };
  Mode mode = Mode::off;
  double pulse_us = 1500.0;
};

struct MaestroChannelConfig {
  /// Targets are clamped to [min_us, max_us] as the Maestro clamps them
  /// (factory 992..2000 us).
  double min_us = 992.0;
  double max_us = 2000.0;
  MaestroHome home;
};

struct MaestroDeviceConfig {
  /// 6 (Micro Maestro), 12, 18 or 24 (Mini Maestro). Set Multiple Targets
  /// and Set PWM exist on the Mini Maestros only (an unknown command on the
  /// Micro).
  int channel_count = 12;
  /// The TTL line's rate (the guide: 300..200000). On the USB command port
  /// the baud does not matter; it still sets the modelled wire time.
  int baud = 115200;
  /// Pololu protocol device number, 0..127 (factory 12).
  int device_number = 12;
  /// Mini SSC: servo numbers offset .. offset + channel_count - 1 are
  /// this device's (factory 0); 0..254.
  int mini_ssc_offset = 0;
  /// Mini SSC 8-bit targets: 127 is neutral_us, 0 and 254 are neutral_us
  /// -+ range_us (factory 1500 and 476.25 us).
  double neutral_us = 1500.0;
  double range_us = 476.25;
  /// "Enable CRC" (factory off).
  bool crc = false;
  /// Serial mode "UART, detect baud rate": nothing is understood until the
  /// baud indication byte 0xAA has been received (it is consumed). Off by
  /// default: the USB command port (and the fixed-baud mode) need none.
  bool detect_baud = false;
  /// Serial timeout (factory: none): with no valid command for this long,
  /// the serial timeout error (and so home).
  std::optional<double> serial_timeout_s;
  /// The time from a request's last byte to its reply's first byte. An
  /// assumed figure (the guide says "immediately"), not a datasheet value.
  double reply_delay_s = 100e-6;
  /// Per channel, index = channel; channels beyond the vector take a
  /// default MaestroChannelConfig. Must not be longer than channel_count.
  std::vector<MaestroChannelConfig> channels;
};

/// The configuration for a rig: the channels of its hobby-servo joints
/// take the joint's servo min/max as their limits (so the reference rig's
/// 500..2500 us works; the factory 992..2000 us would cut its range), the
/// others the factory default; channel_count is 6 when every rig channel
/// is below 6, else the smallest Mini Maestro that has them.
MaestroDeviceConfig maestro_config_for(const RigDescription& rig);

class MaestroDevice final : public WireDevice {
 public:
  /// Checks the configuration (out_of_range naming the field): channel
  /// count, baud 300..200000, device number, offset, limits within
  /// 0..4095.75 us with min < max, homes within the limits, a finite
  /// neutral and range, delays >= 0; every rig joint on a hobby servo
  /// must have a channel below channel_count. The device starts with all
  /// pulses off, no speed or acceleration limits and no errors (the
  /// guide's start-up state); its ramp runs on a 10 ms grid from the bus's
  /// clock at creation.
  static Result<std::unique_ptr<MaestroDevice>> create(SimServoBus& bus,
                                                       const MaestroDeviceConfig& config);

  void receive(std::uint8_t byte, double t_s, ReplySink& out) override;
  void tick(double t_s, ReplySink& out) override;
  [[nodiscard]] int baud() const noexcept override { return config_.baud; }
  [[nodiscard]] std::string_view name() const noexcept override { return "maestro"; }

  // --- the simulation's side (inside WireServer::with_rig) ---------------
  [[nodiscard]] const CommandLog& log() const noexcept { return log_; }
  [[nodiscard]] CommandLog& log() noexcept { return log_; }
  /// The error register as it stands (not cleared by looking).
  [[nodiscard]] std::uint16_t errors() const noexcept { return errors_; }
  /// A channel's target and pulse in quarter-microseconds (0: off).
  [[nodiscard]] std::uint16_t target_qus(int channel) const noexcept;
  [[nodiscard]] std::uint16_t position_qus(int channel) const noexcept;
  /// Stalls or frees rig joint `joint` (0..2): it stops moving. False for a
  /// joint this device does not drive.
  bool set_stalled(std::size_t joint, bool stalled) noexcept;
  [[nodiscard]] const MaestroDeviceConfig& config() const noexcept { return config_; }

 private:
  struct Channel {
    std::uint16_t target_qus = 0;  ///< 0: pulses off
    double position_qus = 0.0;     ///< the pulse being sent (0: off)
    double velocity_qus = 0.0;     ///< per 10 ms update, signed
    std::uint16_t speed = 0;       ///< 0: unlimited
    std::uint16_t acceleration = 0;
    MaestroChannelConfig config;
  };
  enum class State : std::uint8_t {
    idle,
    pololu_device,   ///< 0xAA seen: the device number is next
    pololu_command,  ///< our device number seen: the command is next
    data,            ///< collecting a command's data (and CRC) bytes
    mini_ssc,
    skip,  ///< ignoring data bytes up to the next command byte
  };

  MaestroDevice(SimServoBus& bus, const MaestroDeviceConfig& config);

  void start_packet(std::uint8_t command_byte, double t_s, ReplySink& out);
  void begin_command(std::uint8_t command, double t_s, ReplySink& out);
  [[nodiscard]] std::optional<std::size_t> data_length(std::uint8_t command) const noexcept;
  void finish_packet(double t_s, ReplySink& out);
  void finish_mini_ssc(double t_s);
  void execute(std::span<const std::uint8_t> data, double t_s, ReplySink& out);
  void protocol_error(CommandLog::Rejection why);
  void raise_error(std::uint16_t bits);
  void set_target(Channel& channel, std::uint16_t target_qus) noexcept;
  void go_home() noexcept;
  void advance_to(double t_s) noexcept;
  void update_ramp(Channel& channel) noexcept;
  void reply(std::span<const std::uint8_t> bytes, ReplySink& out) const;
  void push_outputs() noexcept;
  [[nodiscard]] bool valid_channel(int channel) const noexcept {
    return channel >= 0 && channel < config_.channel_count;
  }

  MaestroDeviceConfig config_;
  JointDrive drive_;
  std::array<int, 3> joint_channel_{-1, -1, -1};  ///< -1: not a hobby joint
  std::vector<Channel> channels_;
  std::uint16_t errors_ = 0;
  CommandLog log_;

  State state_ = State::idle;
  bool baud_detected_ = false;
  std::uint8_t command_ = 0;  ///< the command byte (MSB set) being collected
  std::size_t data_needed_ = 0;
  std::vector<std::uint8_t> packet_;  ///< the packet as received
  std::size_t data_start_ = 0;        ///< index of the first data byte in packet_

  double next_update_s_ = 0.0;
  double last_valid_s_ = 0.0;
};

}  // namespace swingspin::sim::wire
