// Shared pieces of the rig commands' output for people: the angles of a
// pose (ISB angles in columns), and the swing and spin relative to a start.
// (For machines: swingspin/json/report_json.hpp.)
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "swingspin/core/error.hpp"
#include "swingspin/core/kinematics.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/core/rotation.hpp"
#include "swingspin/core/swing_spin.hpp"
#include "swingspin/drivers/rt_loop.hpp"

namespace swingspin::app {

/// The swing of the long axis and the spin about it that take `start` to
/// `now` (both q_thorax_humerus), relative to the long axis at the start.
SwingSpin relative_to_start(const Rotation& start, const Rotation& now);

/// "plane elev axial" in degrees, fixed width, '*' after a pose within
/// 5 deg of a singular one (hanging or overhead).
std::string isb_columns(const Rotation& q_thorax_humerus);

/// The loop's figures for the `loop` (demo) and `summary` (drive) events:
/// ticks, overruns, the time inside the tick and, when the loop slept to
/// the wall clock (`paced`), how late each tick woke past its deadline
/// (wake_latency_{median,p99,max}_us; null when it ran as fast as it goes).
nlohmann::json loop_stats_json(const drivers::LoopStats& stats, bool paced);

/// The same for people: "tick median 1.2 us, p99 3.4 us, max 9.9 us" and,
/// when paced, "; woke median 55 us, p99 120 us, max 900 us late".
std::string loop_stats_text(const drivers::LoopStats& stats, bool paced);

/// Three joint angles (or speeds) in degrees, as a JSON array.
nlohmann::json joint_degrees_json(const JointAngles& a_rad);

/// The motion's figures in a `summary` event (drive, playback): the peak
/// joint speeds measured (or shown, on servos that cannot be read back) and
/// commanded, the overruns and the loop's figures.
void add_motion_summary_json(nlohmann::json& summary, const JointAngles& peak_rad_s,
                             const JointAngles& commanded_peak_rad_s,
                             const drivers::LoopStats& stats, bool paced);

/// The same for people: one line per joint (its name, the peaks, its speed
/// limit), then the loop's line.
void print_motion_summary(const RigDescription& rig, const JointAngles& peak_rad_s,
                          const JointAngles& commanded_peak_rad_s, bool measured,
                          const drivers::LoopStats& stats, bool paced);

/// Reports an error of a rig command (`drive`, `demo`): "swingspin
/// COMMAND: MESSAGE" on stderr and, with `json`, an `error` event on stdout
/// ({message, code: the error's name or null, exit_status}); returns
/// `exit_status`.
int report_error(const char* command, bool json, int exit_status, const std::string& message,
                 std::optional<ErrorCode> code = std::nullopt);

}  // namespace swingspin::app
