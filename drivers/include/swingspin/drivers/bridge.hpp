// BridgeBus: the rig's three hobby servos on the firmware bridge (an
// Arduino running firmware_bridge/), behind the ServoBus seam
// (core/include/swingspin/core/seams.hpp). The wire protocol is
// firmware_bridge/protocol/bridge_protocol.h, documented in
// firmware_bridge/PROTOCOL.md; the same code runs in the firmware. Its
// parts: the frame layer (bridge_link.hpp), the IMU stream the firmware
// sends alongside (bridge_imu.hpp: BridgeImu), and here the bus.
//
// Units: pulse microseconds (the rig's servo units for
// BusKind::bridge_pwm), sent as the firmware's 0.5 us ticks rounded to the
// nearest.
//
// Opening the port (the host procedure: correct whether or not opening it
// reset the board). An Arduino Uno's USB bridge pulses the board's reset
// line (DTR) when its port is opened, and the bootloader then runs for
// 1-2 s, eating whatever arrives, before the firmware starts and sends its
// Hello. Other boards (and an Uno whose auto-reset is cut, or a simulated
// board) are not reset: they have been running, sending Status and IMU
// samples nobody read, and a host that waits for the start-up Hello never
// sees it. So the probe:
//  1. drops the input waiting at open (old output; counted in
//     discarded_bytes) and any partial frame;
//  2. writes a lone 0x00 (the board's receiver drops whatever partial frame
//     an earlier host left), then a HelloRequest;
//  3. waits for a Hello, reading and ignoring every frame before it
//     (counted in frames_before_hello): a running board answers the
//     request; a board that was reset sends its start-up Hello when its
//     firmware starts (the requests sent meanwhile were lost in the
//     bootloader). The request is repeated every reply deadline;
//  4. confirms the board answers now: OutputsOff, whose Ack must carry the
//     command's type and sequence number. An Ack that does not come
//     (the Hello was old output, and the board is still in its bootloader)
//     goes back to 2.
// Steps 2-4 repeat until they succeed or boot_wait_s has passed (and at
// least the attempts of one transaction: (1 + retries) x
// failure_threshold): a bounded wait. Hellos that answer the repeated
// requests are expected and ignored; from the Ack of step 4 on, every
// Hello is a restart of the firmware.
//
// Lifecycle (docs/ARCHITECTURE.md):
//  - open(): probes before anything moves: the procedure above (protocol
//    version 1, enough channels for the rig, the reset cause), then
//    SetConfig (frame period, heartbeat timeout, safe state, IMU stream),
//    SetLimits of each joint's channel from the rig's servo range (rounded
//    inwards to whole ticks), then Status. A failsafe the firmware latched
//    before (the last host went quiet, or a watchdog reset: reset_cause()
//    says which) is cleared when clear_failsafe_at_open (the default), and
//    reported in last_error(); a latched e-stop is never cleared here
//    (clear_estop()). Then Inactive.
//  - activate(hold_units): SetPulses of the three channels = hold_units,
//    and its Ack; Active only when the firmware applied them unclamped.
//    Refused (false, still Inactive) while the firmware has its e-stop or
//    failsafe latched: last_error() says which.
//  - write_targets(): one SetPulses, not waited for: the Acks of earlier
//    writes are taken from the input as it arrives. A write whose Ack has
//    not come within the reply deadline counts as a failed transaction (a
//    counter); no Ack at all for ack_stall_s while writes are outstanding
//    latches Fault(timeout). A time, not a count: at 100 writes a second a
//    count of late Acks would fault on a hiccup of a few tens of ms (USB
//    latency, a busy host), well inside the firmware's own heartbeat
//    budget. An Ack refusing the write, or a Status with the firmware's
//    failsafe or e-stop latched, latches Fault(device_error) at once (the
//    firmware has already made the servos safe). Every frame the host
//    sends is also the firmware's heartbeat: while Active, write (or
//    keep_alive()) at least every heartbeat_ms, or the firmware's failsafe
//    trips.
//  - deactivate(): OutputsOff and its Ack. Active -> Inactive.
//  - Commands with an Ack (the probe, activate, deactivate) go through
//    ServoLink::transact: its retries, and outside Active its whole budget
//    (servo_link.hpp); the input is never flushed between them.
//  - A lost link (the stream says so) -> Reconnecting at once; reconnect()
//    re-opens through the opener and probes again, landing in Inactive.
//    clear_fault(): Fault -> probe (which clears the firmware's failsafe
//    when clear_failsafe_at_open) -> Inactive.
//  - On entering Fault the driver writes OutputsOff once (ServoLink's
//    release packet).
//
// Feedback: none (hobby servos). read_positions() gives the last accepted
// command, nullopt before the first.
//
// Time: deadlines are measured on `clock` (BridgeOptions; the steady wall
// clock when null), the same clock that stamps the IMU samples. A simulated
// firmware passes its board clock (sim/firmware FirmwareClock).
//
// Threading: one thread for the bus and its BridgeImu. Execution context:
// open(), reconnect(), clear_fault(), clear_estop() and status() are
// setup-time (they allocate, and block for the probe); activate,
// deactivate, write_targets, read_positions, keep_alive, estop, poll and the
// BridgeImu reads are noexcept and allocation-free (every buffer, the frame
// parser and the sample queue live in the object; blocking only on the
// bounded I/O timeouts: write_targets and poll never wait for input).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "bridge_protocol.h"
#include "swingspin/core/ahrs.hpp"
#include "swingspin/core/result.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/core/seams.hpp"
#include "swingspin/drivers/bridge_imu.hpp"
#include "swingspin/drivers/bridge_link.hpp"
#include "swingspin/drivers/byte_stream.hpp"
#include "swingspin/drivers/servo_link.hpp"

namespace swingspin::drivers {

struct BridgeOptions {
  /// reply_timeout_s allows for USB latency beyond the wire time; retries
  /// and failure_threshold apply to the setup-time exchanges (open,
  /// activate, deactivate) and to writes the stream refuses.
  LinkOptions link{};
  /// write_targets: no Ack for this long, with writes outstanding, latches
  /// Fault(timeout) (0.01..5 s). The default is the firmware's default
  /// heartbeat timeout: by then a firmware that hears nothing has already
  /// stopped the pulses.
  double ack_stall_s = 0.25;
  /// The line's baud rate, for reply deadlines (the firmware runs 115200).
  int baud = 115200;
  /// How long open() keeps at the Hello handshake (0..30 s; see "Opening
  /// the port" above): an Arduino resets when its port is opened and its
  /// bootloader runs for 1-2 s first. At least the attempts of one
  /// transaction are made whatever this says.
  double boot_wait_s = 2.5;
  /// Sent with SetConfig at open (ranges in bridge_protocol.h): 50 Hz
  /// frames, a 250 ms heartbeat timeout, pulses off as the safe state, the
  /// IMU streamed at 100 Hz.
  bridge::Config firmware = bridge::default_config();
  /// Clear a failsafe the firmware latched before this session (see the
  /// top of this file).
  bool clear_failsafe_at_open = true;
  /// Deadlines and IMU timestamps; null: the steady wall clock. Must
  /// outlive the bus.
  const Clock* clock = nullptr;
};

class BridgeBus final : public ServoBus, private BridgeFrameSink {
 public:
  static constexpr std::size_t kImuQueue = BridgeImuStream::kCapacity;

  /// Checks the rig (every joint on BusKind::bridge_pwm, channels 0..15
  /// and distinct, servo ranges within 500..2500 us) and the options, then
  /// probes (see the top of this file). `stream` may be null when `opener`
  /// is given. Errors: out_of_range for the rig or options (naming the
  /// joint or field; usage for joints on another bus kind; duplicate_name
  /// for a channel used twice), timeout when the firmware does not answer,
  /// device_config for a firmware of another protocol version or with too
  /// few channels, device when it refuses settings, io when the link is
  /// lost or cannot open. Setup-time.
  static Result<std::unique_ptr<BridgeBus>> open(const RigDescription& rig,
                                                 std::unique_ptr<ByteStream> stream,
                                                 StreamOpener opener,
                                                 const BridgeOptions& options = {});

  // --- the ServoBus seam (real-time safe) -------------------------------
  bool activate(const Units& hold_units) noexcept override;
  void deactivate() noexcept override;
  bool write_targets(const Units& units) noexcept override;
  [[nodiscard]] std::optional<Units> read_positions() noexcept override;
  [[nodiscard]] bool has_position_feedback() const noexcept override { return false; }
  [[nodiscard]] DeviceState state() const noexcept override { return link_.state(); }
  [[nodiscard]] DeviceFault fault() const noexcept override { return link_.fault(); }

  // --- beyond the seam (real-time safe) ------------------------------------
  /// Sends a Heartbeat and takes what has arrived (for a host that holds
  /// still without writing). False when the link is lost.
  bool keep_alive() noexcept;
  /// The firmware's e-stop: pulses off at the end of the frame, latched in
  /// the firmware until clear_estop(). The bus latches Fault(device_error).
  /// False when the command could not be sent.
  bool estop() noexcept;
  /// Takes whatever input has arrived, without waiting (Acks, Status, IMU
  /// samples). False when the link is lost.
  bool poll() noexcept;

  // --- the seam's lifecycle face (setup-time, never from the tick) -------
  /// Re-opens through the opener and probes (the procedure above);
  /// Inactive on success. invalid_state while Active.
  Status reconnect() override;
  /// Fault -> probe -> Inactive (clearing the firmware's failsafe when
  /// clear_failsafe_at_open). ok when Inactive or Active; invalid_state
  /// while Reconnecting.
  Status clear_fault() override;
  /// "the firmware bridge on PORT", the link's state, counts (CRC errors
  /// of the frames from the firmware among them) and last error.
  [[nodiscard]] DeviceStatus status() const override;

  // --- setup-time -------------------------------------------------------------
  /// Clears the firmware's e-stop latch (and the bus's Fault, through a
  /// probe). The explicit acknowledge the e-stop needs.
  Status clear_estop();

  // --- what the firmware said ---------------------------------------------
  [[nodiscard]] const bridge::Hello& hello() const noexcept { return hello_; }
  /// The MCUSR bits of the firmware's last start (bridge::reset_cause).
  [[nodiscard]] std::uint8_t reset_cause() const noexcept { return hello_.reset_cause; }
  /// The newest Status (nullopt before the first).
  [[nodiscard]] const std::optional<bridge::Status>& last_status() const noexcept {
    return status_;
  }
  [[nodiscard]] const ServoLinkCounters& counters() const noexcept { return link_.counters(); }
  [[nodiscard]] const BridgeCounters& bridge_counters() const noexcept { return counters_; }
  [[nodiscard]] std::string_view last_error() const noexcept { return link_.last_error(); }
  [[nodiscard]] const BridgeOptions& options() const noexcept { return options_; }
  [[nodiscard]] std::uint8_t channel(std::size_t joint) const noexcept { return channels_[joint]; }
  /// Writes sent whose Ack has not come yet.
  [[nodiscard]] std::size_t acks_outstanding() const noexcept { return pending_count_; }

  /// The IMU stream of this bridge (valid as long as the bus).
  [[nodiscard]] BridgeImu& imu() noexcept { return imu_; }

  BridgeBus(const BridgeBus&) = delete;
  BridgeBus& operator=(const BridgeBus&) = delete;
  BridgeBus(BridgeBus&&) = delete;
  BridgeBus& operator=(BridgeBus&&) = delete;
  ~BridgeBus() override;

 private:
  friend class BridgeImu;
  struct Pending {
    std::uint8_t seq = 0;
    double sent_s = 0.0;
  };

  BridgeBus(const RigDescription& rig, std::unique_ptr<ByteStream> stream, StreamOpener opener,
            const BridgeOptions& options);

  [[nodiscard]] double now_s() const noexcept { return frames_.now_s(); }
  Status probe();
  /// Steps 1-4 of "Opening the port"; the Hello in hello_.
  Status handshake(const std::string& where);
  Status probe_error(ErrorCode code, const std::string& message);
  /// Sends a frame (the next sequence number); its seq in *seq.
  Attempt send(std::uint8_t type, const std::uint8_t* payload, std::size_t len,
               std::uint8_t* seq) noexcept;
  /// A command and its Ack (of this type and sequence number) in one
  /// ServoLink transaction; the Ack's result in *result.
  Attempt command(std::uint8_t type, const std::uint8_t* payload, std::size_t len,
                  std::uint8_t* result) noexcept;
  /// A request answered by a frame of `reply_type` (Hello, Status), in one
  /// ServoLink transaction.
  Attempt request(std::uint8_t type, std::uint8_t reply_type, std::size_t reply_bytes) noexcept;
  /// Waits (up to timeout_s) for a frame of `frame_type` (an Ack of the
  /// command (`acked_type`, `acked_seq`) when that is kAck).
  Attempt wait_for(std::uint8_t frame_type, std::uint8_t acked_type, std::uint8_t acked_seq,
                   double timeout_s) noexcept;
  void on_frame(const bridge::Frame& frame) noexcept override;
  void handle_ack(const bridge::Ack& ack) noexcept;
  void handle_status(const bridge::Status& status) noexcept;
  void handle_hello(const bridge::Hello& hello) noexcept;
  void expire_pending() noexcept;
  bool to_ticks(const Units& units, std::array<std::uint16_t, 3>* ticks) noexcept;
  std::size_t encode_pulses(const std::array<std::uint16_t, 3>& ticks) noexcept;
  [[nodiscard]] double deadline_s(std::size_t request_bytes,
                                  std::size_t reply_bytes) const noexcept;

  ServoLink link_;
  BridgeOptions options_;
  BridgeCounters counters_;
  BridgeFrameLink frames_;
  std::array<std::uint8_t, 3> channels_{};
  std::array<double, 3> min_units_{};
  std::array<double, 3> max_units_{};
  std::array<std::string, 3> joint_names_;
  std::uint8_t first_channel_ = 0;
  std::uint8_t span_ = 0;  ///< channels first_channel_ .. + span_ - 1 cover the joints
  std::array<std::uint8_t, bridge::kMaxPayload> payload_{};

  /// What the current wait is for, and whether it came.
  std::uint8_t want_type_ = 0;
  std::uint8_t want_ack_type_ = 0;
  std::uint8_t want_seq_ = 0;
  bool got_ = false;
  bridge::Ack got_ack_{};
  /// At open: frames before the first Hello are not acted on; Hellos until
  /// the handshake's Ack are answers to its repeated requests.
  bool awaiting_hello_ = false;
  bool in_handshake_ = false;

  static constexpr std::size_t kMaxPending = 16;
  std::array<Pending, kMaxPending> pending_{};
  std::size_t pending_head_ = 0;
  std::size_t pending_count_ = 0;
  /// When the last write was acknowledged (or the bus activated).
  double last_ack_s_ = 0.0;

  bridge::Hello hello_{};
  std::optional<bridge::Status> status_;
  std::optional<Units> last_units_;

  BridgeImuStream imu_stream_;
  BridgeImu imu_{*this};
};

}  // namespace swingspin::drivers
