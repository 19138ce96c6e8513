// A stand-in for the bridge firmware on an in-memory stream, for the
// driver's unit tests: it decodes what the driver writes with the shared
// protocol code and answers as PROTOCOL.md says the firmware does (Hello,
// Acks, Status), with switches for misbehaving (silence, refusals, a
// latched failsafe) and a way to push unsolicited frames (IMU samples, a
// Hello after a reset). The real firmware is tested in the loop on simavr
// (bridge_e2e_test.cpp); this is for exact bytes, timing and faults.
#pragma once

#include <algorithm>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "bridge_protocol.h"
#include "support/memory_stream.hpp"
#include "swingspin/core/seams.hpp"

namespace swingspin::bridge_test {

namespace bp = swingspin::bridge;
using Bytes = std::vector<std::uint8_t>;

/// A clock a test moves by hand.
class ManualClock final : public Clock {
 public:
  [[nodiscard]] double now_s() const noexcept override { return t; }
  void sleep_until(double t_s) noexcept override { t = t_s > t ? t_s : t; }
  double t = 100.0;
};

inline Bytes frame_bytes(std::uint8_t type, std::uint8_t seq, const Bytes& payload) {
  Bytes out(bp::kMaxWire);
  out.resize(bp::encode_frame(type, seq, payload.data(), payload.size(), out.data(), out.size()));
  return out;
}

class FakeBridge {
 public:
  /// Responder for MemoryStream.
  test::MemoryStream::Responder responder() {
    return [this](const Bytes& written) { return on_write(written); };
  }

  Bytes on_write(const Bytes& written) {
    Bytes reply;
    for (std::uint8_t b : written) {
      bp::Frame f{};
      if (rx_.push(b, &f) != bp::RxEvent::frame) {
        continue;
      }
      received.push_back(f);
      if (silent) {
        continue;
      }
      answer(f, reply);
    }
    return reply;
  }

  void answer(const bp::Frame& f, Bytes& reply) {
    std::uint8_t p[bp::kMaxPayload];
    auto ack = [&](std::uint8_t result) {
      bp::Ack a{f.type, f.seq, result};
      const std::uint8_t n = bp::pack_ack(a, p);
      if (!drop_acks) {
        append(reply, frame_bytes(bp::msg::kAck, seq_++, Bytes(p, p + n)));
      }
    };
    switch (f.type) {
      case bp::msg::kHelloRequest: {
        append(reply, before_hello);
        const std::uint8_t n = bp::pack_hello(hello, p);
        append(reply, frame_bytes(bp::msg::kHello, seq_++, Bytes(p, p + n)));
        break;
      }
      case bp::msg::kGetStatus: {
        const std::uint8_t n = bp::pack_status(status, p);
        append(reply, frame_bytes(bp::msg::kStatus, seq_++, Bytes(p, p + n)));
        break;
      }
      case bp::msg::kHeartbeat:
        break;
      case bp::msg::kClear: {
        std::uint8_t what = 0;
        if (bp::parse_clear(f, &what)) {
          if ((what & bp::clear::kFailsafe) != 0) {
            status.flags &= static_cast<std::uint8_t>(~bp::flag::kFailsafeActive);
            status.failsafe_reason = 0;
          }
          if ((what & bp::clear::kEstop) != 0) {
            status.flags &= static_cast<std::uint8_t>(~bp::flag::kEstopLatched);
          }
        }
        ack(bp::result::kOk);
        break;
      }
      case bp::msg::kSetPulses: {
        bp::SetPulses m{};
        if (!bp::parse_set_pulses(f, &m)) {
          ack(bp::result::kBadLength);
        } else if ((status.flags & bp::flag::kEstopLatched) != 0) {
          ack(bp::result::kRefusedEstop);
        } else if ((status.flags & bp::flag::kFailsafeActive) != 0) {
          ack(bp::result::kRefusedFailsafe);
        } else {
          last_pulses = m;
          ack(pulses_result);
        }
        break;
      }
      case bp::msg::kEstop:
        status.flags |= bp::flag::kEstopLatched;
        ack(bp::result::kOk);
        break;
      default:
        ack(bp::result::kOk);
        break;
    }
  }

  /// The wire bytes of a frame the fake sends by itself (its next seq).
  Bytes unsolicited(std::uint8_t type, const Bytes& payload) {
    return frame_bytes(type, seq_++, payload);
  }
  Bytes hello_frame() {
    std::uint8_t p[bp::kMaxPayload];
    const std::uint8_t n = bp::pack_hello(hello, p);
    return unsolicited(bp::msg::kHello, Bytes(p, p + n));
  }
  /// The firmware starts again: its own frames are numbered from 0, and it
  /// forgets a partial frame.
  void restart(std::uint8_t reset_cause) {
    seq_ = 0;
    rx_.reset();
    hello.reset_cause = reset_cause;
  }
  /// Frames the fake sends by itself (appear as input at once).
  void push(test::MemoryStream& s, std::uint8_t type, const Bytes& payload) {
    const Bytes w = unsolicited(type, payload);
    s.input.insert(s.input.end(), w.begin(), w.end());
  }
  void push_imu(test::MemoryStream& s, const bp::ImuSample& x) {
    std::uint8_t p[bp::kMaxPayload];
    const std::uint8_t n = bp::pack_imu_sample(x, p);
    push(s, bp::msg::kImuSample, Bytes(p, p + n));
  }
  void push_status(test::MemoryStream& s) {
    std::uint8_t p[bp::kMaxPayload];
    const std::uint8_t n = bp::pack_status(status, p);
    push(s, bp::msg::kStatus, Bytes(p, p + n));
  }

  /// The frames of `type` received, in order.
  std::vector<bp::Frame> of_type(std::uint8_t type) const {
    std::vector<bp::Frame> out;
    for (const bp::Frame& f : received) {
      if (f.type == type) {
        out.push_back(f);
      }
    }
    return out;
  }

  bp::Hello hello{1, 1, 0, bp::mcu::kAtmega328p, 8, bp::reset_cause::kPowerOn, 500, 8192, 655};
  bp::Status status{};
  bool silent = false;
  bool drop_acks = false;
  /// Sent before every Hello that answers a HelloRequest (old output the
  /// board still had queued).
  Bytes before_hello;
  std::uint8_t pulses_result = bp::result::kOk;
  std::optional<bp::SetPulses> last_pulses;
  std::vector<bp::Frame> received;

 private:
  static void append(Bytes& to, const Bytes& from) {
    to.insert(to.end(), from.begin(), from.end());
  }
  bp::FrameReceiver rx_;
  std::uint8_t seq_ = 0;
};

/// A board on a port whose opening resets it, as an Arduino Uno's DTR
/// line does, in the ManualClock's time: until boot_at_s the bootloader
/// runs and eats whatever arrives (counted in lost_bytes); at boot_at_s the
/// firmware starts (FakeBridge::restart) and sends its start-up Hello;
/// from then on the fake answers. Reads wait on the clock as a port's read
/// waits (the clock advances by the time a read waits, up to its timeout).
/// `in_flight` is old output that reaches the host just after it flushed
/// its input (bytes already on their way over USB). Without boot_at_s the
/// board was not reset and answers at once.
class BootingStream final : public drivers::ByteStream {
 public:
  BootingStream(FakeBridge& fake, ManualClock& clock) : fake_(fake), clock_(clock) {}

  std::optional<double> boot_at_s;
  std::uint8_t boot_reset_cause = bp::reset_cause::kExternal;
  Bytes in_flight;
  std::uint64_t lost_bytes = 0;
  int flushes = 0;

  drivers::IoResult read(std::span<std::uint8_t> buf, double timeout_s) noexcept override {
    const double end = clock_.t + (timeout_s > 0.0 ? timeout_s : 0.0);
    boot_if_due();
    while (input_.size() < buf.size() && boot_at_s && *boot_at_s <= end) {
      clock_.t = std::max(clock_.t, *boot_at_s);
      boot_if_due();
    }
    std::size_t n = 0;
    while (n < buf.size() && !input_.empty()) {
      buf[n++] = input_.front();
      input_.pop_front();
    }
    if (n == buf.size()) {
      return {drivers::IoStatus::ok, n, 0};
    }
    clock_.t = std::max(clock_.t, end);  // waited the whole timeout
    return {drivers::IoStatus::timeout, n, 0};
  }
  drivers::IoResult write(std::span<const std::uint8_t> bytes,
                          double /*timeout_s*/) noexcept override {
    boot_if_due();
    if (boot_at_s) {
      lost_bytes += bytes.size();  // the bootloader has the line
    } else {
      const Bytes reply = fake_.on_write(Bytes(bytes.begin(), bytes.end()));
      input_.insert(input_.end(), reply.begin(), reply.end());
    }
    return {drivers::IoStatus::ok, bytes.size(), 0};
  }
  drivers::IoResult drain() noexcept override { return {}; }
  void flush_input() noexcept override {
    ++flushes;
    input_.clear();
    input_.insert(input_.end(), in_flight.begin(), in_flight.end());
    in_flight.clear();
  }
  [[nodiscard]] int input_waiting() noexcept override {
    boot_if_due();
    return static_cast<int>(input_.size());
  }
  [[nodiscard]] const std::string& name() const noexcept override { return name_; }
  /// Old output waiting at open (what the OS held before the port opened).
  void preload(const Bytes& b) { input_.insert(input_.end(), b.begin(), b.end()); }

 private:
  void boot_if_due() {
    if (boot_at_s && clock_.t >= *boot_at_s) {
      boot_at_s.reset();
      fake_.restart(boot_reset_cause);
      const Bytes h = fake_.hello_frame();
      input_.insert(input_.end(), h.begin(), h.end());
    }
  }

  FakeBridge& fake_;
  ManualClock& clock_;
  std::deque<std::uint8_t> input_;
  std::string name_ = "booting board";
};

}  // namespace swingspin::bridge_test
