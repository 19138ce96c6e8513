// The hand-off between an orientation sensor's background reader thread and
// the control tick, shared by the BNO055 and HID drivers: the newest sample
// behind a seqlock (no mutex), and the staleness rule.
//
// Staleness (the heuristic, in one place). With T the sensor's sample
// period and N = stale_after_periods (default 3), the sensor is stale at
// time `now` when
//   (a) no new sample has arrived for more than N * T: now - t_newest > N T
//       (before the first sample, counted from the start of streaming), or
//   (b) the output has been bit-identical for more than N * T while the
//       fusion is supposed to run (detect_frozen): now - t_changed > N T,
//       where t_changed is the arrival time of the first sample that carried
//       the current raw value. A fused sensor's output flickers in its last
//       bits even at rest (sensor noise goes through the filter), so N
//       identical periods mean a frozen fusion, not a still limb. A sensor
//       quantised so coarsely that it can repeat at rest should run with
//       detect_frozen off (or a larger N).
// A sensor that polls twice within one output period legitimately sees the
// same value twice: that is one period, well inside N = 3.
//
// Threading: exactly one writer thread (the sensor's reader) calls start()
// and publish(); any number of threads call the const members. Execution
// context: every member is noexcept, allocation-free and lock-free; the const
// members are real-time safe (a reader retries while a publish is in
// progress, which takes a few nanoseconds: lock-free, not wait-free).
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <type_traits>

#include "swingspin/core/seams.hpp"

namespace swingspin::drivers {

/// A single-writer seqlock over a trivially copyable T. The value lives in
/// relaxed atomic words, so concurrent loads and stores are race-free in
/// the C++ memory model (no torn reads reach the caller: a load retries
/// until it sees the same even sequence before and after copying).
template <class T>
class LatestValue {
  static_assert(std::is_trivially_copyable_v<T>, "LatestValue holds trivially copyable values");

 public:
  /// One writer thread only.
  void store(const T& value) noexcept {
    const std::uint64_t s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    std::array<std::uint64_t, kWords> words{};
    std::memcpy(words.data(), &value, sizeof(T));
    for (std::size_t i = 0; i < kWords; ++i) {
      words_[i].store(words[i], std::memory_order_relaxed);
    }
    seq_.store(s + 2, std::memory_order_release);
  }

  /// The value last stored, or nullopt before the first store.
  [[nodiscard]] std::optional<T> load() const noexcept {
    for (;;) {
      const std::uint64_t s0 = seq_.load(std::memory_order_acquire);
      if (s0 == 0) {
        return std::nullopt;
      }
      if ((s0 & 1U) != 0) {
        continue;  // a store is in progress
      }
      std::array<std::uint64_t, kWords> words{};
      for (std::size_t i = 0; i < kWords; ++i) {
        words[i] = words_[i].load(std::memory_order_relaxed);
      }
      std::atomic_thread_fence(std::memory_order_acquire);
      if (seq_.load(std::memory_order_relaxed) == s0) {
        T value{};
        std::memcpy(&value, words.data(), sizeof(T));
        return value;
      }
    }
  }

 private:
  static constexpr std::size_t kWords = (sizeof(T) + 7) / 8;
  std::atomic<std::uint64_t> seq_{0};
  std::array<std::atomic<std::uint64_t>, kWords> words_{};
};

/// How a sensor decides it is stale (see the file comment); the period T
/// is given to OrientationFeed::start().
struct StalenessRule {
  int stale_after_periods = 3;  ///< N, >= 1
  bool detect_frozen = true;    ///< rule (b)
};

/// The newest orientation sample and its freshness, written by a sensor's
/// reader thread and read by the control tick.
class OrientationFeed {
 public:
  /// Raw sample values longer than this are compared by their first bytes.
  static constexpr std::size_t kMaxRawBytes = 32;

  explicit OrientationFeed(const StalenessRule& rule) noexcept : rule_(rule) {}

  // Writer side (the thread that polls the sensor) ---------------------------

  /// Streaming (re)starts at `t_s` with sample period `period_s` (> 0):
  /// ages count from here until the first sample, and the previous sample
  /// is forgotten.
  void start(double t_s, double period_s) noexcept;
  /// A new sample that arrived at `t_s`. `raw` is the sample's undecoded
  /// value (the register or report bytes), compared bit for bit with the
  /// previous sample's for the frozen-output rule.
  void publish(double t_s, const Rotation& q_world_imu, std::optional<std::uint8_t> calibration,
               std::span<const std::uint8_t> raw) noexcept;

  // Readers (any thread) ----------------------------------------------------

  /// The newest sample, whatever its age; nullopt before the first.
  [[nodiscard]] std::optional<OrientationSample> newest() const noexcept;
  /// Time since the newest sample arrived (since start() before the first);
  /// nullopt before start().
  [[nodiscard]] std::optional<double> age_s(double now_s) const noexcept;
  /// The staleness rule at `now_s`; false before start().
  [[nodiscard]] bool stale(double now_s) const noexcept;
  /// The period given to start(); nullopt before.
  [[nodiscard]] std::optional<double> period_s() const noexcept;
  [[nodiscard]] const StalenessRule& rule() const noexcept { return rule_; }

 private:
  struct Snapshot {
    double start_s;
    double period_s;
    double t_s;
    double t_changed_s;
    double w;
    double x;
    double y;
    double z;
    std::uint8_t calibration;
    bool has_calibration;
    bool has_sample;
  };
  StalenessRule rule_;
  LatestValue<Snapshot> latest_;
  // Writer-only state.
  Snapshot writer_{};
  std::array<std::uint8_t, kMaxRawBytes> last_raw_{};
  std::size_t last_raw_size_ = 0;
};

}  // namespace swingspin::drivers
