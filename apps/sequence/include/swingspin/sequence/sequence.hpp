// Sequences: a script of target orientations and waits for the shoulder
// model, in a small line-based text format a teacher can write by hand
// (the format is documented in sequences/README.md; the examples a class
// would use are in sequences/*.seq).
//
// Parsing turns every move into an absolute target q_thorax_humerus (the
// humerus frame in thorax coordinates, ISB axes: thorax Y up, X forward,
// Z right; humerus Y up the arm, so the arm itself, shoulder to elbow,
// points along -Y of the humerus). Relative moves (rotate, swing, point,
// spin) are resolved here against the previous target, so an app only
// ever plans from one absolute target to the next. How the rig travels
// between two targets is the step's PlanMode, which the planner executes;
// a relative move describes the target, not the path (but a `swing`,
// `point` or `spin` executed in swing_then_spin mode travels exactly the
// swing or spin it names).
//
// Errors: every error names the source and the line ("codman.seq:12: ...")
// and quotes the offending word, except a sequence with no moves (source
// only) and file-level errors (path only). Codes:
//  - parse: unknown keyword, wrong number of arguments, a word that is not
//    a number, unknown mode, a misplaced label or header, no moves, a file
//    with NUL bytes;
//  - non_finite: "nan", "inf";
//  - zero_length: a zero axis, direction or quaternion;
//  - out_of_range: a negative wait, a relative angle beyond 180 deg, an
//    elevation outside 0..180 deg, a swing axis not perpendicular to the
//    long axis, a `point` straight back along the arm, a number too large
//    for a double, a file over kMaxSequenceFileBytes;
//  - not_found: a file that does not exist, is a directory or cannot be
//    read.
//
// Threading: pure functions over their arguments; not real-time safe
// (they allocate). Parse before moving, never on the tick path.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "swingspin/core/planner.hpp"
#include "swingspin/core/result.hpp"
#include "swingspin/core/rotation.hpp"

namespace swingspin::sequence {

enum class StepKind : std::uint8_t { move, wait };

/// "move" or "wait".
std::string_view to_string(StepKind kind) noexcept;

struct Step {
  StepKind kind = StepKind::move;
  /// For a move, the target q_thorax_humerus; for a wait, the target of the
  /// step before it (the pose held), or the start orientation. Canonical
  /// (w >= 0).
  Rotation target = Rotation::identity();
  /// The mode in force at this step (the last `mode` line above it).
  PlanMode mode = PlanMode::swing_then_spin;
  /// The wait in seconds (>= 0, finite); 0 for a move.
  double wait_s = 0.0;
  /// The `label` given just before this step; empty when none.
  std::string label;
  /// 1-based line number of the step in its source.
  std::size_t line = 0;
  /// The step's source line, without its comment and trimmed
  /// (e.g. "swing 0 0 1 90").
  std::string text;
};

struct Sequence {
  /// From the `name` line; without one, the source name with its directory
  /// and extension removed ("sequences/codman.seq" -> "codman").
  std::string name;
  /// The `description` lines, joined with '\n' in file order; may be empty.
  std::string description;
  /// At least one step is a move.
  std::vector<Step> steps;
};

/// Parses a sequence from `text`. `source_name` names it in error messages
/// (a file path, or e.g. "<command line>"). `start` is the orientation
/// before the first step: relative steps before any absolute one are
/// relative to it, and waits before any move hold it.
Result<Sequence> parse_sequence(std::string_view text, const std::string& source_name,
                                const Rotation& start = Rotation::identity());

/// Reads the file at `path` (not_found when it cannot be read, out_of_range
/// when larger than kMaxSequenceFileBytes) and parses it with `path` as the
/// source name.
Result<Sequence> load_sequence_file(const std::string& path,
                                    const Rotation& start = Rotation::identity());

/// A sequence file is a hand-written script: anything larger is refused
/// as not one.
inline constexpr std::size_t kMaxSequenceFileBytes = std::size_t{1} << 20U;

/// Tolerance of the `swing` check: the axis may be this far (rad) from
/// perpendicular to the long axis.
inline constexpr double kSwingPerpendicularTolerance_rad = 1e-6;

/// `point` refuses a direction within this angle (rad) of straight back
/// along the long axis, where the great circle of the swing is undefined.
inline constexpr double kPointAntiparallelTolerance_rad = 1e-6;

}  // namespace swingspin::sequence
