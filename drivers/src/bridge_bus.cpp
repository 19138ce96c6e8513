// BridgeBus (bridge.hpp): the host side of the firmware bridge's protocol
// (firmware_bridge/PROTOCOL.md; the frame and message code is the shared
// firmware_bridge/protocol/bridge_protocol.cpp): opening the port, the
// probe, the ServoBus seam, the Acks of the writes. The frame layer is
// bridge_link.cpp, the IMU stream bridge_imu.cpp.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <utility>

#include "swingspin/drivers/bridge.hpp"

namespace swingspin::drivers {
namespace {

namespace bp = swingspin::bridge;

constexpr double kUnitsTolerance = 1e-9;  // check_rig's: a hair past the range end is the end
constexpr double kAbsMinUs = bp::kAbsMinTicks / 2.0;
constexpr double kAbsMaxUs = bp::kAbsMaxTicks / 2.0;
/// Wire bytes of an Ack frame (COBS of 3 + 3 + 2 bytes, and a delimiter).
constexpr std::size_t kAckWireBytes = 10;

std::string joint_label(const RigDescription& rig, std::size_t j) {
  return "joint " + std::to_string(j) + " ('" + rig.joints[j].name + "')";
}

Status check_options(const BridgeOptions& o) {
  if (auto s = check_link_options(o.link, "bridge options"); !s) {
    return s;
  }
  if (!std::isfinite(o.boot_wait_s) || o.boot_wait_s < 0.0 || o.boot_wait_s > 30.0) {
    return Error{
        ErrorCode::out_of_range,
        "bridge options: boot_wait_s " + std::to_string(o.boot_wait_s) + " is outside 0..30 s"};
  }
  if (!std::isfinite(o.ack_stall_s) || o.ack_stall_s < 0.01 || o.ack_stall_s > 5.0) {
    return Error{
        ErrorCode::out_of_range,
        "bridge options: ack_stall_s " + std::to_string(o.ack_stall_s) + " is outside 0.01..5 s"};
  }
  if (o.baud < 300 || o.baud > 2000000) {
    return Error{ErrorCode::out_of_range,
                 "bridge options: baud " + std::to_string(o.baud) + " is outside 300..2000000"};
  }
  const bp::Config& c = o.firmware;
  auto range = [](const char* field, int v, int lo, int hi) -> Status {
    if (v < lo || v > hi) {
      return Error{ErrorCode::out_of_range, std::string("bridge options: firmware.") + field + " " +
                                                std::to_string(v) + " is outside " +
                                                std::to_string(lo) + ".." + std::to_string(hi)};
    }
    return {};
  };
  for (const Status& s :
       {range("frame_us", c.frame_us, bp::kMinFrameUs, bp::kMaxFrameUs),
        range("heartbeat_ms", c.heartbeat_ms, bp::kMinHeartbeatMs, bp::kMaxHeartbeatMs),
        range("safe_state", c.safe_state, bp::safe_state::kHold, bp::safe_state::kOff),
        range("imu_stream", c.imu_stream, 0, 1),
        range("imu_period_ms", c.imu_period_ms, bp::kMinImuPeriodMs, bp::kMaxImuPeriodMs)}) {
    if (!s) {
      return s;
    }
  }
  return {};
}

Status check_rig_for_bridge(const RigDescription& rig, const BridgeOptions& o) {
  for (std::size_t j = 0; j < 3; ++j) {
    const ServoMapping& s = rig.joints[j].servo;
    const std::string who = "bridge: " + joint_label(rig, j);
    if (s.bus != BusKind::bridge_pwm) {
      return Error{ErrorCode::usage,
                   who + ": servo.bus is " + std::string(to_string(s.bus)) + ", not bridge_pwm"};
    }
    if (s.channel < 0 || s.channel >= bp::kMaxChannels) {
      return Error{ErrorCode::out_of_range,
                   who + ": servo.channel " + std::to_string(s.channel) + " is outside 0..15"};
    }
    for (std::size_t k = 0; k < j; ++k) {
      if (rig.joints[k].servo.channel == s.channel) {
        return Error{ErrorCode::duplicate_name, who + ": servo.channel " +
                                                    std::to_string(s.channel) + " is also " +
                                                    joint_label(rig, k) + "'s"};
      }
    }
    if (!std::isfinite(s.min_units) || !std::isfinite(s.max_units) || s.min_units < kAbsMinUs ||
        s.max_units > kAbsMaxUs || !(s.min_units < s.max_units)) {
      return Error{ErrorCode::out_of_range, who + ": servo range " + std::to_string(s.min_units) +
                                                ".." + std::to_string(s.max_units) +
                                                " us is not within the firmware's 500..2500 us"};
    }
    if (s.max_units + bp::kFrameMarginUs > o.firmware.frame_us) {
      return Error{ErrorCode::out_of_range,
                   who + ": the servo range's end " + std::to_string(s.max_units) +
                       " us does not fit a frame of " + std::to_string(o.firmware.frame_us) +
                       " us (it needs " + std::to_string(bp::kFrameMarginUs) + " us to spare)"};
    }
  }
  return {};
}

const char* result_text(std::uint8_t r) noexcept {
  switch (r) {
    case bp::result::kOk:
      return "ok";
    case bp::result::kClamped:
      return "applied, clamped to the channel's limits";
    case bp::result::kBadLength:
      return "bad length";
    case bp::result::kBadChannel:
      return "no such channel";
    case bp::result::kBadValue:
      return "a value out of range";
    case bp::result::kRefusedEstop:
      return "refused: the firmware's e-stop is latched";
    case bp::result::kRefusedFailsafe:
      return "refused: the firmware's failsafe is latched";
    case bp::result::kUnknownType:
      return "unknown command";
    default:
      break;
  }
  return "an unknown result";
}

const char* failsafe_text(std::uint8_t reason) noexcept {
  switch (reason) {
    case bp::failsafe::kHeartbeatTimeout:
      return "the host's heartbeat stopped";
    case bp::failsafe::kWatchdogReset:
      return "the firmware was reset by its watchdog";
    default:
      break;
  }
  return "an unknown reason";
}

/// Seconds for a message: "2.5".
std::string format_seconds(double s) {
  std::array<char, 32> buf{};
  std::snprintf(buf.data(), buf.size(), "%g", s);
  return buf.data();
}

}  // namespace

// --- opening and probing -------------------------------------------------------

Result<std::unique_ptr<BridgeBus>> BridgeBus::open(const RigDescription& rig,
                                                   std::unique_ptr<ByteStream> stream,
                                                   StreamOpener opener,
                                                   const BridgeOptions& options) {
  if (auto s = check_options(options); !s) {
    return s.error();
  }
  if (auto s = check_rig_for_bridge(rig, options); !s) {
    return s.error();
  }
  auto opened = ServoLink::open_stream(std::move(stream), opener, "bridge");
  if (!opened) {
    return opened.error();
  }
  std::unique_ptr<BridgeBus> bus(
      new BridgeBus(rig, std::move(opened).value(), std::move(opener), options));
  if (auto s = bus->probe(); !s) {
    return s.error();
  }
  return bus;
}

BridgeBus::BridgeBus(const RigDescription& rig, std::unique_ptr<ByteStream> stream,
                     StreamOpener opener, const BridgeOptions& options)
    : link_(std::move(stream), std::move(opener), options.link),
      options_(options),
      frames_(link_, *this, counters_, options.clock, options.baud) {
  // The input is a stream of frames (Status, IMU samples, Acks of earlier
  // writes arrive unasked): read and parsed, never flushed between commands.
  link_.set_flush_before_attempts(false);
  std::uint8_t lo = bp::kMaxChannels;
  std::uint8_t hi = 0;
  for (std::size_t j = 0; j < 3; ++j) {
    const ServoMapping& s = rig.joints[j].servo;
    channels_[j] = static_cast<std::uint8_t>(s.channel);
    min_units_[j] = s.min_units;
    max_units_[j] = s.max_units;
    joint_names_[j] = rig.joints[j].name;
    lo = std::min(lo, channels_[j]);
    hi = std::max(hi, channels_[j]);
  }
  first_channel_ = lo;
  span_ = static_cast<std::uint8_t>(hi - lo + 1);
  // The release packet: OutputsOff.
  std::array<std::uint8_t, bp::kMaxWire> off{};
  const std::size_t n =
      bp::encode_frame(bp::msg::kOutputsOff, 0xFF, nullptr, 0, off.data(), off.size());
  link_.set_release_packet(std::span(off.data(), n));
}

BridgeBus::~BridgeBus() = default;

double BridgeBus::deadline_s(std::size_t request_bytes, std::size_t reply_bytes) const noexcept {
  return options_.link.reply_timeout_s +
         ServoLink::wire_time_s(request_bytes + reply_bytes, options_.baud);
}

Status BridgeBus::probe_error(ErrorCode code, const std::string& message) {
  in_handshake_ = false;
  awaiting_hello_ = false;
  link_.set_error(message);
  return Error{code, message};
}

Status BridgeBus::handshake(const std::string& where) {
  // Step 1: what the OS held from before the open is old output.
  if (!frames_.discard_input()) {
    return probe_error(ErrorCode::io, where + ": the link was lost");
  }
  const ServoLinkCounters before = link_.counters();
  in_handshake_ = true;
  const int per_transaction = options_.link.retries + 1;
  const int min_rounds = options_.link.failure_threshold;
  const double boot_until = now_s() + options_.boot_wait_s;
  Attempt a = Attempt::timeout;
  std::string last_step = "Hello";
  // Rounds of steps 2-4, until boot_wait_s has passed and at least
  // failure_threshold rounds were made; each round bounded by its own
  // attempts, so a clock that never moves cannot make this spin.
  // One transaction of the handshake, attempted up to per_transaction
  // times: `request` (no payload) sent, then `reply` awaited (an Ack must
  // carry the request's type and seq; a Hello is any Hello).
  const auto exchange = [&](std::uint8_t request, std::uint8_t reply, double deadline) {
    Attempt r = Attempt::timeout;
    for (int i = 0; i < per_transaction && r != Attempt::ok; ++i) {
      if (i > 0) {
        ++link_.counters().retries;
      }
      ++link_.counters().transactions;
      std::uint8_t seq = 0;
      r = send(request, nullptr, 0, &seq);
      if (r == Attempt::ok) {
        r = reply == bp::msg::kAck ? wait_for(reply, request, seq, deadline)
                                   : wait_for(reply, 0, 0, deadline);
      }
      if (r == Attempt::timeout) {
        ++link_.counters().timeouts;
      }
      if (r == Attempt::link_lost) {
        break;
      }
    }
    return r;
  };
  const int max_rounds =
      min_rounds +
      static_cast<int>(std::ceil(options_.boot_wait_s / (per_transaction * deadline_s(7, 20)))) + 1;
  for (int round = 0; round < max_rounds; ++round) {
    if (round >= min_rounds && now_s() >= boot_until) {
      break;
    }
    // Step 2: a lone delimiter ends whatever partial frame the board holds.
    if (a = frames_.send_delimiter(options_.link.reply_timeout_s); a == Attempt::link_lost) {
      break;
    }
    // Step 3: Hello, asked again every reply deadline; frames before it
    // are read and not acted on.
    awaiting_hello_ = true;
    a = exchange(bp::msg::kHelloRequest, bp::msg::kHello, deadline_s(7, 20));
    if (a == Attempt::link_lost) {
      break;
    }
    if (a != Attempt::ok) {
      last_step = "Hello";
      ++link_.counters().failed_transactions;
      continue;
    }
    awaiting_hello_ = false;
    // Step 4: the board answers now (its Ack carries our type and seq).
    std::uint8_t result = 0;
    a = exchange(bp::msg::kOutputsOff, bp::msg::kAck, deadline_s(8, 10));
    if (a == Attempt::ok) {
      result = got_ack_.result;
      in_handshake_ = false;
      if (result != bp::result::kOk) {
        return probe_error(ErrorCode::device,
                           where + ": OutputsOff failed (" + result_text(result) + ")");
      }
      link_.note_success();
      return {};
    }
    if (a == Attempt::link_lost) {
      break;
    }
    last_step = "OutputsOff after its Hello";
    ++link_.counters().failed_transactions;
  }
  in_handshake_ = false;
  awaiting_hello_ = false;
  if (a == Attempt::link_lost) {
    return probe_error(ErrorCode::io, where + ": the link was lost during the Hello handshake");
  }
  return probe_error(error_code_of(a),
                     where + " did not answer " + last_step + " (" + describe(a) + ", for " +
                         format_seconds(options_.boot_wait_s) + " s and at least " +
                         std::to_string(per_transaction * min_rounds) +
                         " attempts): check the port, the baud rate (" +
                         std::to_string(options_.baud) +
                         ") and that the board runs the swingspin bridge firmware" +
                         link_.line_noise_note(before));
}

Status BridgeBus::probe() {
  const std::string where = "firmware bridge on " + link_.name();
  pending_count_ = 0;
  status_.reset();
  if (auto s = handshake(where); !s) {
    return s;
  }
  if (hello_.protocol_version != bp::kProtocolVersion) {
    return probe_error(ErrorCode::device_config,
                       where + " speaks protocol version " +
                           std::to_string(hello_.protocol_version) + ", this host version " +
                           std::to_string(bp::kProtocolVersion) + ": update one of them");
  }
  const auto needed = static_cast<std::uint8_t>(first_channel_ + span_);
  if (hello_.channels < needed) {
    return probe_error(ErrorCode::device_config, where + " has " + std::to_string(hello_.channels) +
                                                     " servo channels; the rig uses channel " +
                                                     std::to_string(needed - 1));
  }

  // Our settings; the rig's limits.
  std::uint8_t result = 0;
  Attempt a = Attempt::ok;
  const std::uint8_t n = bp::pack_config(options_.firmware, payload_.data());
  if (a = command(bp::msg::kSetConfig, payload_.data(), n, &result);
      a != Attempt::ok || result != bp::result::kOk) {
    return probe_error(a == Attempt::ok ? ErrorCode::device : error_code_of(a),
                       where + ": SetConfig (frame " + std::to_string(options_.firmware.frame_us) +
                           " us, heartbeat " + std::to_string(options_.firmware.heartbeat_ms) +
                           " ms) failed (" +
                           (a == Attempt::ok ? result_text(result) : describe(a)) + ")");
  }
  for (std::size_t j = 0; j < 3; ++j) {
    bp::SetLimits m{};
    m.channel = channels_[j];
    m.min_ticks = static_cast<std::uint16_t>(std::ceil(min_units_[j] * 2.0 - 1e-9));
    m.max_ticks = static_cast<std::uint16_t>(std::floor(max_units_[j] * 2.0 + 1e-9));
    const std::uint8_t k = bp::pack_set_limits(m, payload_.data());
    if (a = command(bp::msg::kSetLimits, payload_.data(), k, &result);
        a != Attempt::ok || result != bp::result::kOk) {
      return probe_error(a == Attempt::ok ? ErrorCode::device : error_code_of(a),
                         where + ": SetLimits of channel " + std::to_string(channels_[j]) + " (" +
                             joint_names_[j] + ") failed (" +
                             (a == Attempt::ok ? result_text(result) : describe(a)) + ")");
    }
  }

  // What the firmware has latched.
  status_.reset();
  if (a = request(bp::msg::kGetStatus, bp::msg::kStatus, 50); a != Attempt::ok || !status_) {
    return probe_error(error_code_of(a), where + " did not answer GetStatus (" + describe(a) + ")");
  }
  std::string note;
  if ((status_->flags & bp::flag::kFailsafeActive) != 0) {
    note = std::string("the firmware's failsafe was latched (") +
           failsafe_text(status_->failsafe_reason) + ")";
    if (options_.clear_failsafe_at_open) {
      const std::uint8_t c = bp::pack_clear(bp::clear::kFailsafe, payload_.data());
      if (a = command(bp::msg::kClear, payload_.data(), c, &result);
          a != Attempt::ok || result != bp::result::kOk) {
        return probe_error(a == Attempt::ok ? ErrorCode::device : error_code_of(a),
                           where + ": clearing its failsafe failed");
      }
      note += " and was cleared";
    } else {
      note += ": activation is refused until it is cleared";
    }
  }
  if ((status_->flags & bp::flag::kEstopLatched) != 0) {
    note += note.empty() ? "" : "; ";
    note += "the firmware's e-stop is latched: activation is refused until clear_estop()";
  }
  link_.set_state(DeviceState::inactive);
  link_.note_success();
  link_.set_error(note.empty() ? std::string_view{} : std::string_view(note));
  return {};
}

// --- frames in and out ---------------------------------------------------------

Attempt BridgeBus::send(std::uint8_t type, const std::uint8_t* payload, std::size_t len,
                        std::uint8_t* seq) noexcept {
  return frames_.send(type, payload, len, seq, options_.link.reply_timeout_s);
}

Attempt BridgeBus::command(std::uint8_t type, const std::uint8_t* payload, std::size_t len,
                           std::uint8_t* result) noexcept {
  const Attempt a = link_.transact([&]() noexcept {
    std::uint8_t seq = 0;
    const Attempt s = send(type, payload, len, &seq);
    if (s != Attempt::ok) {
      return s;
    }
    return wait_for(bp::msg::kAck, type, seq, deadline_s(len + 8, kAckWireBytes));
  });
  if (a == Attempt::ok) {
    *result = got_ack_.result;
  }
  return a;
}

Attempt BridgeBus::request(std::uint8_t type, std::uint8_t reply_type,
                           std::size_t reply_bytes) noexcept {
  return link_.transact([&]() noexcept {
    std::uint8_t seq = 0;
    const Attempt s = send(type, nullptr, 0, &seq);
    if (s != Attempt::ok) {
      return s;
    }
    return wait_for(reply_type, 0, 0, deadline_s(7, reply_bytes));
  });
}

Attempt BridgeBus::wait_for(std::uint8_t frame_type, std::uint8_t acked_type,
                            std::uint8_t acked_seq, double timeout_s) noexcept {
  want_type_ = frame_type;
  want_ack_type_ = acked_type;
  want_seq_ = acked_seq;
  got_ = false;
  const Attempt a = frames_.wait_until(got_, timeout_s);
  want_type_ = 0;
  return a;
}

void BridgeBus::on_frame(const bp::Frame& f) noexcept {
  if (awaiting_hello_ && f.type != bp::msg::kHello) {
    // Before the Hello at open: old output (Status, samples, an earlier
    // host's Acks), read and not acted on.
    ++counters_.frames_before_hello;
    return;
  }
  switch (f.type) {
    case bp::msg::kAck: {
      bp::Ack a{};
      if (bp::parse_ack(f, &a)) {
        handle_ack(a);
      } else {
        ++counters_.frames_dropped;
      }
      break;
    }
    case bp::msg::kStatus: {
      bp::Status s{};
      if (bp::parse_status(f, &s)) {
        handle_status(s);
      } else {
        ++counters_.frames_dropped;
      }
      break;
    }
    case bp::msg::kImuSample: {
      bp::ImuSample s{};
      if (bp::parse_imu_sample(f, &s)) {
        imu_stream_.push(s, now_s(), hello_, counters_);
      } else {
        ++counters_.frames_dropped;
      }
      break;
    }
    case bp::msg::kHello: {
      bp::Hello h{};
      if (bp::parse_hello(f, &h)) {
        handle_hello(h);
      } else {
        ++counters_.frames_dropped;
      }
      break;
    }
    default:
      ++counters_.frames_dropped;  // a type the firmware never sends
      break;
  }
}

void BridgeBus::handle_hello(const bp::Hello& h) noexcept {
  hello_ = h;
  if (want_type_ == bp::msg::kHello) {
    got_ = true;
    awaiting_hello_ = false;
    imu_stream_.restart();
    return;
  }
  if (in_handshake_) {
    return;  // the answer to an earlier request of the handshake
  }
  // Unasked: the firmware restarted (power, reset button, watchdog).
  ++counters_.firmware_resets_seen;
  imu_stream_.restart();
  if (link_.state() == DeviceState::active || link_.state() == DeviceState::inactive) {
    link_.set_error("firmware bridge on %s restarted (reset cause 0x%02X): probe again",
                    link_.name().c_str(), h.reset_cause);
    link_.enter_fault(DeviceFault::device_error);
  }
}

void BridgeBus::handle_ack(const bp::Ack& a) noexcept {
  if (want_type_ == bp::msg::kAck && a.seq == want_seq_ && a.type == want_ack_type_) {
    got_ = true;
    got_ack_ = a;
    return;
  }
  // An Ack of a write_targets: the oldest outstanding, or a later one
  // (whose predecessors were lost: their frames never reached the firmware).
  for (std::size_t k = 0; k < pending_count_; ++k) {
    const Pending& p = pending_[(pending_head_ + k) % kMaxPending];
    if (p.seq != a.seq || a.type != bp::msg::kSetPulses) {
      continue;
    }
    link_.counters().failed_transactions += k;  // lost on the way
    pending_head_ = (pending_head_ + k + 1) % kMaxPending;
    pending_count_ -= k + 1;
    if (a.result == bp::result::kOk) {
      last_ack_s_ = now_s();
      link_.note_success();
    } else if (link_.state() == DeviceState::active) {
      ++link_.counters().device_errors;
      link_.set_error("firmware bridge on %s: SetPulses %s", link_.name().c_str(),
                      result_text(a.result));
      link_.enter_fault(a.result == bp::result::kRefusedEstop ||
                                a.result == bp::result::kRefusedFailsafe
                            ? DeviceFault::device_error
                            : DeviceFault::rejected_command);
    }
    return;
  }
  ++counters_.acks_late;
}

void BridgeBus::handle_status(const bp::Status& s) noexcept {
  status_ = s;
  if (want_type_ == bp::msg::kStatus) {
    got_ = true;
  }
  if (link_.state() != DeviceState::active) {
    return;
  }
  if ((s.flags & bp::flag::kFailsafeActive) != 0) {
    ++link_.counters().device_errors;
    link_.set_error(
        "firmware bridge on %s tripped its failsafe (%s): the servos are in the safe "
        "state; clear_fault() acknowledges it",
        link_.name().c_str(), failsafe_text(s.failsafe_reason));
    link_.enter_fault(DeviceFault::device_error);
  } else if ((s.flags & bp::flag::kEstopLatched) != 0) {
    ++link_.counters().device_errors;
    link_.set_error("firmware bridge on %s has its e-stop latched: clear_estop() acknowledges it",
                    link_.name().c_str());
    link_.enter_fault(DeviceFault::device_error);
  }
}

void BridgeBus::expire_pending() noexcept {
  const double now = now_s();
  const double limit = deadline_s(2U + 2U * span_ + 8U, kAckWireBytes);
  bool expired = false;
  while (pending_count_ > 0 && now - pending_[pending_head_].sent_s > limit) {
    pending_head_ = (pending_head_ + 1) % kMaxPending;
    --pending_count_;
    ++link_.counters().timeouts;
    ++link_.counters().failed_transactions;
    expired = true;
  }
  if ((expired || pending_count_ > 0) && now - last_ack_s_ > options_.ack_stall_s &&
      link_.state() == DeviceState::active) {
    link_.set_error("firmware bridge on %s stopped acknowledging SetPulses (none for %.0f ms)",
                    link_.name().c_str(), 1000.0 * (now - last_ack_s_));
    link_.enter_fault(DeviceFault::timeout);
  }
}

// --- the ServoBus seam -------------------------------------------------------

bool BridgeBus::to_ticks(const Units& units, std::array<std::uint16_t, 3>* ticks) noexcept {
  for (std::size_t j = 0; j < 3; ++j) {
    const double u = units[j];
    if (!std::isfinite(u) || u < min_units_[j] - kUnitsTolerance ||
        u > max_units_[j] + kUnitsTolerance) {
      ++link_.counters().rejected_targets;
      link_.set_error(
          "bridge: joint %zu ('%s') target %.4f us is not within %.1f..%.1f us: nothing was "
          "written",
          j, joint_names_[j].c_str(), u, min_units_[j], max_units_[j]);
      return false;
    }
    // To the nearest tick within the limits sent at open (rounded inwards).
    const double lo = std::ceil(min_units_[j] * 2.0 - 1e-9);
    const double hi = std::floor(max_units_[j] * 2.0 + 1e-9);
    (*ticks)[j] = static_cast<std::uint16_t>(std::clamp(std::round(u * 2.0), lo, hi));
  }
  return true;
}

std::size_t BridgeBus::encode_pulses(const std::array<std::uint16_t, 3>& ticks) noexcept {
  // One SetPulses over the joints' channels; a channel between them that
  // no joint uses gets 0 (off), as it already is.
  bp::SetPulses m{};
  m.first = first_channel_;
  m.count = span_;
  for (std::size_t j = 0; j < 3; ++j) {
    m.ticks[channels_[j] - first_channel_] = ticks[j];
  }
  return bp::pack_set_pulses(m, payload_.data());
}

bool BridgeBus::activate(const Units& hold_units) noexcept {
  const DeviceState s = link_.state();
  if (s != DeviceState::inactive && s != DeviceState::active) {
    ++link_.counters().rejected_targets;
    return false;
  }
  std::array<std::uint16_t, 3> ticks{};
  if (!to_ticks(hold_units, &ticks)) {
    return false;
  }
  const std::size_t n = encode_pulses(ticks);
  std::uint8_t result = 0;
  const Attempt a = command(bp::msg::kSetPulses, payload_.data(), n, &result);
  if (a != Attempt::ok) {
    link_.set_error("firmware bridge on %s: activation failed (%s)", link_.name().c_str(),
                    describe(a));
    return false;
  }
  if (result != bp::result::kOk) {
    ++link_.counters().device_errors;
    link_.set_error("firmware bridge on %s: activation %s", link_.name().c_str(),
                    result_text(result));
    if (result == bp::result::kClamped) {
      // Cannot happen with the limits set at open; never leave it pulsing
      // somewhere else than asked.
      std::uint8_t r = 0;
      static_cast<void>(command(bp::msg::kOutputsOff, nullptr, 0, &r));
    }
    if (link_.state() == DeviceState::active) {
      link_.set_state(DeviceState::inactive);
    }
    return false;
  }
  last_units_ = hold_units;
  pending_count_ = 0;
  last_ack_s_ = now_s();
  link_.set_state(DeviceState::active);
  return true;
}

void BridgeBus::deactivate() noexcept {
  const DeviceState s = link_.state();
  if (s == DeviceState::reconnecting || s == DeviceState::unconfigured) {
    return;
  }
  std::uint8_t result = 0;
  const Attempt a = command(bp::msg::kOutputsOff, nullptr, 0, &result);
  pending_count_ = 0;
  if (link_.state() != DeviceState::active) {
    return;
  }
  if (a == Attempt::ok) {
    link_.set_state(DeviceState::inactive);
  } else {
    link_.set_error("firmware bridge on %s: OutputsOff was not acknowledged (%s)",
                    link_.name().c_str(), describe(a));
    link_.enter_fault(DeviceFault::timeout);
  }
}

bool BridgeBus::write_targets(const Units& units) noexcept {
  if (link_.state() != DeviceState::active) {
    ++link_.counters().rejected_targets;
    return false;
  }
  if (!poll() || link_.state() != DeviceState::active) {
    return false;
  }
  std::array<std::uint16_t, 3> ticks{};
  if (!to_ticks(units, &ticks)) {
    return false;
  }
  const std::size_t n = encode_pulses(ticks);
  if (pending_count_ == kMaxPending) {
    // Cannot happen at a sane tick rate (16 writes inside one deadline);
    // the oldest is counted as failed.
    pending_head_ = (pending_head_ + 1) % kMaxPending;
    --pending_count_;
    ++link_.counters().failed_transactions;
  }
  std::uint8_t seq = 0;
  ++link_.counters().transactions;
  if (send(bp::msg::kSetPulses, payload_.data(), n, &seq) != Attempt::ok) {
    ++link_.counters().failed_transactions;
    link_.note_failure(DeviceFault::timeout);
    return false;
  }
  pending_[(pending_head_ + pending_count_) % kMaxPending] = Pending{seq, now_s()};
  ++pending_count_;
  ++link_.counters().target_writes;
  last_units_ = units;
  return link_.state() == DeviceState::active;
}

std::optional<ServoBus::Units> BridgeBus::read_positions() noexcept {
  const DeviceState s = link_.state();
  if (s != DeviceState::inactive && s != DeviceState::active) {
    return std::nullopt;
  }
  return last_units_;
}

bool BridgeBus::poll() noexcept {
  if (link_.state() == DeviceState::reconnecting || !frames_.drain()) {
    return false;
  }
  expire_pending();
  return true;
}

bool BridgeBus::keep_alive() noexcept {
  if (link_.state() == DeviceState::reconnecting) {
    return false;
  }
  std::uint8_t seq = 0;
  if (send(bp::msg::kHeartbeat, nullptr, 0, &seq) == Attempt::link_lost) {
    return false;
  }
  return poll();
}

bool BridgeBus::estop() noexcept {
  if (link_.state() == DeviceState::reconnecting) {
    return false;
  }
  std::uint8_t seq = 0;
  const Attempt a = send(bp::msg::kEstop, nullptr, 0, &seq);
  link_.set_error("firmware bridge on %s: e-stop sent: the firmware holds it until clear_estop()",
                  link_.name().c_str());
  pending_count_ = 0;
  link_.enter_fault(DeviceFault::device_error);
  return a == Attempt::ok;
}

// --- setup-time recovery -------------------------------------------------------

Status BridgeBus::reconnect() {
  return link_.reconnect("firmware bridge on", [this] { return probe(); });
}

Status BridgeBus::clear_fault() {
  return link_.clear_fault("firmware bridge on", [this] { return probe(); });
}

DeviceStatus BridgeBus::status() const {
  return link_.status("the firmware bridge on " + link_.name());
}

Status BridgeBus::clear_estop() {
  if (link_.state() == DeviceState::reconnecting) {
    return Error{ErrorCode::invalid_state,
                 "firmware bridge on " + link_.name() + ": the link is lost: reconnect() first"};
  }
  std::uint8_t result = 0;
  const std::uint8_t n = bp::pack_clear(bp::clear::kEstop, payload_.data());
  const Attempt a = command(bp::msg::kClear, payload_.data(), n, &result);
  if (a != Attempt::ok || result != bp::result::kOk) {
    return probe_error(a == Attempt::ok ? ErrorCode::device : error_code_of(a),
                       "firmware bridge on " + link_.name() + ": clearing the e-stop failed (" +
                           (a == Attempt::ok ? result_text(result) : describe(a)) + ")");
  }
  return probe();
}

}  // namespace swingspin::drivers
