#include "swingspin/drivers/servo_link.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <utility>

namespace swingspin::drivers {

ErrorCode error_code_of(Attempt attempt) noexcept {
  switch (attempt) {
    case Attempt::timeout:
      return ErrorCode::timeout;
    case Attempt::link_lost:
    case Attempt::io_error:
      return ErrorCode::io;
    case Attempt::ok:
    case Attempt::bad_reply:
    case Attempt::rejected:
      break;
  }
  return ErrorCode::device;
}

const char* describe(Attempt attempt) noexcept {
  switch (attempt) {
    case Attempt::timeout:
      return "no reply in time";
    case Attempt::bad_reply:
      return "replies that fail their checks";
    case Attempt::io_error:
      return "an I/O error";
    case Attempt::link_lost:
      return "the link was lost";
    case Attempt::rejected:
      return "the device refused the command";
    case Attempt::ok:
      break;
  }
  return "success";
}

Status check_link_options(const LinkOptions& options, std::string_view who) {
  const std::string prefix(who);
  if (!std::isfinite(options.reply_timeout_s) || options.reply_timeout_s <= 0.0 ||
      options.reply_timeout_s > 5.0) {
    return Error{ErrorCode::out_of_range, prefix + ": reply_timeout_s " +
                                              std::to_string(options.reply_timeout_s) +
                                              " is outside (0, 5] s"};
  }
  if (options.retries < 0 || options.retries > 10) {
    return Error{ErrorCode::out_of_range,
                 prefix + ": retries " + std::to_string(options.retries) + " is outside 0..10"};
  }
  if (options.failure_threshold < 1 || options.failure_threshold > 100) {
    return Error{ErrorCode::out_of_range, prefix + ": failure_threshold " +
                                              std::to_string(options.failure_threshold) +
                                              " is outside 1..100"};
  }
  return {};
}

ServoLink::ServoLink(std::unique_ptr<ByteStream> stream, StreamOpener opener,
                     const LinkOptions& options)
    : stream_(std::move(stream)), opener_(std::move(opener)), options_(options) {
  if (stream_) {
    name_ = stream_->name();
  }
}

Result<std::unique_ptr<ByteStream>> ServoLink::open_stream(std::unique_ptr<ByteStream> stream,
                                                           const StreamOpener& opener,
                                                           std::string_view who) {
  if (stream) {
    return stream;
  }
  if (!opener) {
    return Error{ErrorCode::usage, std::string(who) + ": neither a stream nor an opener was given"};
  }
  auto opened = opener();
  if (!opened) {
    return opened.error();
  }
  if (!opened.value()) {
    return Error{ErrorCode::io, std::string(who) + ": the opener returned no stream"};
  }
  return std::move(opened).value();
}

Status ServoLink::reconnect(std::string_view who, const std::function<Status()>& probe) {
  if (state_ == DeviceState::active) {
    return Error{ErrorCode::invalid_state,
                 std::string(who) + " " + name_ + ": reconnect while Active; deactivate first"};
  }
  if (auto s = reopen(); !s) {
    set_error(s.error().message);
    return s;
  }
  if (auto s = probe(); !s) {
    return s;
  }
  ++counters_.reconnects;
  return {};
}

Status ServoLink::clear_fault(std::string_view who, const std::function<Status()>& probe) {
  switch (state_) {
    case DeviceState::inactive:
    case DeviceState::active:
      return {};
    case DeviceState::reconnecting:
    case DeviceState::unconfigured:
      return Error{ErrorCode::invalid_state,
                   std::string(who) + " " + name_ +
                       ": the link is lost; reconnect() instead of clear_fault()"};
    case DeviceState::fault:
      break;
  }
  // The probe gets the whole budget of a start (see the top of the header).
  consecutive_failures_ = 0;
  return probe();
}

DeviceStatus ServoLink::status(std::string name) const {
  DeviceStatus st;
  st.name = std::move(name);
  st.state = state_;
  st.fault = fault_;
  st.last_error = std::string(last_error());
  DeviceCounters& c = st.counters;
  c.transactions = counters_.transactions;
  c.retries = counters_.retries;
  c.timeouts = counters_.timeouts;
  c.crc_errors = counters_.crc_errors;
  c.bad_replies = counters_.bad_replies;
  c.io_errors = counters_.io_errors;
  c.discarded_bytes = counters_.discarded_bytes;
  c.failed_transactions = counters_.failed_transactions;
  c.device_errors = counters_.device_errors;
  c.link_losses = counters_.link_losses;
  c.reconnects = counters_.reconnects;
  return st;
}

bool ServoLink::note_folded_health_check(bool wrote) noexcept {
  if (!wrote) {
    return false;  // the targets never went out: the check stays due
  }
  ++counters_.target_writes;
  ++counters_.health_checks;
  writes_since_check_ = 0;
  return true;
}

bool ServoLink::saw_line_noise(const ServoLinkCounters& before) const noexcept {
  return counters_.crc_errors > before.crc_errors || counters_.bad_replies > before.bad_replies ||
         counters_.discarded_bytes > before.discarded_bytes;
}

std::string ServoLink::line_noise_note(const ServoLinkCounters& before) const {
  if (!saw_line_noise(before)) {
    return {};
  }
  const std::uint64_t crc = counters_.crc_errors - before.crc_errors;
  const std::uint64_t bad = counters_.bad_replies - before.bad_replies;
  const std::uint64_t garbage = counters_.discarded_bytes - before.discarded_bytes;
  std::string what;
  const auto add = [&what](std::uint64_t n, const char* one, const char* many) {
    if (n == 0) {
      return;
    }
    what += what.empty() ? "" : ", ";
    what += std::to_string(n) + " " + (n == 1 ? one : many);
  };
  add(crc, "CRC error", "CRC errors");
  add(bad - std::min(bad, crc), "other malformed reply", "other malformed replies");
  add(garbage, "byte of garbage", "bytes of garbage");
  return "; the line corrupted the traffic (" + what +
         "): line noise, not a setting of the device: check the cable and its connectors, its "
         "length and termination, the ground between the devices and the adapter, and that the "
         "baud rate is one the adapter keeps accurately";
}

void ServoLink::set_state(DeviceState state) noexcept {
  state_ = state;
  if (state == DeviceState::inactive || state == DeviceState::active) {
    fault_ = DeviceFault::none;
  }
}

// va_list is an array type on x86-64; its decay into vsnprintf is how the C
// interface is meant to be used.
// NOLINTBEGIN(cppcoreguidelines-pro-bounds-array-to-pointer-decay)
void ServoLink::set_error(const char* format, ...) noexcept {
  std::va_list args;
  va_start(args, format);
  const int n = std::vsnprintf(error_.data(), error_.size(), format, args);
  va_end(args);
  error_size_ = n < 0 ? 0 : std::min(static_cast<std::size_t>(n), error_.size() - 1);
}
// NOLINTEND(cppcoreguidelines-pro-bounds-array-to-pointer-decay)

void ServoLink::set_error(std::string_view message) noexcept {
  error_size_ = std::min(message.size(), error_.size() - 1);
  if (error_size_ > 0) {
    std::memcpy(error_.data(), message.data(), error_size_);
  }
  error_[error_size_] = '\0';
}

void ServoLink::set_release_packet(std::span<const std::uint8_t> bytes) noexcept {
  release_size_ = std::min(bytes.size(), release_.size());
  std::copy_n(bytes.begin(), release_size_, release_.begin());
}

bool ServoLink::prepare() noexcept {
  if (!stream_) {
    lose_link();
    return false;
  }
  const int waiting = stream_->input_waiting();
  if (waiting < 0) {
    lose_link();
    return false;
  }
  if (waiting > 0 && flush_before_attempts_) {
    counters_.discarded_bytes += static_cast<std::uint64_t>(waiting);
    stream_->flush_input();
  }
  return true;
}

Attempt ServoLink::from_io(IoStatus status) noexcept {
  switch (status) {
    case IoStatus::ok:
      return Attempt::ok;
    case IoStatus::timeout:
      return Attempt::timeout;
    case IoStatus::link_lost:
      return Attempt::link_lost;
    case IoStatus::error:
      return Attempt::io_error;
  }
  return Attempt::io_error;
}

DeviceFault ServoLink::fault_of(Attempt attempt) noexcept {
  switch (attempt) {
    case Attempt::bad_reply:
      return DeviceFault::bad_reply;
    case Attempt::rejected:
      return DeviceFault::rejected_command;
    case Attempt::link_lost:
      return DeviceFault::link_lost;
    case Attempt::ok:
    case Attempt::timeout:
    case Attempt::io_error:
      break;
  }
  return DeviceFault::timeout;
}

Attempt ServoLink::write(std::span<const std::uint8_t> bytes, double timeout_s) noexcept {
  if (!stream_) {
    return Attempt::link_lost;
  }
  return from_io(stream_->write(bytes, timeout_s).status);
}

Attempt ServoLink::read(std::span<std::uint8_t> buf, double timeout_s, std::size_t* got) noexcept {
  if (!stream_) {
    return Attempt::link_lost;
  }
  const IoResult r = stream_->read(buf, timeout_s);
  if (got != nullptr) {
    *got = r.bytes;
  }
  return from_io(r.status);
}

Attempt ServoLink::read_some(std::span<std::uint8_t> buf, std::size_t at_least, double timeout_s,
                             std::size_t* got) noexcept {
  if (!stream_) {
    return Attempt::link_lost;
  }
  const IoResult r = stream_->read_some(buf, at_least, timeout_s);
  if (got != nullptr) {
    *got = r.bytes;
  }
  return from_io(r.status);
}

void ServoLink::note_failure(DeviceFault fault) noexcept {
  ++consecutive_failures_;
  if (consecutive_failures_ >= options_.failure_threshold &&
      (state_ == DeviceState::inactive || state_ == DeviceState::active)) {
    const std::string_view why = to_string(fault);
    set_error("%s: %d transactions in a row failed every attempt (the last: %.*s); fault latched%s",
              name_.c_str(), consecutive_failures_, static_cast<int>(why.size()), why.data(),
              fault == DeviceFault::bad_reply
                  ? ": the replies failed their checks (line noise, or another baud rate)"
                  : "");
    enter_fault(fault);
  }
}

void ServoLink::enter_fault(DeviceFault fault) noexcept {
  if (state_ == DeviceState::reconnecting) {
    return;
  }
  const bool entering = state_ != DeviceState::fault;
  state_ = DeviceState::fault;
  fault_ = fault;
  if (entering && release_size_ > 0 && stream_) {
    // One best-effort write, no retries: the device may be the problem.
    const IoStatus s =
        stream_->write(std::span(release_.data(), release_size_), options_.reply_timeout_s).status;
    if (s == IoStatus::link_lost) {
      lose_link();
    }
  }
}

void ServoLink::lose_link() noexcept {
  if (state_ != DeviceState::reconnecting) {
    ++counters_.link_losses;
  }
  state_ = DeviceState::reconnecting;
  fault_ = DeviceFault::link_lost;
}

Status ServoLink::reopen() {
  if (!opener_) {
    return Error{ErrorCode::io, "cannot reconnect " + (name_.empty() ? "the device" : name_) +
                                    ": the bus was made without an opener"};
  }
  auto opened = opener_();
  if (!opened) {
    return opened.error();
  }
  if (!opened.value()) {
    return Error{ErrorCode::io, "cannot reconnect " + name_ + ": the opener returned no stream"};
  }
  stream_ = std::move(opened.value());
  name_ = stream_->name();
  consecutive_failures_ = 0;
  return {};
}

double ServoLink::now_s() noexcept {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace swingspin::drivers
