// ServoLink: what the serial servo drivers (MaestroBus, DynamixelBus,
// BridgeBus) share: the stream and its opener, the open / reconnect /
// clear_fault scaffolding around each driver's own probe, bounded retries
// per transaction, the consecutive-failure threshold that latches a fault,
// the device lifecycle of docs/ARCHITECTURE.md (Unconfigured -> Inactive -> Active;
// Fault latched; lost link -> Reconnecting -> Inactive), the periodic
// health check folded into target writes, the counters and status, and the
// last error message.
//
// A transaction is one exchange with the device (a request and its reply,
// or a write that gets none). It is tried at most 1 + retries times; every
// attempt starts by dropping stale input (unless the driver reads its input
// as a continuous stream of frames: set_flush_before_attempts(false)). A
// transaction that fails every attempt counts one failure;
// `failure_threshold` consecutive failures latch Fault (timeout or
// bad_reply, whichever the last attempt saw). Any success resets the count.
// A lost link (from the stream) moves to Reconnecting at once, with no
// retry: nothing more is written until reconnect().
//
// The same budget everywhere. While Active a failed transaction returns at
// once (the tick goes on, the next tick tries again, and the threshold
// latches Fault). Outside Active (the probe of open, reconnect and
// clear_fault; activate; reads while Inactive) there is no next tick, so
// the transaction itself is repeated until it succeeds or
// `failure_threshold` transactions in a row have failed: a start-up
// exchange gets exactly the attempts a tick-path exchange gets before the
// bus gives up, (1 + retries) x failure_threshold, and a noisy line that
// the tick path rides out does not stop the start.
//
// On entering Fault the link writes the driver's release packet once (the
// command that turns pulses or torque off), so a latched fault leaves the
// servos limp where the wire still works.
//
// Threading: one thread (the caller's control thread). Execution context:
// the constructor, open_stream(), reopen(), reconnect(), clear_fault() and
// status() are setup-time (they allocate, and block for the probe); every
// noexcept member is real-time safe (no allocation, no lock, no exception;
// blocking only in the stream's bounded reads and writes). transact()
// calls its attempt in place (a template, never a std::function).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "swingspin/core/result.hpp"
#include "swingspin/core/seams.hpp"
#include "swingspin/drivers/byte_stream.hpp"

namespace swingspin::drivers {

/// Opens the device's stream again (for reconnect()). Setup-time: may
/// allocate and block. An empty opener means the bus cannot reconnect.
using StreamOpener = std::function<Result<std::unique_ptr<ByteStream>>()>;

/// Retry and fault policy of a servo link.
struct LinkOptions {
  /// Allowance for one reply beyond its computed wire time (USB latency,
  /// the device's processing): the attempt times out after wire time plus
  /// this. An FTDI adapter at its default 16 ms latency timer needs > 16 ms.
  double reply_timeout_s = 0.050;
  /// Attempts after the first, per transaction (0..10).
  int retries = 2;
  /// Consecutive failed transactions that latch Fault (1..100).
  int failure_threshold = 3;
};

/// Checks a LinkOptions: reply_timeout_s finite in (0, 5] s, retries in
/// 0..10, failure_threshold in 1..100. `who` prefixes the message.
Status check_link_options(const LinkOptions& options, std::string_view who);

/// Monotonic counts since the bus was made (readable by tests and apps).
struct ServoLinkCounters {
  std::uint64_t transactions = 0;  ///< exchanges started
  std::uint64_t retries = 0;       ///< attempts after the first
  std::uint64_t timeouts = 0;      ///< attempts with no complete reply in time
  std::uint64_t bad_replies = 0;   ///< attempts with a malformed reply (CRC, length, id, value)
  /// Checksum failures: replies whose CRC (or the frame's) did not match,
  /// and instructions the device reported it received corrupted. Line
  /// noise, not a device's setting.
  std::uint64_t crc_errors = 0;
  std::uint64_t io_errors = 0;            ///< attempts failed by an OS I/O error
  std::uint64_t failed_transactions = 0;  ///< transactions that failed every attempt
  std::uint64_t discarded_bytes = 0;      ///< stale input before a request, garbage before a reply
  std::uint64_t device_errors = 0;     ///< replies or checks in which the device reported an error
  std::uint64_t target_writes = 0;     ///< write_targets calls whose targets went on the wire
  std::uint64_t rejected_targets = 0;  ///< activate/write_targets refused before the wire
  std::uint64_t health_checks = 0;     ///< periodic link checks made while Active
  std::uint64_t link_losses = 0;       ///< times the stream reported the link lost
  std::uint64_t reconnects = 0;        ///< successful reconnect() calls
};

/// How one attempt of a transaction ended.
enum class Attempt : std::uint8_t {
  ok = 0,
  timeout = 1,    ///< no complete reply (or write) in time
  bad_reply = 2,  ///< a reply that fails its checks
  io_error = 3,   ///< the stream reported an OS error
  rejected = 4,   ///< the device answered validly but refused the instruction (not retried)
  link_lost = 5,  ///< the stream lost the device (not retried)
};

/// The ErrorCode a failed attempt gives a setup-time error: timeout; io for
/// a lost link or an OS error; device for a bad reply or a refusal.
ErrorCode error_code_of(Attempt attempt) noexcept;
/// How an attempt ended, for a person's message ("no reply in time").
const char* describe(Attempt attempt) noexcept;

class ServoLink {
 public:
  /// Setup-time. `stream` may be null only when there is an opener (the
  /// driver then opens through it before probing).
  ServoLink(std::unique_ptr<ByteStream> stream, StreamOpener opener, const LinkOptions& options);

  /// What a driver's open() does before it makes the bus: the stream as
  /// given, or, when none is, one from the opener. Errors: usage when
  /// there is neither, the opener's error, io when it gives no stream.
  /// `who` names the driver ("Dynamixel"). Setup-time.
  static Result<std::unique_ptr<ByteStream>> open_stream(std::unique_ptr<ByteStream> stream,
                                                         const StreamOpener& opener,
                                                         std::string_view who);

  /// A driver's reconnect(): refused while Active (invalid_state, nothing
  /// done); else the stream is reopened through the opener and `probe` (the
  /// driver's own, which sets Inactive) runs; counts a reconnect when it
  /// succeeds. `who` prefixes messages ("Maestro on"). Setup-time.
  Status reconnect(std::string_view who, const std::function<Status()>& probe);
  /// A driver's clear_fault(): ok (nothing done) while Inactive or Active;
  /// invalid_state while the link is lost or was never set up
  /// (reconnect() instead); in Fault, `probe` runs. Setup-time.
  Status clear_fault(std::string_view who, const std::function<Status()>& probe);
  /// The status of the bus the link carries, named `name`. Setup-time.
  [[nodiscard]] DeviceStatus status(std::string name) const;

  /// Whether every attempt starts by dropping what input is waiting (the
  /// default). A driver that parses its input as one stream of frames
  /// (the bridge: samples and status arrive unasked) turns it off.
  void set_flush_before_attempts(bool flush) noexcept { flush_before_attempts_ = flush; }

  [[nodiscard]] DeviceState state() const noexcept { return state_; }
  [[nodiscard]] DeviceFault fault() const noexcept { return fault_; }
  /// Inactive/Active transitions made by the driver (Fault and
  /// Reconnecting are entered through enter_fault() and lose_link()).
  /// Leaving Fault or Reconnecting for Inactive clears the fault.
  void set_state(DeviceState state) noexcept;

  [[nodiscard]] const ServoLinkCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] ServoLinkCounters& counters() noexcept { return counters_; }
  [[nodiscard]] const LinkOptions& options() const noexcept { return options_; }
  [[nodiscard]] int consecutive_failures() const noexcept { return consecutive_failures_; }

  /// The last error, for a person (empty when there was none). Kept in a
  /// fixed buffer (truncated to fit), so setting it never allocates.
  [[nodiscard]] std::string_view last_error() const noexcept {
    return {error_.data(), error_size_};
  }
  void set_error(const char* format, ...) noexcept __attribute__((format(printf, 2, 3)));
  void set_error(std::string_view message) noexcept;

  [[nodiscard]] bool has_stream() const noexcept { return stream_ != nullptr; }
  /// Precondition: has_stream().
  [[nodiscard]] ByteStream& stream() noexcept { return *stream_; }
  /// The stream's name (copied at open, so it stays valid after a loss).
  [[nodiscard]] const std::string& name() const noexcept { return name_; }

  /// The command that turns the outputs off, written once on entering
  /// Fault. At most kMaxReleaseBytes; setup-time.
  static constexpr std::size_t kMaxReleaseBytes = 64;
  void set_release_packet(std::span<const std::uint8_t> bytes) noexcept;

  // --- I/O, each bounded by its timeout ---------------------------------
  /// Drops stale input before a request. False (and Reconnecting) when the
  /// link is lost.
  bool prepare() noexcept;
  /// Writes every byte. link_lost is reported as it is; the caller (or
  /// transact) moves to Reconnecting.
  Attempt write(std::span<const std::uint8_t> bytes, double timeout_s) noexcept;
  /// Reads exactly buf.size() bytes; `*got` (when given) is how many came.
  Attempt read(std::span<std::uint8_t> buf, double timeout_s, std::size_t* got = nullptr) noexcept;
  /// Reads at least `at_least` bytes and whatever else has come, up to
  /// buf.size() (ByteStream::read_some); `*got` is how many.
  Attempt read_some(std::span<std::uint8_t> buf, std::size_t at_least, double timeout_s,
                    std::size_t* got) noexcept;

  /// One transaction: calls `attempt()` (returning Attempt) up to 1 +
  /// retries times, preparing the stream before each, and does the
  /// bookkeeping described at the top of this file. Returns how the last
  /// attempt ended.
  template <class F>
  Attempt transact(F&& attempt) noexcept;

  /// Failure accounting, for checks a driver makes beyond one transaction
  /// (e.g. a device that keeps reporting line errors). note_failure()
  /// latches Fault with `fault` at the threshold, only while Inactive or
  /// Active (during a probe the driver reports errors itself).
  void note_success() noexcept { consecutive_failures_ = 0; }
  void note_failure(DeviceFault fault) noexcept;
  /// Latches Fault (from Inactive or Active; a lost link stays
  /// Reconnecting) and writes the release packet once.
  void enter_fault(DeviceFault fault) noexcept;
  /// The stream lost the device: Reconnecting, nothing more is written.
  void lose_link() noexcept;

  // --- the health check folded into target writes -----------------------
  /// Every `every` target writes (1..1000) a driver checks the link and
  /// the device with a request that has a reply, sent in the same write as
  /// that write's targets (one transfer on a USB adapter, not two).
  void set_health_check_every(int every) noexcept { health_check_every_ = every; }
  /// Whether the next target write carries the check.
  [[nodiscard]] bool health_check_due() const noexcept {
    return writes_since_check_ + 1 >= health_check_every_;
  }
  /// Starts the count again (at open, at activation).
  void restart_health_checks() noexcept { writes_since_check_ = 0; }
  /// Bookkeeping of a target write without the check that went out.
  void note_target_write() noexcept {
    ++counters_.target_writes;
    ++writes_since_check_;
  }
  /// Bookkeeping of a health check that carried targets: false when the
  /// write never went out (`wrote` false: the targets were not sent and the
  /// check stays due); else the targets count as written, the check as
  /// made, and the count starts again.
  bool note_folded_health_check(bool wrote) noexcept;

  // --- diagnostics for setup-time messages --------------------------------
  /// A note for a person when the line corrupted bytes since `before` (a
  /// copy of counters() taken before the exchanges): "; the line corrupted
  /// the replies (3 CRC errors, 12 bytes of garbage): ..., not a setting",
  /// or empty. Setup-time.
  [[nodiscard]] std::string line_noise_note(const ServoLinkCounters& before) const;
  /// Whether the line corrupted bytes since `before`.
  [[nodiscard]] bool saw_line_noise(const ServoLinkCounters& before) const noexcept;

  /// Setup-time: replaces the stream with a new one from the opener (the
  /// driver then re-probes). Errors: io when there is no opener or it
  /// fails (its message kept).
  Status reopen();

  /// Wall time for attempt deadlines (CLOCK_MONOTONIC via steady_clock).
  [[nodiscard]] static double now_s() noexcept;
  /// Seconds `bytes` take on the wire at `baud`, 8N1 (10 bits a byte).
  [[nodiscard]] static double wire_time_s(std::size_t bytes, int baud) noexcept {
    return static_cast<double>(bytes) * 10.0 / static_cast<double>(baud);
  }

 private:
  static Attempt from_io(IoStatus status) noexcept;
  static DeviceFault fault_of(Attempt attempt) noexcept;
  /// One transaction: up to 1 + retries attempts and their bookkeeping.
  template <class F>
  Attempt transact_once(F& attempt) noexcept;

  std::unique_ptr<ByteStream> stream_;
  StreamOpener opener_;
  LinkOptions options_;
  std::string name_;
  DeviceState state_ = DeviceState::unconfigured;
  DeviceFault fault_ = DeviceFault::none;
  int consecutive_failures_ = 0;
  ServoLinkCounters counters_;
  std::array<char, 320> error_{};
  std::size_t error_size_ = 0;
  std::array<std::uint8_t, kMaxReleaseBytes> release_{};
  std::size_t release_size_ = 0;
  bool flush_before_attempts_ = true;
  int health_check_every_ = 10;
  int writes_since_check_ = 0;
};

template <class F>
Attempt ServoLink::transact_once(F& attempt) noexcept {
  ++counters_.transactions;
  Attempt last = Attempt::timeout;
  for (int i = 0; i <= options_.retries; ++i) {
    if (i > 0) {
      ++counters_.retries;
    }
    if (!prepare()) {
      return Attempt::link_lost;
    }
    last = attempt();
    switch (last) {
      case Attempt::ok:
      case Attempt::rejected:
        note_success();
        return last;
      case Attempt::link_lost:
        lose_link();
        return last;
      case Attempt::timeout:
        ++counters_.timeouts;
        break;
      case Attempt::bad_reply:
        ++counters_.bad_replies;
        break;
      case Attempt::io_error:
        ++counters_.io_errors;
        break;
    }
  }
  ++counters_.failed_transactions;
  note_failure(fault_of(last));
  return last;
}

template <class F>
Attempt ServoLink::transact(F&& attempt) noexcept {
  // See "The same budget everywhere" at the top of this file.
  for (;;) {
    const Attempt last = transact_once(attempt);
    if (last == Attempt::ok || last == Attempt::rejected || last == Attempt::link_lost ||
        state_ == DeviceState::active || consecutive_failures_ >= options_.failure_threshold) {
      return last;
    }
  }
}

}  // namespace swingspin::drivers
