// The fuzz targets' view of one input: numbers, choices and text taken off
// the front of the bytes (choices) or the back (payloads), so that a small
// change in one stays a small change in what the harness does. Once the
// bytes are used up every read gives zero (the "do nothing unusual"
// choice), so a harness always runs to its end.
//
// FUZZ_CHECK(cond, ...) is the harnesses' assertion: it prints the message
// and aborts, which libFuzzer reports as a crash with the input saved.
#pragma once

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>

#define FUZZ_CHECK(cond, ...)                                                              \
  do {                                                                                     \
    if (!(cond)) {                                                                         \
      std::fprintf(stderr, "FUZZ_CHECK failed at %s:%d: %s\n", __FILE__, __LINE__, #cond); \
      std::fprintf(stderr, __VA_ARGS__);                                                   \
      std::fprintf(stderr, "\n");                                                          \
      std::abort();                                                                        \
    }                                                                                      \
  } while (false)

namespace swingspin::fuzz {

class FuzzInput {
 public:
  FuzzInput(const std::uint8_t* data, std::size_t size) noexcept : data_(data), size_(size) {}

  [[nodiscard]] bool empty() const noexcept { return front_ >= size_ - back_; }
  [[nodiscard]] std::size_t remaining() const noexcept { return size_ - back_ - front_; }

  /// One byte off the front (0 when none are left).
  std::uint8_t byte() noexcept { return empty() ? 0 : data_[front_++]; }

  /// An integer in [lo, hi] from as few front bytes as the range needs.
  template <class T>
  T integer(T lo, T hi) noexcept {
    static_assert(std::is_integral_v<T>);
    using U = std::make_unsigned_t<T>;
    const auto range = static_cast<std::uint64_t>(static_cast<U>(hi) - static_cast<U>(lo));
    std::uint64_t v = 0;
    for (std::uint64_t span = range; span != 0 && !empty(); span >>= 8U) {
      v = (v << 8U) | byte();
    }
    if (range != std::numeric_limits<std::uint64_t>::max()) {
      v %= range + 1;
    }
    return static_cast<T>(static_cast<U>(static_cast<U>(lo) + static_cast<U>(v)));
  }

  bool boolean() noexcept { return (byte() & 1U) != 0; }

  /// A value in [lo, hi] (lo when the input is used up).
  double real(double lo, double hi) noexcept {
    const auto v = integer<std::uint32_t>(0, std::numeric_limits<std::uint32_t>::max());
    return lo + (hi - lo) * (static_cast<double>(v) / 4294967295.0);
  }

  /// Any double at all, NaN and the infinities among them (eight bytes).
  double any_double() noexcept {
    const auto bits = integer<std::uint64_t>(0, std::numeric_limits<std::uint64_t>::max());
    return std::bit_cast<double>(bits);
  }

  /// Mostly a value in [lo, hi]; one time in eight any double at all.
  double mostly(double lo, double hi) noexcept {
    return (byte() & 7U) == 7U ? any_double() : real(lo, hi);
  }

  /// Up to `n` bytes off the back (the payloads: replies, text).
  std::span<const std::uint8_t> bytes(std::size_t n) noexcept {
    n = std::min(n, remaining());
    back_ += n;
    return {data_ + (size_ - back_), n};
  }

  std::string text(std::size_t max_length) {
    const auto b = bytes(integer<std::size_t>(0, max_length));
    return {reinterpret_cast<const char*>(b.data()), b.size()};
  }

  /// Everything that is left, as one span.
  std::span<const std::uint8_t> rest() noexcept { return bytes(remaining()); }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t front_ = 0;
  std::size_t back_ = 0;
};

}  // namespace swingspin::fuzz
