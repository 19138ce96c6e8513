// Pololu Maestro replies and unit conversions (maestro_protocol.hpp) from
// any bytes and numbers: the CRC-7 agrees with the test suite's bit-by-bit
// reference (FakeMaestro::crc7_reference) on any bytes; replies decode to
// values the manual allows or to nothing; a pulse width converts to a
// target within a quarter-microsecond's rounding of it, or is refused when
// it is not a pulse (NaN, negative, above 14 bits); rate limits are never
// below the rate asked for.
#include <cmath>
#include <cstdint>

#include "fuzz_input.hpp"
#include "servo_drivers/fake_maestro.hpp"
#include "swingspin/drivers/maestro_protocol.hpp"

namespace ms = swingspin::drivers::maestro;
using swingspin::fuzz::FuzzInput;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzInput in(data, size);
  const std::array<std::uint8_t, 2> two{in.byte(), in.byte()};
  if (const auto p = ms::decode_position(two)) {
    FUZZ_CHECK(*p <= ms::kMax14Bit, "position %u", *p);
  }
  if (const auto e = ms::decode_errors(two)) {
    FUZZ_CHECK((*e & ~ms::kDefinedErrorBits) == 0, "errors 0x%x", *e);
    std::array<char, 16> tiny{};
    const std::size_t n = ms::format_errors(*e, tiny);
    FUZZ_CHECK(n < tiny.size() && tiny[n] == '\0', "format_errors overran");
  }
  if (const auto m = ms::decode_moving_state(two[0])) {
    FUZZ_CHECK(two[0] <= 1, "moving state %u", two[0]);
  }
  const double us = in.mostly(-10.0, 5000.0);
  if (const auto q = ms::quarter_us_from_us(us)) {
    FUZZ_CHECK(std::isfinite(us) && us >= 0.0 && *q <= ms::kMax14Bit, "%.17g us", us);
    FUZZ_CHECK(std::abs(ms::us_from_quarter_us(*q) - us) <= 0.125 + 1e-9, "%.17g us -> %u", us, *q);
  } else {
    FUZZ_CHECK(!(us >= 0.0 && us <= 4095.75), "refused a pulse of %.17g us", us);
  }
  const double rate = in.mostly(-1.0, 1e6);
  if (const auto s = ms::speed_from_us_per_s(rate)) {
    // In (0.25 us)/(10 ms): 0 means no limit.
    FUZZ_CHECK(*s == 0 || *s * 25.0 >= rate - 1e-6, "speed %u for %.17g us/s", *s, rate);
  }
  if (const auto a = ms::acceleration_from_us_per_s2(rate)) {
    // In (0.25 us)/(10 ms)/(80 ms) = 312.5 us/s^2; 0 means no limit.
    FUZZ_CHECK(*a <= ms::kMaxAcceleration, "acceleration %u", *a);
    FUZZ_CHECK(*a == 0 || *a * 312.5 >= rate - 1e-6, "acceleration %u for %.17g us/s^2", *a, rate);
  }
  const auto bytes = in.rest();
  FUZZ_CHECK(ms::crc7(bytes) ==
                 swingspin::servo_test::FakeMaestro::crc7_reference(bytes.data(), bytes.size()),
             "crc7 of %zu bytes", bytes.size());
  return 0;
}
