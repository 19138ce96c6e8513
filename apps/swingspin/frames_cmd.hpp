// `swingspin frames`: the quaternion core from the command line, JSON lines
// in and out (docs/FRAMES_CLI.md).
//
// One JSON object per input line gives exactly one JSON object per output
// line, in order, flushed per line. A bad line gives
// {"error": {"code", "message", "line"}} and processing goes on.
#pragma once

#include <iosfwd>
#include <string_view>

#include <nlohmann/json.hpp>

#include "swingspin/core/result.hpp"
#include "swingspin/core/swing_spin.hpp"

namespace swingspin::cli {

enum class FramesOp { rotate, ratio, decompose, solve };

struct FramesOptions {
  /// Swing or spin angles at or below this are zero for "kind".
  double kind_tolerance_rad = kKindToleranceRad;
};

/// One request (already parsed JSON) -> its answer.
Result<nlohmann::json> frames_request(FramesOp op, const nlohmann::json& request,
                                      const FramesOptions& options);

/// One input line -> one output object (an answer or {"error": ...}).
/// `line_number` (1-based) goes into error objects.
nlohmann::json frames_line(FramesOp op, std::string_view line, const FramesOptions& options,
                           std::size_t line_number, bool* ok);

/// Reads `in` to the end, writes one line per non-blank input line to
/// `out`. Returns 0 if every line succeeded, 1 otherwise.
int run_frames(FramesOp op, std::istream& in, std::ostream& out, const FramesOptions& options);

}  // namespace swingspin::cli
