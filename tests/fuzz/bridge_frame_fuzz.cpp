// The firmware bridge's frames (firmware_bridge/protocol, PROTOCOL.md) from
// any bytes, byte by byte through the FrameReceiver both ends use: at each
// delimiter it hands out a frame exactly when the test suite's reference
// (protocol_reference.hpp: its own COBS decoder and bit-by-bit CRC) calls
// the bytes a valid frame of this protocol version, and a frame it hands
// out re-encodes to the same bytes; every message parser takes any valid
// frame without reading past it, and what parses packs back to its payload.
#include <cstdint>
#include <vector>

#include "bridge_protocol.h"
#include "firmware/protocol_reference.hpp"
#include "fuzz_input.hpp"

namespace bp = swingspin::bridge;
namespace ref = swingspin::bridge_test::ref;
using Bytes = std::vector<std::uint8_t>;

namespace {

bool reference_frame(const Bytes& encoded) {
  if (encoded.size() > bp::kMaxEncoded) {
    return false;
  }
  const auto body = ref::cobs_decode(encoded);
  if (!body || body->size() < bp::kMinFrame || body->size() > bp::kMaxFrame) {
    return false;
  }
  const Bytes head(body->begin(), body->end() - 2);
  const auto crc =
      static_cast<std::uint16_t>((*body)[body->size() - 2] | ((*body)[body->size() - 1] << 8U));
  return ref::crc16_bitwise(head) == crc && (*body)[0] == bp::kProtocolVersion;
}

template <class Message, class Parse, class Pack>
void packs_back(const bp::Frame& f, Parse parse, Pack pack) {
  Message m{};
  if (parse(f, &m)) {
    std::uint8_t p[bp::kMaxPayload] = {};
    const std::uint8_t n = pack(m, p);
    FUZZ_CHECK(n == f.len && Bytes(p, p + n) == Bytes(f.payload, f.payload + f.len),
               "type %u does not pack back", f.type);
  }
}

void parse_all(const bp::Frame& f) {
  packs_back<bp::SetPulses>(f, bp::parse_set_pulses, bp::pack_set_pulses);
  packs_back<bp::SetLimits>(f, bp::parse_set_limits, bp::pack_set_limits);
  packs_back<bp::Config>(f, bp::parse_config, bp::pack_config);
  packs_back<bp::Hello>(f, bp::parse_hello, bp::pack_hello);
  packs_back<bp::Ack>(f, bp::parse_ack, bp::pack_ack);
  std::uint8_t what = 0;
  static_cast<void>(bp::parse_clear(f, &what));
  static_cast<void>(bp::parse_watchdog_selftest(f));
  bp::Status s{};
  static_cast<void>(bp::parse_status(f, &s));
  bp::ImuSample imu{};
  static_cast<void>(bp::parse_imu_sample(f, &imu));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  bp::FrameReceiver rx;
  Bytes since;
  bool overflowed = false;
  for (std::size_t i = 0; i < size; ++i) {
    const std::uint8_t b = data[i];
    bp::Frame f{};
    const bp::RxEvent e = rx.push(b, &f);
    if (b != 0) {
      FUZZ_CHECK(e == bp::RxEvent::none || e == bp::RxEvent::oversize, "event %u mid-frame",
                 static_cast<unsigned>(e));
      since.push_back(b);
      overflowed = overflowed || since.size() > bp::kMaxEncoded;
      continue;
    }
    const bool valid = !overflowed && reference_frame(since);
    if (e == bp::RxEvent::frame) {
      FUZZ_CHECK(valid, "a frame the reference refuses (%zu bytes)", since.size());
      Bytes wire(bp::kMaxWire);
      wire.resize(bp::encode_frame(f.type, f.seq, f.payload, f.len, wire.data(), wire.size()));
      FUZZ_CHECK(!wire.empty(), "a frame that does not encode");
      wire.pop_back();
      FUZZ_CHECK(wire == since, "re-encodes differently");
      parse_all(f);
    } else {
      FUZZ_CHECK(!valid, "a valid frame dropped (event %u)", static_cast<unsigned>(e));
    }
    since.clear();
    overflowed = false;
  }
  return 0;
}
