// The reports of the commands that move the rig (`drive --json`, `demo
// --json`): one JSON object per line, each an event ({"schema": 2, "event":
// NAME, ...}, docs/JSON.md). A move's report has one shape wherever a move
// is reported: its target and the pose reached (pose_json), the error, the
// planned swing and spin, the swing and spin from the start, the time and
// the peak joint speeds.
//
// Threading: pure functions (they allocate).
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "swingspin/core/kinematics.hpp"
#include "swingspin/core/planner.hpp"
#include "swingspin/core/rotation.hpp"
#include "swingspin/core/swing_spin.hpp"

namespace swingspin::json {

/// {"schema": kSchema, "event": event}: how every report line starts.
nlohmann::json event_json(std::string_view event);

struct MoveReport {
  std::string label;
  std::optional<PlanMode> mode;
  std::optional<int> index;  ///< the demo's step number
  Rotation target = Rotation::identity();
  Rotation reached = Rotation::identity();
  double error_rad = 0.0;
  /// The planned rotation split relative to the long axis.
  std::optional<SwingSpin> planned;
  /// The rotation from the start of the run to the pose reached, split
  /// relative to the long axis at the start.
  std::optional<SwingSpin> from_start;
  double time_s = 0.0;
  JointAngles peak_speed_rad_s{};
};

/// {schema, event, label, mode?, index?, target, reached, error_deg,
/// planned?, from_start?, time_s, peak_speed_deg_s}; planned and from_start
/// are {swing_deg, spin_deg}.
nlohmann::json move_report_json(std::string_view event, const MoveReport& report);

}  // namespace swingspin::json
