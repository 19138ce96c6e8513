// MaestroBus: the rig's three hobby servos on a Pololu Maestro, behind the
// ServoBus seam (core/include/swingspin/core/seams.hpp). The wire protocol
// is maestro_protocol.hpp (Pololu document 0J40, section 5).
//
// Units: pulse microseconds (the rig's servo units for BusKind::maestro),
// sent as quarter-microseconds rounded to the nearest.
//
// Lifecycle (docs/ARCHITECTURE.md):
//  - open(): probes before anything moves. Get Errors (answered: the link
//    works; reading clears what was latched before we came, kept in
//    errors_at_open()), the speed and acceleration limits of each channel
//    (MaestroLimits), Get Position of each channel, and Get Errors again,
//    which must be clean (an error there means our own commands were
//    malformed: wrong protocol, device number or CRC setting). Then
//    Inactive. No target is written before these reads.
//  - activate(hold_units): Get Errors (a fresh valid read), the three
//    targets seeded from hold_units (normally the measured ones), then Get
//    Errors again: Active only when the Maestro took them without error.
//  - write_targets(): one write of the three targets (Set Multiple Targets
//    on a Mini Maestro when the channels are consecutive, else three Set
//    Target packets). Targets get no reply, so every health_check_every
//    writes Get Errors checks the link and the device.
//  - deactivate(): target 0 on each channel (pulses off).
//  - Errors the Maestro reports: line errors (bits 0..4: a command was
//    corrupted or malformed, and the Maestro dropped it) are counted and
//    tolerated, since the next write repeats every target. With CRC-7 on
//    they never latch a fault (a corrupted packet is dropped whole);
//    without CRC a corrupted data byte can pass unseen, so they latch
//    Fault(bad_reply) when failure_threshold consecutive checks see them.
//    The serial timeout and script errors (bits 5..8) latch
//    Fault(device_error) at once, with the bits named in last_error().
//    (On an error the Maestro itself may send channels home, as its
//    channel settings say: configure those as the rig needs.)
//  - Timeouts and bad replies: as ServoLink (servo_link.hpp). A lost link
//    -> Reconnecting; reconnect() re-opens through the opener and probes
//    again, landing in Inactive (never Active). clear_fault(): Fault ->
//    probe -> Inactive.
//
// Feedback: none. Get Position reports the Maestro's own commanded pulse
// (after its speed/acceleration ramp), not where the servo is, so
// has_position_feedback() is false. read_positions() gives those pulses
// (nullopt while any channel sends no pulses: where that servo stands is
// unknown). Replies carry no CRC, so a reading corrupted on the line can
// only be caught by its range.
//
// Threading: one thread. Execution context: open(), reconnect(),
// clear_fault() are setup-time (they allocate, and block for the probe);
// activate/deactivate/write_targets/read_positions/moving and the
// accessors are noexcept and allocation-free, with every packet buffer
// inside the object (real-time safe; blocking only on the bounded I/O
// timeouts of the link).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "swingspin/core/result.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/core/seams.hpp"
#include "swingspin/drivers/byte_stream.hpp"
#include "swingspin/drivers/maestro_protocol.hpp"
#include "swingspin/drivers/servo_link.hpp"

namespace swingspin::drivers {

/// What open() sets as each channel's speed and acceleration limits.
enum class MaestroLimits : std::uint8_t {
  /// From the joint's max_speed_rad_s and max_accel_rad_s2 in the rig,
  /// through |units_per_rad| (maestro::speed_from_us_per_s,
  /// acceleration_from_us_per_s2): a backstop behind the planner.
  from_rig = 0,
  unlimited = 1,        ///< 0 (no limit) for both
  device_settings = 2,  ///< send nothing: keep what the Maestro is configured with
};

struct MaestroOptions {
  /// Protocol (compact, or Pololu with the device number) and CRC, as the
  /// Maestro's serial settings are.
  maestro::Framing framing{};
  /// A Mini Maestro (12, 18, 24): Set Multiple Targets and Get Moving
  /// State are available. The Micro Maestro 6 has neither.
  bool mini_maestro = false;
  LinkOptions link{};
  /// The line's baud rate, for reply deadlines (the transport is opened at
  /// it; on the USB command port it does not matter). 300..250000.
  int baud = 115200;
  /// Get Errors after every this many target writes while Active (1..1000).
  int health_check_every = 10;
  MaestroLimits limits = MaestroLimits::from_rig;
};

class MaestroBus final : public ServoBus {
 public:
  /// Checks the rig's joints (every joint on BusKind::maestro; channels
  /// 0..23 and distinct; the servo range within 1..4095.75 us, since 0
  /// means no pulses and targets have 14 bits) and the options, then
  /// probes the Maestro (see the top of this file). `stream` may be null
  /// when `opener` is given (it is opened through the opener). Errors:
  /// out_of_range for the rig or options (naming the joint or field),
  /// timeout when the Maestro does not answer, device when it reports
  /// errors on our own commands, io when the link is lost or cannot open.
  /// Setup-time.
  static Result<std::unique_ptr<MaestroBus>> open(const RigDescription& rig,
                                                  std::unique_ptr<ByteStream> stream,
                                                  StreamOpener opener,
                                                  const MaestroOptions& options = {});

  // --- the ServoBus seam (real-time safe) -------------------------------
  /// Inactive or Active -> Active, each channel's target seeded from
  /// hold_units. False, with nothing written, when the state is another,
  /// or a value is non-finite or outside its joint's servo range (counted
  /// in rejected_targets); false when the Maestro does not confirm (the
  /// pulses are then turned off again and the bus stays Inactive, or is
  /// in Fault/Reconnecting as the failure says).
  bool activate(const Units& hold_units) noexcept override;
  /// Pulses off on every channel. Active -> Inactive; from Inactive or
  /// Fault the command is sent too (the state stays); nothing is sent while
  /// Reconnecting.
  void deactivate() noexcept override;
  /// The three targets. False, with nothing written, when not Active or a
  /// value is non-finite or outside its joint's servo range (by more than
  /// 1e-9 us; within that it is the end of the range); false when the
  /// write failed or the health check that followed latched a fault.
  bool write_targets(const Units& units) noexcept override;
  /// Get Position of each channel, in us (the commanded pulses, see the
  /// top of this file); nullopt when not Inactive/Active, on a failed
  /// read, or while a channel sends no pulses.
  [[nodiscard]] std::optional<Units> read_positions() noexcept override;
  [[nodiscard]] bool has_position_feedback() const noexcept override { return false; }
  [[nodiscard]] DeviceState state() const noexcept override { return link_.state(); }
  [[nodiscard]] DeviceFault fault() const noexcept override { return link_.fault(); }

  // --- the seam's lifecycle face (setup-time, never from the tick) -------
  /// Re-opens through the opener and probes; Inactive on success.
  /// invalid_state while Active (deactivate first).
  Status reconnect() override;
  /// Fault -> probe -> Inactive. No effect (ok) when Inactive or Active;
  /// invalid_state while Reconnecting (use reconnect()).
  Status clear_fault() override;
  /// "Maestro on PORT", the link's state, counts and last error.
  [[nodiscard]] DeviceStatus status() const override;

  // --- beyond the seam ----------------------------------------------------
  /// Get Moving State (Mini Maestro): whether any channel is still ramping
  /// toward its target. nullopt on a Micro Maestro, when not
  /// Inactive/Active, or on a failed read. Real-time safe.
  [[nodiscard]] std::optional<bool> moving() noexcept;

  /// The error bits read at the last probe's first Get Errors (latched
  /// before this driver talked to the Maestro; reading cleared them).
  [[nodiscard]] std::uint16_t errors_at_open() const noexcept { return errors_at_open_; }
  /// The error bits of the last Get Errors that reported any.
  [[nodiscard]] std::uint16_t last_device_errors() const noexcept { return last_errors_; }
  /// Speed and acceleration limits sent to each joint's channel at the
  /// last probe (raw Maestro units, 0 = no limit); nullopt with
  /// MaestroLimits::device_settings.
  [[nodiscard]] std::optional<std::array<std::uint16_t, 3>> speed_limits() const noexcept;
  [[nodiscard]] std::optional<std::array<std::uint16_t, 3>> acceleration_limits() const noexcept;
  /// The pulses Get Position reported at the last probe (0 = no pulses).
  [[nodiscard]] const std::array<std::uint16_t, 3>& positions_at_open_quarter_us() const noexcept {
    return positions_at_open_;
  }
  [[nodiscard]] const ServoLinkCounters& counters() const noexcept { return link_.counters(); }
  /// What went wrong last, for a person (empty when nothing did).
  [[nodiscard]] std::string_view last_error() const noexcept { return link_.last_error(); }
  [[nodiscard]] const MaestroOptions& options() const noexcept { return options_; }
  [[nodiscard]] std::uint8_t channel(std::size_t joint) const noexcept { return channels_[joint]; }

 private:
  MaestroBus(const RigDescription& rig, std::unique_ptr<ByteStream> stream, StreamOpener opener,
             const MaestroOptions& options);

  Status probe();
  void encode_fixed_packets() noexcept;
  /// Validates and converts; false (counted) when a value fails.
  bool to_targets(const Units& units, std::array<std::uint16_t, 3>* targets) noexcept;
  std::size_t encode_targets(const std::array<std::uint16_t, 3>& targets,
                             std::span<std::uint8_t> out) const noexcept;
  Attempt write_packet(std::span<const std::uint8_t> packet) noexcept;
  /// One request with a fixed-length reply into rx_, which `check`
  /// (bool(span)) decodes; a reply it refuses is a bad reply, retried.
  /// `*wrote` (when given) is set once the packet went out whole.
  template <class Check>
  Attempt request(std::span<const std::uint8_t> packet, std::size_t reply_bytes, Check&& check,
                  bool* wrote = nullptr) noexcept;
  /// Get Errors after the first `prefix_bytes` of tx_ (targets sent in the
  /// same write), or alone when there are none.
  Attempt get_errors(std::uint16_t* bits, std::size_t prefix_bytes = 0,
                     bool* wrote = nullptr) noexcept;
  Attempt get_position(std::size_t joint, std::uint16_t* quarter_us) noexcept;
  /// Get Errors while Active, after the `target_bytes` of targets in tx_
  /// in the same write (one transfer: its reply confirms the Maestro took
  /// them; they count in target_writes once written); false when the
  /// targets did not go out or the bus left Active.
  bool health_check(std::size_t target_bytes) noexcept;
  /// Acts on error bits seen while Inactive/Active; false when they
  /// latched a fault.
  bool handle_device_errors(std::uint16_t bits) noexcept;
  Status probe_error(ErrorCode code, const std::string& message);
  [[nodiscard]] double reply_deadline_s(std::size_t request_bytes,
                                        std::size_t reply_bytes) const noexcept;

  ServoLink link_;
  MaestroOptions options_;
  std::array<std::uint8_t, 3> channels_{};
  std::array<double, 3> min_units_{};
  std::array<double, 3> max_units_{};
  std::array<std::string, 3> joint_names_;
  std::array<std::uint16_t, 3> speed_{};
  std::array<std::uint16_t, 3> accel_{};
  /// Set Multiple Targets: the channels are consecutive from first_channel_
  /// and slot_[joint] is the joint's place among them.
  bool multiple_targets_ = false;
  std::uint8_t first_channel_ = 0;
  std::array<std::size_t, 3> slot_{};

  /// The targets of one write: three Set Target packets (channel, 2 bytes
  /// of target) or one Set Multiple Targets of three (count, first
  /// channel, 3 targets), whichever is longer; and a Get Errors after them.
  static constexpr std::size_t kMaxTargetBytes =
      std::max(3 * maestro::max_packet_bytes(3), maestro::max_packet_bytes(2 + 2 * 3));
  static constexpr std::size_t kTxBytes = kMaxTargetBytes + maestro::max_packet_bytes(0);
  std::array<std::uint8_t, kTxBytes> tx_{};
  std::array<std::uint8_t, 4> rx_{};
  std::array<std::uint8_t, maestro::kMaxPacketBytes> get_errors_{};
  std::size_t get_errors_size_ = 0;
  std::array<std::array<std::uint8_t, maestro::kMaxPacketBytes>, 3> get_position_{};
  std::size_t get_position_size_ = 0;
  std::array<std::uint8_t, 3 * maestro::kMaxPacketBytes> pulses_off_{};
  std::size_t pulses_off_size_ = 0;

  int line_error_checks_ = 0;
  std::uint16_t errors_at_open_ = 0;
  std::uint16_t last_errors_ = 0;
  std::array<std::uint16_t, 3> positions_at_open_{};
};

}  // namespace swingspin::drivers
