// Dynamixel Protocol 2.0 status packets (dynamixel_protocol.hpp) from any
// bytes, fed to the driver's StatusParser in chunks of the fuzzer's sizes:
// its bounds always hold (never more buffered than its capacity, never a
// wait for zero bytes, no status from an id no servo can have); and after
// the noise, a status packet built by the test suite's own encoder
// (FakeDynamixelBus::status: its own CRC, its own stuffing) comes out whole,
// as it was built.
#include <cstdint>

#include "fuzz_input.hpp"
#include "servo_drivers/fake_dynamixel.hpp"
#include "swingspin/drivers/dynamixel_protocol.hpp"

namespace dxl = swingspin::drivers::dynamixel;
using swingspin::fuzz::FuzzInput;

namespace {

void check_bounds(const dxl::StatusParser& p) {
  FUZZ_CHECK(p.buffered() <= dxl::StatusParser::kCapacity, "buffered %zu", p.buffered());
  FUZZ_CHECK(p.min_bytes_needed() >= 1, "a wait for nothing");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzInput in(data, size);
  dxl::StatusParser parser;
  // A status to find after the noise, its fields from the input.
  const auto id = in.integer<std::uint8_t>(0, dxl::kMaxId);
  const std::uint8_t error = in.byte();
  const auto params = in.bytes(in.integer<std::size_t>(0, 40));
  const swingspin::servo_test::FakeDynamixelBus::Bytes param_bytes(params.begin(), params.end());
  while (!in.empty()) {
    const auto chunk = in.bytes(in.integer<std::size_t>(1, 64));
    parser.append(chunk);
    check_bounds(parser);
    while (const auto packet = parser.next()) {
      FUZZ_CHECK(packet->id <= dxl::kMaxId, "status from id %u", packet->id);
      FUZZ_CHECK(packet->params.size() <= dxl::StatusParser::kMaxLength, "params %zu",
                 packet->params.size());
      check_bounds(parser);
    }
  }
  // Whatever came before, a whole packet is found (at most one byte of the
  // noise may still be taken for the start of one: drop it by resetting).
  parser.reset();
  const auto wire = swingspin::servo_test::FakeDynamixelBus::status(id, error, param_bytes);
  parser.append(wire);
  const auto packet = parser.next();
  FUZZ_CHECK(packet.has_value(), "a valid status of %zu params not found", param_bytes.size());
  FUZZ_CHECK(packet->id == id && packet->error == error, "id %u error %u", packet->id,
             packet->error);
  FUZZ_CHECK(packet->params.size() == param_bytes.size(), "params %zu, built %zu",
             packet->params.size(), param_bytes.size());
  for (std::size_t i = 0; i < param_bytes.size(); ++i) {
    FUZZ_CHECK(packet->params[i] == param_bytes[i], "param %zu", i);
  }
  return 0;
}
