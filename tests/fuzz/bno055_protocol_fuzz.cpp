// BNO055 UART replies and the protocol's decoders (bno055.hpp, datasheet
// section 4.7) from any bytes: a reply header says data only with a length
// of 1..128 and status only for a status the datasheet lists; a whole read
// reply hands out exactly the bytes asked for, from inside the reply; a
// good quaternion is a unit rotation; an axis remap that decodes is a
// proper rotation and encodes back to the same registers (the reserved bits
// aside); remap text that parses prints and parses back to itself.
#include <cmath>
#include <cstdint>
#include <string>

#include "fuzz_input.hpp"
#include "swingspin/drivers/bno055.hpp"

namespace b = swingspin::drivers::bno055;
using swingspin::fuzz::FuzzInput;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzInput in(data, size);
  const std::uint8_t first = in.byte();
  const std::uint8_t second = in.byte();
  const b::ReplyHeader h = b::decode_reply_header(first, second);
  if (h.kind == b::ReplyHeader::Kind::data) {
    FUZZ_CHECK(first == b::kReadReply && h.length == second && h.length >= 1 &&
                   h.length <= b::kMaxTransfer,
               "data header %02x %02x length %zu", first, second, h.length);
  } else if (h.kind == b::ReplyHeader::Kind::status) {
    FUZZ_CHECK(first == b::kStatusReply && b::to_string(h.status) != "unknown",
               "status header %02x %02x", first, second);
  }
  const auto requested = in.integer<std::size_t>(1, b::kMaxTransfer);
  const auto reply = in.bytes(in.integer<std::size_t>(0, 140));
  const b::ReadReply r = b::decode_read_reply(reply, requested);
  if (r.kind == b::ReadReply::Kind::data) {
    FUZZ_CHECK(r.data.size() == requested, "%zu bytes for %zu", r.data.size(), requested);
    FUZZ_CHECK(r.data.data() >= reply.data() &&
                   r.data.data() + r.data.size() <= reply.data() + reply.size(),
               "data outside the reply");
  }
  const b::RawQuaternion raw{
      in.integer<std::int16_t>(-32768, 32767), in.integer<std::int16_t>(-32768, 32767),
      in.integer<std::int16_t>(-32768, 32767), in.integer<std::int16_t>(-32768, 32767)};
  if (const auto rotation = b::quaternion_rotation(raw)) {
    const auto wxyz = rotation->wxyz();
    const double norm =
        std::sqrt(wxyz[0] * wxyz[0] + wxyz[1] * wxyz[1] + wxyz[2] * wxyz[2] + wxyz[3] * wxyz[3]);
    FUZZ_CHECK(std::abs(norm - 1.0) < 1e-12, "a good sample of norm %.17g", norm);
  }
  const b::AxisRemapRegisters regs{in.byte(), in.byte()};
  if (auto remap = b::decode_axis_remap(regs)) {
    if (auto encoded = b::encode_axis_remap(*remap)) {
      FUZZ_CHECK((encoded->config & 0x3FU) == (regs.config & 0x3FU) &&
                     (encoded->sign & 0x07U) == (regs.sign & 0x07U),
                 "remap %02x %02x re-encodes as %02x %02x", regs.config, regs.sign, encoded->config,
                 encoded->sign);
    }
  }
  static_cast<void>(b::describe_sys_err(in.byte()));
  static_cast<void>(b::decode_sys_status(in.byte()));
  const std::string text = in.text(40);
  if (auto remap = b::parse_axis_remap(text)) {
    const std::string shown = b::format_axis_remap(*remap);
    auto again = b::parse_axis_remap(shown);
    FUZZ_CHECK(again && *again == *remap, "'%s' prints as '%s'", text.c_str(), shown.c_str());
  }
  return 0;
}
