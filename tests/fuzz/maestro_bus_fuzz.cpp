// The Maestro bus driver (maestro.hpp) against the test suite's Maestro
// model (FakeMaestro, written from the manual: compact and Pololu
// protocols, CRC-7, Get Position, Get Errors), the fuzzer choosing the
// framing and the device's errors and deciding what happens to every reply
// (fuzzed_stream.hpp), then a run of calls as an app makes them. Whatever
// the line does, every target the Maestro is sent is "off" (0) or a pulse
// inside the rig's servo range.
#include <cmath>
#include <cstdint>
#include <memory>

#include "fuzz_input.hpp"
#include "fuzzed_stream.hpp"
#include "servo_drivers/fake_maestro.hpp"
#include "servo_drivers/servo_test_rigs.hpp"
#include "swingspin/drivers/maestro.hpp"

using swingspin::ServoBus;
using swingspin::fuzz::FuzzedStream;
using swingspin::fuzz::FuzzInput;
namespace drv = swingspin::drivers;

namespace {

void check_target(const swingspin::RigDescription& rig, unsigned channel, unsigned quarter_us) {
  if (quarter_us == 0) {
    return;  // pulses off
  }
  for (const auto& j : rig.joints) {
    if (static_cast<unsigned>(j.servo.channel) == channel) {
      FUZZ_CHECK(quarter_us >= 4.0 * j.servo.min_units - 1.0 &&
                     quarter_us <= 4.0 * j.servo.max_units + 1.0,
                 "channel %u sent %u quarter-us, outside %g..%g us", channel, quarter_us,
                 j.servo.min_units, j.servo.max_units);
      return;
    }
  }
  FUZZ_CHECK(false, "a target for channel %u, which no joint uses", channel);
}

/// Two 7-bit data bytes, low first (the manual's 5.e).
unsigned value14(const std::vector<std::uint8_t>& p, std::size_t at) {
  return static_cast<unsigned>(p[at] | (p[at + 1] << 7U));
}

void check_targets(const swingspin::servo_test::FakeMaestro& fake,
                   const swingspin::RigDescription& rig) {
  for (const auto& p : fake.packets) {
    if (p[0] == 0x84 && p.size() >= 4) {
      check_target(rig, p[1], value14(p, 2));
    } else if (p[0] == 0x9F && p.size() >= 3) {
      for (std::size_t k = 0; k < p[1] && 4 + 2 * k < p.size(); ++k) {
        check_target(rig, p[2] + static_cast<unsigned>(k), value14(p, 3 + 2 * k));
      }
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzInput in(data, size);
  const swingspin::RigDescription rig = swingspin::servo_test::maestro_rig();
  swingspin::servo_test::FakeMaestro fake;
  drv::MaestroOptions options;
  fake.pololu = in.boolean();
  fake.crc = in.boolean();
  options.framing.protocol =
      fake.pololu ? drv::maestro::Protocol::pololu : drv::maestro::Protocol::compact;
  options.framing.crc = fake.crc;
  options.mini_maestro = in.boolean();
  options.health_check_every = in.integer<int>(1, 20);
  fake.errors = in.boolean() ? in.integer<std::uint16_t>(0, 0x1FF) : 0;
  for (std::size_t j = 0; j < 3; ++j) {
    fake.target[static_cast<std::size_t>(rig.joints[j].servo.channel)] =
        in.integer<std::uint16_t>(0, 0x3FFF);
  }
  auto make_stream = [&]() {
    return std::make_unique<FuzzedStream>(fake.responder(), in, nullptr);
  };
  drv::StreamOpener opener = [&]() -> swingspin::Result<std::unique_ptr<drv::ByteStream>> {
    return std::unique_ptr<drv::ByteStream>(make_stream());
  };
  auto bus = drv::MaestroBus::open(rig, make_stream(), opener, options);
  if (bus) {
    for (int step = 0; step < 48 && !in.empty(); ++step) {
      const ServoBus::Units u = swingspin::fuzz::fuzzed_targets(in, rig, 100.0);
      switch (in.integer<int>(0, 7)) {
        case 0:
          static_cast<void>((*bus)->activate(u));
          break;
        case 1:
        case 2:
          static_cast<void>((*bus)->write_targets(u));
          break;
        case 3:
          if (const auto p = (*bus)->read_positions()) {
            for (const double v : *p) {
              FUZZ_CHECK(std::isfinite(v), "a position of %g", v);
            }
          }
          break;
        case 4:
          (*bus)->deactivate();
          break;
        case 5:
          static_cast<void>((*bus)->reconnect());
          break;
        case 6:
          static_cast<void>((*bus)->clear_fault());
          break;
        default:
          fake.sticky_errors = in.boolean() ? in.integer<std::uint16_t>(0, 0x1FF) : 0;
          break;
      }
    }
  }
  check_targets(fake, rig);
  return 0;
}
