// `swingspin frames` JSON lines (frames_cmd.hpp; the frames-cli contract)
// from any text (the whole input, line by line: the essay's examples are
// the seeds), for each operation: one line in gives one JSON object out, an answer or {"error":
// {"code", "message", "line"}}, and the object is written out as run_frames writes it, one line,
// without an exception (whatever bytes the line held).
#include <algorithm>
#include <cstdint>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "frames_cmd.hpp"
#include "fuzz_input.hpp"

namespace cli = swingspin::cli;

namespace {

void one_line(cli::FramesOp op, std::string_view line) {
  bool ok = false;
  const nlohmann::json out = cli::frames_line(op, line, cli::FramesOptions{}, 7, &ok);
  FUZZ_CHECK(out.is_object(), "not an object");
  if (!ok) {
    FUZZ_CHECK(out.contains("error") && out["error"].contains("code") &&
                   out["error"].contains("message") && out["error"]["line"] == 7,
               "a failed line without its error object");
  }
  // As run_frames writes it.
  std::string text;
  try {
    text = out.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  } catch (const nlohmann::json::exception& e) {
    FUZZ_CHECK(false, "the answer cannot be written: %s", e.what());
  }
  FUZZ_CHECK(text.find('\n') == std::string::npos, "an answer of more than one line");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    for (const auto op : {cli::FramesOp::rotate, cli::FramesOp::ratio, cli::FramesOp::decompose,
                          cli::FramesOp::solve}) {
      one_line(op, text.substr(pos, end - pos));
    }
    pos = end + 1;
  }
  return 0;
}
