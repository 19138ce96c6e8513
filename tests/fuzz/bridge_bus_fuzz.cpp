// The firmware bridge's bus driver (bridge.hpp) against the test suite's
// firmware model (FakeBridge: it decodes what the driver writes with the
// shared protocol code and answers as PROTOCOL.md says the firmware does),
// the fuzzer choosing the firmware's Hello and Status (resets, latched
// failsafes and e-stops, refusals), its unsolicited frames (IMU samples,
// Status, Hellos after a reset, garbage) and what happens to every reply on
// the line, then a run of calls as an app makes them, the IMU read beside
// them. Whatever happens, every pulse the firmware is sent is "off" (0) or
// inside the rig's servo range, every limit it is given lies inside it, and
// IMU samples come out finite.
#include <cmath>
#include <cstdint>
#include <memory>

#include "firmware/fake_bridge.hpp"
#include "fuzz_input.hpp"
#include "fuzzed_stream.hpp"
#include "swingspin/drivers/bridge.hpp"

using swingspin::ServoBus;
using swingspin::fuzz::FuzzClock;
using swingspin::fuzz::FuzzedStream;
using swingspin::fuzz::FuzzInput;
namespace drv = swingspin::drivers;
namespace bp = swingspin::bridge;

namespace {

swingspin::RigDescription bridge_rig() {
  swingspin::RigDescription rig;
  rig.name = "bridge fuzz rig";
  for (std::size_t j = 0; j < 3; ++j) {
    swingspin::JointSpec& js = rig.joints[j];
    js.name.assign(1, static_cast<char>('a' + j));
    js.axis_thorax = j == 1 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    js.min_rad = -1.5;
    js.max_rad = 1.5;
    js.max_speed_rad_s = 6.0;
    js.max_accel_rad_s2 = 60.0;
    js.servo.bus = swingspin::BusKind::bridge_pwm;
    js.servo.channel = static_cast<int>(j);
    js.servo.units_per_rad = 600.0;
    js.servo.zero_units = 1500.0;
    js.servo.direction = 1;
    js.servo.min_units = 500.0 + 100.0 * static_cast<double>(j);
    js.servo.max_units = 2500.0 - 100.0 * static_cast<double>(j);
  }
  return rig;
}

void check_sent(const swingspin::bridge_test::FakeBridge& fake,
                const swingspin::RigDescription& rig) {
  for (const bp::Frame& f : fake.received) {
    bp::SetPulses p{};
    if (bp::parse_set_pulses(f, &p)) {
      for (std::size_t k = 0; k < p.count; ++k) {
        const unsigned channel = p.first + static_cast<unsigned>(k);
        FUZZ_CHECK(channel < 3, "a pulse for channel %u, which no joint uses", channel);
        const auto& s = rig.joints[channel].servo;
        const unsigned ticks = p.ticks[k];  // 0.5 us
        FUZZ_CHECK(
            ticks == 0 || (ticks >= 2.0 * s.min_units - 1.0 && ticks <= 2.0 * s.max_units + 1.0),
            "channel %u sent %u ticks, outside %g..%g us", channel, ticks, s.min_units,
            s.max_units);
      }
    }
    bp::SetLimits l{};
    if (bp::parse_set_limits(f, &l)) {
      FUZZ_CHECK(l.channel < 3, "limits for channel %u", l.channel);
      const auto& s = rig.joints[l.channel].servo;
      FUZZ_CHECK(l.min_ticks >= 2.0 * s.min_units && l.max_ticks <= 2.0 * s.max_units,
                 "channel %u limits %u..%u ticks outside %g..%g us", l.channel, l.min_ticks,
                 l.max_ticks, s.min_units, s.max_units);
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzInput in(data, size);
  const swingspin::RigDescription rig = bridge_rig();
  FuzzClock clock;
  swingspin::bridge_test::FakeBridge fake;
  if (in.boolean()) {
    fake.hello.protocol_version = in.byte();
    fake.hello.channels = in.integer<std::uint8_t>(0, 16);
    fake.hello.reset_cause = in.byte();
  }
  if (in.boolean()) {  // the scales the driver converts the IMU's samples with
    fake.hello.tick_ns = in.integer<std::uint16_t>(0, 0xFFFF);
    fake.hello.accel_lsb_per_g = in.integer<std::uint16_t>(0, 0xFFFF);
    fake.hello.gyro_lsb_per_dps_x10 = in.integer<std::uint16_t>(0, 0xFFFF);
  }
  if (in.boolean()) {
    fake.status.flags = in.byte();
    fake.status.failsafe_reason = in.byte();
  }
  fake.pulses_result = in.boolean() ? in.byte() : bp::result::kOk;
  drv::BridgeOptions options;
  options.clock = &clock;
  options.clear_failsafe_at_open = in.boolean();
  FuzzedStream* current = nullptr;
  auto make_stream = [&]() {
    auto s = std::make_unique<FuzzedStream>(fake.responder(), in, &clock);
    current = s.get();
    return s;
  };
  drv::StreamOpener opener = [&]() -> swingspin::Result<std::unique_ptr<drv::ByteStream>> {
    return std::unique_ptr<drv::ByteStream>(make_stream());
  };
  auto bus = drv::BridgeBus::open(rig, make_stream(), opener, options);
  if (bus) {
    std::uint16_t seq = 0;
    for (int step = 0; step < 64 && !in.empty(); ++step) {
      const ServoBus::Units u = swingspin::fuzz::fuzzed_targets(in, rig, 100.0);
      clock.wait(in.real(0.0, 0.05));
      switch (in.integer<int>(0, 11)) {
        case 0:
          static_cast<void>((*bus)->activate(u));
          break;
        case 1:
        case 2:
          static_cast<void>((*bus)->write_targets(u));
          break;
        case 3:
          static_cast<void>((*bus)->poll());
          static_cast<void>((*bus)->keep_alive());
          break;
        case 4:
          (*bus)->deactivate();
          break;
        case 5:
          static_cast<void>((*bus)->reconnect());
          break;
        case 6:
          static_cast<void>((*bus)->clear_fault());
          static_cast<void>((*bus)->clear_estop());
          break;
        case 7:
          static_cast<void>((*bus)->estop());
          break;
        case 8: {  // the firmware speaks unasked: an IMU sample, a Status, a Hello
          bp::ImuSample s{};
          s.index = seq++;
          s.t_us = in.integer<std::uint32_t>(0, 0xFFFFFFFFU);
          for (std::int16_t& a : s.accel) {
            a = in.integer<std::int16_t>(-32768, 32767);
          }
          std::uint8_t p[bp::kMaxPayload] = {};
          const std::uint8_t n = bp::pack_imu_sample(s, p);
          if (current != nullptr) {
            current->push(swingspin::bridge_test::frame_bytes(bp::msg::kImuSample, 0, {p, p + n}));
          }
          break;
        }
        case 9: {
          std::uint8_t p[bp::kMaxPayload] = {};
          const bool hello = in.boolean();
          const std::uint8_t n =
              hello ? bp::pack_hello(fake.hello, p) : bp::pack_status(fake.status, p);
          if (current != nullptr) {
            current->push(swingspin::bridge_test::frame_bytes(
                hello ? bp::msg::kHello : bp::msg::kStatus, 0, {p, p + n}));
          }
          break;
        }
        case 10: {
          const auto junk = in.bytes(in.integer<std::size_t>(1, 40));
          if (current != nullptr) {
            current->push({junk.begin(), junk.end()});
          }
          break;
        }
        default:
          fake.status.flags = in.byte();
          fake.silent = in.integer<int>(0, 7) == 0;
          break;
      }
      while (const auto s = (*bus)->imu().next()) {
        FUZZ_CHECK(std::isfinite(s->t_s) && s->accel_mps2.allFinite() && s->gyro_rad_s.allFinite(),
                   "an IMU sample that is not finite");
      }
    }
  }
  check_sent(fake, rig);
  return 0;
}
