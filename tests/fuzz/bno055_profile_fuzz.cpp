// BNO055 calibration profile files (bno055.hpp, format
// bno055-calibration-1) from any text: an error names the file and the
// line; a profile that parses is written back to text that parses to the
// same profile, and its 22 register bytes decode back to it.
#include <cstdint>
#include <string>

#include "fuzz_input.hpp"
#include "swingspin/drivers/bno055.hpp"

namespace b = swingspin::drivers::bno055;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto p = b::parse_calibration_file(text, "fuzz.txt");
  if (!p) {
    FUZZ_CHECK(p.error().message.rfind("fuzz.txt", 0) == 0, "message without its file: %s",
               p.error().message.c_str());
    return 0;
  }
  auto again = b::parse_calibration_file(b::format_calibration_file(*p, std::nullopt), "w.txt");
  FUZZ_CHECK(again && *again == *p, "the profile does not read back");
  FUZZ_CHECK(b::decode_profile(b::encode_profile(*p)) == *p, "the registers do not read back");
  return 0;
}
