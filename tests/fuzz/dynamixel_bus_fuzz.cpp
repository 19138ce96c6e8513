// The Dynamixel bus driver (dynamixel.hpp) against the test suite's
// Dynamixel model (FakeDynamixelBus: three X-series servos written from the
// e-Manual), the fuzzer deciding the servos' state at power-on and what
// happens to every reply on the line (fuzzed_stream.hpp), then a run of
// calls as an app makes them: activate, write_targets, read_positions,
// deactivate, reconnect, clear_fault, reboot, and hardware errors or
// refusals appearing on the servos. Whatever the line does, no Goal
// Position outside the rig's servo range ever reaches a servo, and a
// position read back is finite.
#include <cmath>
#include <cstdint>
#include <memory>

#include "fuzz_input.hpp"
#include "fuzzed_stream.hpp"
#include "servo_drivers/fake_dynamixel.hpp"
#include "servo_drivers/servo_test_rigs.hpp"
#include "swingspin/drivers/dynamixel.hpp"

using swingspin::ServoBus;
using swingspin::fuzz::FuzzedStream;
using swingspin::fuzz::FuzzInput;
namespace drv = swingspin::drivers;

namespace {

/// Every Goal Position (116) the servos were sent, against the rig.
void check_goals(const swingspin::servo_test::FakeDynamixelBus& fake,
                 const swingspin::RigDescription& rig) {
  const auto range_of = [&](std::uint8_t id, std::int32_t goal) {
    for (const auto& j : rig.joints) {
      if (j.servo.channel == id) {
        FUZZ_CHECK(goal >= std::floor(j.servo.min_units) && goal <= std::ceil(j.servo.max_units),
                   "servo %u sent Goal Position %d outside %g..%g", id, goal, j.servo.min_units,
                   j.servo.max_units);
      }
    }
  };
  const auto value = [](const std::vector<std::uint8_t>& p, std::size_t at) {
    std::uint32_t u = 0;
    for (std::size_t i = 0; i < 4; ++i) {
      u |= static_cast<std::uint32_t>(p[at + i]) << (8U * i);
    }
    return static_cast<std::int32_t>(u);
  };
  for (const auto& ins : fake.received) {
    const auto& p = ins.params;
    if (p.size() < 4 || (p[0] | (p[1] << 8U)) != 116) {
      continue;
    }
    if (ins.instruction == 0x03 && p.size() >= 6) {
      range_of(ins.id, value(p, 2));
    } else if (ins.instruction == 0x83 && (p[2] | (p[3] << 8U)) == 4) {
      for (std::size_t i = 4; i + 5 <= p.size(); i += 5) {
        range_of(p[i], value(p, i + 1));
      }
    }
  }
}

/// Mostly inside the servo range, sometimes far out or not a number.
ServoBus::Units targets(FuzzInput& in, const swingspin::RigDescription& rig) {
  return swingspin::fuzz::fuzzed_targets(in, rig, 50.0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzInput in(data, size);
  const swingspin::RigDescription rig = swingspin::servo_test::dynamixel_rig();
  swingspin::servo_test::FakeDynamixelBus fake;
  for (std::uint8_t id = 1; id <= 3; ++id) {
    // Mostly inside the rig's servo range (512..3584), where it can start.
    fake.add(id, in.integer<std::uint8_t>(0, 7) == 0 ? in.integer<std::int32_t>(0, 4095)
                                                     : in.integer<std::int32_t>(600, 3500));
    auto& table = fake.servos[id].table;
    if (in.integer<std::uint8_t>(0, 3) == 0) {      // a servo not as it left the factory
      table[11] = in.integer<std::uint8_t>(0, 16);  // operating mode
      table[64] = in.integer<std::uint8_t>(0, 1);   // torque on
      table[68] = in.integer<std::uint8_t>(0, 2);   // status return level
      table[70] = in.boolean() ? in.byte() : 0;     // hardware error
      table[9] = in.byte();                         // return delay
    }
  }
  drv::DynamixelOptions options;
  options.reboot_timeout_s = 0.002;  // the model answers at once, or never
  options.set_position_mode = in.boolean();
  options.health_check_every = in.integer<int>(1, 20);
  auto make_stream = [&]() {
    return std::make_unique<FuzzedStream>(fake.responder(), in, nullptr);
  };
  drv::StreamOpener opener = [&]() -> swingspin::Result<std::unique_ptr<drv::ByteStream>> {
    return std::unique_ptr<drv::ByteStream>(make_stream());
  };
  auto bus = drv::DynamixelBus::open(rig, make_stream(), opener, options);
  if (bus) {
    for (int step = 0; step < 48 && !in.empty(); ++step) {
      switch (in.integer<int>(0, 9)) {
        case 0:
        case 1: {
          ServoBus::Units hold{};
          for (std::size_t j = 0; j < 3; ++j) {
            // Where the servo stands, give or take: mostly within the
            // driver's allowed jump (100 counts), sometimes not at all.
            const auto& servo = fake.servos[static_cast<std::uint8_t>(j + 1)];
            hold[j] =
                static_cast<double>(swingspin::servo_test::FakeDynamixelBus::get32(servo, 132)) +
                in.mostly(-120.0, 120.0);
          }
          static_cast<void>((*bus)->activate(hold));
          break;
        }
        case 2:
        case 3:
          static_cast<void>((*bus)->write_targets(targets(in, rig)));
          break;
        case 4:
          if (const auto p = (*bus)->read_positions()) {
            for (const double v : *p) {
              FUZZ_CHECK(std::isfinite(v), "a position of %g", v);
            }
          }
          break;
        case 5:
          (*bus)->deactivate();
          break;
        case 6:
          static_cast<void>((*bus)->reconnect());
          break;
        case 7:
          static_cast<void>((*bus)->clear_fault());
          break;
        case 8:
          static_cast<void>((*bus)->reboot());
          break;
        default: {  // the servos change: a hardware error, a refusal
          auto& s = fake.servos[in.integer<std::uint8_t>(1, 3)];
          if (in.boolean()) {
            s.table[70] = in.byte();
          } else {
            s.forced_error = in.integer<std::uint8_t>(0, 7);
          }
          break;
        }
      }
      static_cast<void>((*bus)->state());
      static_cast<void>((*bus)->last_error());
    }
  }
  check_goals(fake, rig);
  return 0;
}
