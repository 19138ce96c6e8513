#include "playback_cmd.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>

#include "report.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/json/core_json.hpp"
#include "swingspin/json/report_json.hpp"
#include "swingspin/readout_io/recording.hpp"
#include "swingspin/rig/playback.hpp"
#include "swingspin/rig/session.hpp"
#include "swingspin/rig/text.hpp"
#include "swingspin/rigfile/rigfile.hpp"

namespace swingspin::app {
namespace {

using rig::format;

int fail(const DriveOptions& o, int status, const std::string& message,
         std::optional<ErrorCode> code = std::nullopt) {
  std::cerr << "swingspin drive: " << message << "\n";
  if (o.json) {
    nlohmann::json j = json::event_json("error");
    j["message"] = message;
    j["code"] = code ? nlohmann::json(std::string(to_string(*code))) : nlohmann::json(nullptr);
    j["exit_status"] = status;
    std::cout << j.dump() << '\n' << std::flush;
  }
  return status;
}

/// What the playback will do: the plan's facts, its slowed and clamped
/// spans.
void print_facts(const DriveOptions& o, const RigDescription& rig, const rig::PlaybackPlan& pp,
                 std::size_t rows, bool calibrated) {
  const double approach_s = pp.approach.duration_s();
  const double playback_s = pp.playback.duration_s();
  if (o.json) {
    nlohmann::json j = json::event_json("playback_check");
    j["recording"] = o.recording_path;
    j["rows"] = rows;
    j["calibrated"] = calibrated;
    j["speed"] = o.speed;
    j["recorded_s"] = pp.recorded_s;
    j["approach_s"] = approach_s;
    j["playback_s"] = playback_s;
    j["peak_speed_deg_s"] = joint_degrees_json(pp.playback.peak_speed_rad_s());
    j["peak_accel_deg_s2"] = joint_degrees_json(pp.playback.peak_accel_rad_s2());
    j["max_speed_deg_s"] =
        joint_degrees_json({rig.joints[0].max_speed_rad_s, rig.joints[1].max_speed_rad_s,
                            rig.joints[2].max_speed_rad_s});
    j["max_accel_deg_s2"] =
        joint_degrees_json({rig.joints[0].max_accel_rad_s2, rig.joints[1].max_accel_rad_s2,
                            rig.joints[2].max_accel_rad_s2});
    nlohmann::json slowed = nlohmann::json::array();
    for (const rig::SlowedSpan& s : pp.slowed) {
      slowed.push_back({{"from_s", s.from_s},
                        {"to_s", s.to_s},
                        {"pace", s.pace},
                        {"from_rest", s.from_rest},
                        {"to_rest", s.to_rest}});
    }
    j["slowed"] = slowed;
    nlohmann::json clamped = nlohmann::json::array();
    for (const rig::ClampedSpan& c : pp.clamped) {
      clamped.push_back({{"from_s", c.from_s},
                         {"to_s", c.to_s},
                         {"max_distance_deg", rad_to_deg(c.max_distance_rad)},
                         {"line", c.first_line}});
    }
    j["clamped"] = clamped;
    j["damped_rows"] = pp.damped_rows;
    j["max_damped_error_deg"] = rad_to_deg(pp.max_damped_error_rad);
    j["first_row"] = json::pose_json(pp.approach.target());
    std::cout << j.dump() << '\n' << std::flush;
    return;
  }
  std::printf(
      "  %zu rows over %.2f s (%s), asked at %.2fx the recorded pace\n", rows, pp.recorded_s,
      calibrated ? "calibrated as recorded" : "UNCALIBRATED: the rig's nominal mounting", o.speed);
  std::printf("  to the first row: %.2f s (a joint move from where the model stands)\n",
              approach_s);
  std::printf("  the playback: %.2f s (%.2f s at the asked pace)\n", playback_s,
              pp.recorded_s / o.speed);
  const JointAngles& peak = pp.playback.peak_speed_rad_s();
  std::printf("  peak joint speeds %.0f, %.0f, %.0f deg/s (limits %.0f, %.0f, %.0f)\n",
              rad_to_deg(peak[0]), rad_to_deg(peak[1]), rad_to_deg(peak[2]),
              rad_to_deg(rig.joints[0].max_speed_rad_s), rad_to_deg(rig.joints[1].max_speed_rad_s),
              rad_to_deg(rig.joints[2].max_speed_rad_s));
  for (const rig::SlowedSpan& s : pp.slowed) {
    std::printf("  %s\n", rig::slowed_text(s).c_str());
  }
  for (const rig::ClampedSpan& c : pp.clamped) {
    std::printf("  %s\n", rig::clamped_text(c).c_str());
  }
  if (pp.damped_rows > 0) {
    std::printf(
        "  %zu row%s near a singular pose played with the joints kept close (at most %.2f deg "
        "from the recorded pose)\n",
        pp.damped_rows, pp.damped_rows == 1 ? "" : "s", rad_to_deg(pp.max_damped_error_rad));
  }
  if (pp.slowed.empty() && pp.clamped.empty()) {
    std::printf("  the model follows the whole recording at the asked pace\n");
  }
}

void progress_line(const rig::MoveProgress& p) {
  const int width = 30;
  const int filled = static_cast<int>(p.fraction * width);
  std::printf("\r  [%-*.*s] %3.0f%%  ISB %s ", width, filled, "##############################",
              100.0 * p.fraction, isb_columns(p.q_thorax_humerus).c_str());
  std::fflush(stdout);
}

}  // namespace

int run_playback(const DriveOptions& options) {
  if (!options.isb_deg.empty() || !options.quaternion.empty() || !options.axis_angle.empty() ||
      !options.frame.empty() || !options.sequence_path.empty()) {
    return fail(options, 2,
                "--recording plays a recorded movement: give no --isb, --quaternion, "
                "--axis-angle, --frame or --sequence with it");
  }
  const std::string rig_path =
      options.rig_path.empty() ? rigfile::default_rig_path() : options.rig_path;
  auto rig = rigfile::load_rig_file(rig_path);
  if (!rig) {
    return fail(options, 1, rig.error().message, rig.error().code);
  }
  // A bad recording is refused before any device is opened.
  auto recording = readout_io::read_recording(options.recording_path);
  if (!recording) {
    return fail(options, 1, recording.error().message, recording.error().code);
  }
  for (const std::string& w : recording->warnings) {
    std::fprintf(stderr, "swingspin drive: warning: %s\n", w.c_str());
  }
  const std::vector<rig::PlaybackPose> poses = rig::recording_poses(*recording, *rig);
  const bool calibrated = recording->header.mounting.has_value();

  rig::SessionOptions so;
  so.rate_hz = options.rate_hz;
  so.realtime = options.realtime;
  auto session = rig::open_session(*rig, rig_path, options.backend, so);
  if (!session) {
    return fail(options, 1, session.error().message, session.error().code);
  }
  rig::RigSession& s = **session;
  rig::RigSession::install_stop_signals();

  rig::PlaybackOptions po;
  po.speed = options.speed;
  po.period_s = 1.0 / options.rate_hz;
  auto planned =
      rig::plan_playback(*rig, s.controller().command_rad(), poses, po, options.recording_path);
  if (!planned) {
    return fail(options, 1, planned.error().message, planned.error().code);
  }
  if (!options.json) {
    std::printf("swingspin drive%s: %s on %s (%s), %s, %.0f Hz\n", options.check ? " --check" : "",
                options.recording_path.c_str(), rig->name.c_str(), rig_path.c_str(),
                s.backend_description().c_str(), options.rate_hz);
  }
  print_facts(options, *rig, *planned, poses.size(), calibrated);
  if (options.check) {
    if (!options.json) {
      std::printf("\nChecked: the playback would run within the joint limits; nothing moved.\n");
    }
    return 0;
  }
  const bool tty = isatty(STDOUT_FILENO) == 1 && !options.json;
  const auto progress = tty ? std::function<void(const rig::MoveProgress&)>(progress_line)
                            : std::function<void(const rig::MoveProgress&)>();
  auto to_start = s.run_plan(planned->approach);
  if (!to_start) {
    return fail(options, 1, "the move to the first row: " + to_start.error().message,
                to_start.error().code);
  }
  if (!options.json) {
    std::printf("\nplaying %s\n", options.recording_path.c_str());
  }
  auto played = s.run_plan(planned->playback, progress);
  if (tty) {
    std::printf("\n");
  }
  if (!played) {
    return fail(options, 1, "the playback: " + played.error().message, played.error().code);
  }
  const drivers::LoopStats st = s.loop_stats();
  if (options.json) {
    nlohmann::json j = json::event_json("summary");
    j["recording"] = options.recording_path;
    j["playback_s"] = played->time_taken_s;
    j["time_s"] = s.time_s();
    j["end"] = json::pose_json(played->reached);
    j["error_deg"] = rad_to_deg(played->error_rad);
    add_motion_summary_json(j, played->peak_speed_rad_s, played->commanded_peak_speed_rad_s, st,
                            s.paced());
    std::cout << j.dump() << '\n';
  } else {
    std::printf("\nSummary: played in %.2f s of rig time; at the end %s ISB %s, error %.3f deg\n",
                played->time_taken_s, s.measures_position() ? "reached" : "commanded",
                isb_columns(played->reached).c_str(), rad_to_deg(played->error_rad));
    print_motion_summary(*rig, played->peak_speed_rad_s, played->commanded_peak_speed_rad_s,
                         s.measures_position(), st, s.paced());
  }
  return 0;
}

}  // namespace swingspin::app
