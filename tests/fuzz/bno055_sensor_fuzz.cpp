// The BNO055 driver (bno055.hpp: setup, polling, reconnection) against the
// test suite's scripted chip (ScriptedChip: the replies of datasheet
// section 4.7), the fuzzer choosing what the chip reports (CHIP_ID, the
// axis map it echoes, quaternions, CALIB_STAT, SYS_STATUS, silence) and
// what happens to every reply on the line (fuzzed_stream.hpp), with the
// driver polled by the caller (no thread: deterministic) on a clock that
// moves only when the driver waits. A sample handed out is a unit
// quaternion that the chip sent, and the driver never stops answering.
#include <cmath>
#include <cstdint>
#include <memory>

#include "fuzz_input.hpp"
#include "fuzzed_stream.hpp"
#include "sensor_drivers/scripted_chip.hpp"
#include "swingspin/drivers/bno055.hpp"

using swingspin::fuzz::FuzzClock;
using swingspin::fuzz::FuzzedStream;
using swingspin::fuzz::FuzzInput;
namespace drv = swingspin::drivers;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzInput in(data, size);
  FuzzClock clock;
  swingspin::sensor_test::ScriptedChip chip(clock);
  if (in.boolean()) {
    chip.chip_id = in.byte();
    chip.echo_axis_map = in.boolean();
  }
  drv::Bno055Options options;
  options.polling = drv::Bno055Polling::caller;
  options.mode = in.boolean() ? drv::Bno055FusionMode::ndof : drv::Bno055FusionMode::imu;
  options.reset_on_open = in.boolean();
  options.retries = in.integer<int>(0, 5);
  options.axis_remap =
      drv::bno055::placement_remap(static_cast<drv::bno055::Placement>(in.integer<int>(0, 7)));
  if (in.boolean()) {
    options.write_chunk_bytes = in.integer<std::size_t>(1, 8);
  }
  auto make_stream = [&]() { return std::make_unique<FuzzedStream>(chip.responder(), in, &clock); };
  drv::ByteStreamOpener reopen = [&]() -> swingspin::Result<std::unique_ptr<drv::ByteStream>> {
    return std::unique_ptr<drv::ByteStream>(make_stream());
  };
  auto sensor = drv::Bno055Sensor::open(make_stream(), reopen, clock, options);
  if (!sensor) {
    return 0;
  }
  for (int step = 0; step < 64 && !in.empty(); ++step) {
    clock.wait(in.real(0.0, 0.05));
    switch (in.integer<int>(0, 5)) {
      case 0:
      case 1:
        static_cast<void>((*sensor)->poll_once());
        break;
      case 2: {  // the chip's next output
        std::array<std::int16_t, 4> q{};
        for (std::int16_t& v : q) {
          v = in.integer<std::int16_t>(-32768, 32767);
        }
        chip.poll = swingspin::sensor_test::poll_block(q, in.byte(), in.integer<std::uint8_t>(0, 7),
                                                       in.byte());
        chip.flicker = in.boolean();
        chip.answer_polls = in.integer<int>(0, 7) != 0;
        break;
      }
      case 3:
        if ((*sensor)->fault() != swingspin::DeviceFault::none) {
          static_cast<void>((*sensor)->reconnect());
        }
        break;
      default:
        static_cast<void>((*sensor)->calibration());
        static_cast<void>((*sensor)->counters());
        static_cast<void>((*sensor)->age_s());
        break;
    }
    if (const auto s = (*sensor)->read()) {
      const auto w = s->q_world_imu.wxyz();
      const double norm = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2] + w[3] * w[3]);
      FUZZ_CHECK(std::abs(norm - 1.0) < 1e-12 && std::isfinite(s->t_s), "a sample of norm %.17g",
                 norm);
    }
  }
  return 0;
}
