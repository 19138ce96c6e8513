// A byte stream between a driver and a cooperating device model (the test
// suite's stand-ins: FakeDynamixelBus, FakeMaestro, FakeBridge,
// ScriptedChip), with the fuzzer's bytes deciding what happens to each
// reply on its way back: kept, lost, cut short, a bit flipped, a byte
// replaced, garbage put in, sent twice, held back until the next request,
// or the link lost. When the input is used up every reply passes
// untouched, so the driver gets as far as the model lets it: through
// open() to write_targets(), which raw bytes alone rarely reach.
//
// Time: a read that cannot be satisfied returns at once (timeout) and moves
// the clock on by the time the driver was willing to wait, as if it had
// waited; sleeping moves it too. Nothing here waits on the wall clock.
#pragma once

#include <algorithm>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "fuzz_input.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/core/seams.hpp"
#include "swingspin/drivers/byte_stream.hpp"

namespace swingspin::fuzz {

using Bytes = std::vector<std::uint8_t>;

/// A clock that only moves when someone waits on it.
class FuzzClock final : public Clock {
 public:
  [[nodiscard]] double now_s() const noexcept override { return t_s; }
  void sleep_until(double t) noexcept override { t_s = t > t_s ? t : t_s; }
  void wait(double seconds) noexcept {
    if (seconds > 0.0 && seconds < 1e6) {
      t_s += seconds;
    }
  }
  double t_s = 1000.0;
};

class FuzzedStream final : public drivers::ByteStream {
 public:
  using Responder = std::function<Bytes(const Bytes& written)>;

  FuzzedStream(Responder responder, FuzzInput& input, FuzzClock* clock)
      : responder_(std::move(responder)), input_(input), clock_(clock) {}

  drivers::IoResult read(std::span<std::uint8_t> buf, double timeout_s) noexcept override {
    if (link_lost_ && pending_.empty()) {
      return {drivers::IoStatus::link_lost, 0, 0};
    }
    const std::size_t n = std::min(buf.size(), pending_.size());
    std::copy_n(pending_.begin(), n, buf.begin());
    pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(n));
    if (n == buf.size()) {
      return {drivers::IoStatus::ok, n, 0};
    }
    if (clock_ != nullptr) {
      clock_->wait(timeout_s);
    }
    return {link_lost_ ? drivers::IoStatus::link_lost : drivers::IoStatus::timeout, n, 0};
  }

  drivers::IoResult write(std::span<const std::uint8_t> bytes, double timeout_s) noexcept override {
    static_cast<void>(timeout_s);
    if (link_lost_) {
      return {drivers::IoStatus::link_lost, 0, 0};
    }
    if (!held_.empty()) {  // a late reply to the request before
      pending_.insert(pending_.end(), held_.begin(), held_.end());
      held_.clear();
    }
    Bytes reply = responder_(Bytes(bytes.begin(), bytes.end()));
    mangle(reply);
    pending_.insert(pending_.end(), reply.begin(), reply.end());
    return {drivers::IoStatus::ok, bytes.size(), 0};
  }

  drivers::IoResult drain() noexcept override {
    return {link_lost_ ? drivers::IoStatus::link_lost : drivers::IoStatus::ok, 0, 0};
  }
  void flush_input() noexcept override { pending_.clear(); }
  [[nodiscard]] int input_waiting() noexcept override {
    return link_lost_ ? -1 : static_cast<int>(pending_.size());
  }
  [[nodiscard]] const std::string& name() const noexcept override { return name_; }

  /// Bytes the device sends by itself (a firmware's unsolicited frames).
  void push(const Bytes& bytes) { pending_.insert(pending_.end(), bytes.begin(), bytes.end()); }

 private:
  void mangle(Bytes& reply) {
    const std::uint8_t op = input_.byte();
    const auto at = [&]() {
      return input_.integer<std::size_t>(0, reply.empty() ? 0 : reply.size() - 1);
    };
    switch (op & 0x0FU) {
      case 4:
        reply.clear();  // lost
        break;
      case 5:
        reply.resize(at());  // cut short
        break;
      case 6:
        if (!reply.empty()) {
          reply[at()] ^= static_cast<std::uint8_t>(1U << (input_.byte() & 7U));
        }
        break;
      case 7:
        if (!reply.empty()) {
          reply[at()] = input_.byte();
        }
        break;
      case 8: {  // garbage in front of it, or inside it
        const auto garbage = input_.bytes(input_.integer<std::size_t>(1, 8));
        reply.insert(reply.begin() + static_cast<std::ptrdiff_t>(at()), garbage.begin(),
                     garbage.end());
        break;
      }
      case 9: {  // sent twice
        const Bytes copy = reply;
        reply.insert(reply.end(), copy.begin(), copy.end());
        break;
      }
      case 10:
        link_lost_ = true;  // unplugged after this reply
        break;
      case 11:
        held_ = std::move(reply);  // late: it comes after the next request
        reply.clear();
        break;
      default:
        break;  // through untouched
    }
  }

  Responder responder_;
  FuzzInput& input_;
  FuzzClock* clock_;
  std::deque<std::uint8_t> pending_;
  Bytes held_;
  bool link_lost_ = false;
  std::string name_ = "fuzzed";
};

/// Targets for a bus fuzzer: each joint's mostly within its servo range
/// widened by `margin_units` either side, sometimes far out or not a
/// number (FuzzInput::mostly).
inline ServoBus::Units fuzzed_targets(FuzzInput& in, const RigDescription& rig,
                                      double margin_units) {
  ServoBus::Units u{};
  for (std::size_t j = 0; j < 3; ++j) {
    u[j] = in.mostly(rig.joints[j].servo.min_units - margin_units,
                     rig.joints[j].servo.max_units + margin_units);
  }
  return u;
}

}  // namespace swingspin::fuzz
