// BridgeFrameLink (bridge_link.hpp): frames in and out of the firmware
// bridge's stream.
#include "swingspin/drivers/bridge_link.hpp"

#include <algorithm>
#include <span>

namespace swingspin::drivers {

namespace bp = swingspin::bridge;

double BridgeFrameLink::now_s() const noexcept {
  return clock_ != nullptr ? clock_->now_s() : ServoLink::now_s();
}

Attempt BridgeFrameLink::send(std::uint8_t type, const std::uint8_t* payload, std::size_t len,
                              std::uint8_t* seq, double timeout_s) noexcept {
  *seq = seq_;
  const std::size_t n = bp::encode_frame(type, seq_, payload, len, tx_.data(), tx_.size());
  seq_ = static_cast<std::uint8_t>(seq_ + 1U);
  if (n == 0) {
    return Attempt::bad_reply;  // unreachable: payloads are packed by the bus
  }
  const Attempt a =
      link_.write(std::span(tx_.data(), n), timeout_s + ServoLink::wire_time_s(n, baud_));
  if (a == Attempt::link_lost) {
    link_.lose_link();
  }
  return a;
}

Attempt BridgeFrameLink::send_delimiter(double timeout_s) noexcept {
  const std::uint8_t delimiter = bp::kDelimiter;
  const Attempt a =
      link_.write(std::span(&delimiter, 1), timeout_s + ServoLink::wire_time_s(1, baud_));
  if (a == Attempt::link_lost) {
    link_.lose_link();
  }
  return a;
}

void BridgeFrameLink::push(std::uint8_t byte) noexcept {
  const bp::RxEvent e = rx_.push(byte, &frame_);
  if (e == bp::RxEvent::frame) {
    ++counters_.frames_received;
    sink_.on_frame(frame_);
  } else if (e != bp::RxEvent::none) {
    ++counters_.frames_dropped;
    if (e == bp::RxEvent::bad_crc) {
      ++link_.counters().crc_errors;
    }
  }
}

bool BridgeFrameLink::drain() noexcept {
  if (!link_.has_stream()) {
    return false;
  }
  ByteStream& s = link_.stream();
  for (;;) {
    const int waiting = s.input_waiting();
    if (waiting < 0) {
      link_.lose_link();
      return false;
    }
    if (waiting == 0) {
      return true;
    }
    const std::size_t n = std::min(in_.size(), static_cast<std::size_t>(waiting));
    const IoResult r = s.read(std::span(in_.data(), n), 0.0);
    if (r.status == IoStatus::link_lost) {
      link_.lose_link();
      return false;
    }
    for (std::size_t i = 0; i < r.bytes; ++i) {
      push(in_[i]);
    }
    if (r.bytes < n) {
      return true;
    }
  }
}

Attempt BridgeFrameLink::wait_until(const bool& done, double timeout_s) noexcept {
  const double end = now_s() + timeout_s;
  for (;;) {
    if (!drain()) {
      return Attempt::link_lost;
    }
    if (done) {
      return Attempt::ok;
    }
    const double remaining = end - now_s();
    if (!(remaining > 0.0)) {
      return Attempt::timeout;
    }
    std::uint8_t b = 0;
    const IoResult r = link_.stream().read(std::span(&b, 1), remaining);
    if (r.status == IoStatus::link_lost) {
      link_.lose_link();
      return Attempt::link_lost;
    }
    if (r.status == IoStatus::error) {
      return Attempt::io_error;
    }
    if (r.bytes == 1) {
      push(b);
    } else if (r.status == IoStatus::timeout) {
      return done ? Attempt::ok : Attempt::timeout;  // the stream waited the remaining time
    }
  }
}

bool BridgeFrameLink::discard_input() noexcept {
  rx_.reset();
  if (!link_.has_stream()) {
    return false;
  }
  const int waiting = link_.stream().input_waiting();
  if (waiting < 0) {
    link_.lose_link();
    return false;
  }
  if (waiting > 0) {
    link_.counters().discarded_bytes += static_cast<std::uint64_t>(waiting);
    link_.stream().flush_input();
  }
  return true;
}

}  // namespace swingspin::drivers
