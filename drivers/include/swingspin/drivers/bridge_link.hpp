// BridgeFrameLink: the frame layer of the firmware bridge's protocol on the
// host (firmware_bridge/PROTOCOL.md, "Framing"; the frame code is the shared
// firmware_bridge/protocol/bridge_protocol.h): frames out with the host's
// sequence numbers, the bytes in through the shared FrameReceiver, every
// valid frame handed to a sink (BridgeBus) as it completes, and waits for
// one kind of frame. Below it is a ServoLink's stream; above it BridgeBus
// gives the frames their meaning.
//
// The input is one continuous stream of frames, asked for or not (Status
// every 100 ms, IMU samples, Acks of earlier writes): it is never flushed
// between exchanges, only read and parsed. A frame that fails its checks is
// dropped and counted (frames_dropped; a CRC mismatch also in the link's
// crc_errors).
//
// Threading: one thread, the bus's. Execution context: every member is
// noexcept and allocation-free (real-time safe: the frame buffers and the
// receiver live in the object; blocking only in the stream's bounded reads
// and writes; drain() never waits).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "bridge_protocol.h"
#include "swingspin/core/seams.hpp"
#include "swingspin/drivers/servo_link.hpp"

namespace swingspin::drivers {

/// Counts beyond ServoLink's, since the bus was made.
struct BridgeCounters {
  std::uint64_t frames_received = 0;
  std::uint64_t frames_dropped = 0;  ///< from the firmware: CRC, COBS, length
  std::uint64_t acks_late = 0;       ///< Acks after their write was counted as failed
  std::uint64_t imu_samples = 0;
  std::uint64_t imu_samples_lost = 0;      ///< gaps in the firmware's sample index
  std::uint64_t imu_queue_overflows = 0;   ///< dropped because nobody read them
  std::uint64_t firmware_resets_seen = 0;  ///< unsolicited Hellos
  /// Frames that came at open before the Hello the host waited for (the
  /// old output of a board that kept running, or of an earlier session),
  /// read and not acted on.
  std::uint64_t frames_before_hello = 0;
};

/// What BridgeFrameLink hands the valid frames to.
class BridgeFrameSink {
 public:
  BridgeFrameSink() = default;
  BridgeFrameSink(const BridgeFrameSink&) = delete;
  BridgeFrameSink& operator=(const BridgeFrameSink&) = delete;
  BridgeFrameSink(BridgeFrameSink&&) = delete;
  BridgeFrameSink& operator=(BridgeFrameSink&&) = delete;
  /// A valid frame arrived (real-time safe).
  virtual void on_frame(const bridge::Frame& frame) noexcept = 0;

 protected:
  ~BridgeFrameSink() = default;
};

class BridgeFrameLink {
 public:
  /// `link`, `sink`, `counters` and `clock` (when not null: the time base
  /// of the waits; null: the steady wall clock) must outlive the frame
  /// link. `baud` is the line's, for write deadlines.
  BridgeFrameLink(ServoLink& link, BridgeFrameSink& sink, BridgeCounters& counters,
                  const Clock* clock, int baud) noexcept
      : link_(link), sink_(sink), counters_(counters), clock_(clock), baud_(baud) {}

  /// Now on the frame link's clock.
  [[nodiscard]] double now_s() const noexcept;

  /// Encodes a frame with the next sequence number (returned in *seq) and
  /// writes it within `timeout_s` plus its wire time. A lost link moves the
  /// ServoLink to Reconnecting.
  Attempt send(std::uint8_t type, const std::uint8_t* payload, std::size_t len, std::uint8_t* seq,
               double timeout_s) noexcept;
  /// Writes one lone 0x00: the board's receiver drops whatever partial
  /// frame it holds (a host that died mid-frame) and starts afresh.
  Attempt send_delimiter(double timeout_s) noexcept;
  /// Reads whatever input is waiting, without waiting, and hands each valid
  /// frame to the sink. False when the link is lost (then Reconnecting).
  bool drain() noexcept;
  /// Reads and hands on frames until `done` is true (the sink sets it) or
  /// `timeout_s` has passed on the clock: ok, timeout, link_lost or
  /// io_error.
  Attempt wait_until(const bool& done, double timeout_s) noexcept;
  /// Drops the input waiting now (counted in the link's discarded_bytes)
  /// and any partial frame: what the OS held from before the port was
  /// opened. False when the link is lost.
  bool discard_input() noexcept;
  /// Forgets a partial frame.
  void reset_receiver() noexcept { rx_.reset(); }

 private:
  void push(std::uint8_t byte) noexcept;

  ServoLink& link_;
  BridgeFrameSink& sink_;
  BridgeCounters& counters_;
  const Clock* clock_;
  int baud_;
  bridge::FrameReceiver rx_;
  bridge::Frame frame_{};
  std::array<std::uint8_t, bridge::kMaxWire> tx_{};
  std::array<std::uint8_t, 256> in_{};
  std::uint8_t seq_ = 0;
};

}  // namespace swingspin::drivers
