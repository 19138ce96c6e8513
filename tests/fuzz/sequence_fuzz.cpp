// Sequence scripts (sequence.hpp; sequences/README.md) from any text: an
// error names the source; a sequence that parses has at least one move,
// every target a canonical unit rotation (w >= 0), every wait finite and
// not negative, every step's line inside the text.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include "fuzz_input.hpp"
#include "swingspin/sequence/sequence.hpp"

using swingspin::fuzz::FuzzInput;
namespace sq = swingspin::sequence;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string source = "fuzz.seq";
  auto seq = sq::parse_sequence(text, source);
  if (!seq) {
    FUZZ_CHECK(seq.error().message.rfind(source, 0) == 0, "message without its source: %s",
               seq.error().message.c_str());
    return 0;
  }
  bool has_move = false;
  const std::size_t lines =
      1 + static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
  for (const sq::Step& s : seq->steps) {
    has_move = has_move || s.kind == sq::StepKind::move;
    const auto q = s.target.wxyz();
    const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    FUZZ_CHECK(std::abs(norm - 1.0) < 1e-9 && q[0] >= 0.0, "line %zu: target norm %.17g w %.17g",
               s.line, norm, q[0]);
    FUZZ_CHECK(std::isfinite(s.wait_s) && s.wait_s >= 0.0, "line %zu: wait %.17g", s.line,
               s.wait_s);
    FUZZ_CHECK(s.line >= 1 && s.line <= lines, "step on line %zu of %zu", s.line, lines);
  }
  FUZZ_CHECK(has_move, "a sequence without a move");
  return 0;
}
