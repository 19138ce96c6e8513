#include "drive_cmd.hpp"

#include <unistd.h>

#include <array>
#include <cstdio>
#include <iostream>
#include <optional>

#include "playback_cmd.hpp"
#include "report.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/core/frame_solve.hpp"
#include "swingspin/core/isb.hpp"
#include "swingspin/json/core_json.hpp"
#include "swingspin/json/report_json.hpp"
#include "swingspin/rig/backend.hpp"
#include "swingspin/rig/lesson.hpp"
#include "swingspin/rig/session.hpp"
#include "swingspin/rig/text.hpp"
#include "swingspin/rigfile/rigfile.hpp"
#include "swingspin/sequence/sequence.hpp"

namespace swingspin::app {
namespace {

using rig::format;
using rig::MoveProgress;
using rig::RigSession;
using rig::SessionOptions;

struct Target {
  Rotation q_thorax_humerus;
  PlanMode mode;
  std::string label;
};

/// The one target given on the command line.
Result<Target> target_from_options(const DriveOptions& o, PlanMode mode) {
  int given = 0;
  given += o.isb_deg.empty() ? 0 : 1;
  given += o.quaternion.empty() ? 0 : 1;
  given += o.axis_angle.empty() ? 0 : 1;
  given += o.frame.empty() ? 0 : 1;
  if (given != 1) {
    return Error{ErrorCode::parse,
                 "give exactly one target: --isb, --quaternion, --axis-angle, --frame, or a "
                 "--sequence"};
  }
  if (!o.isb_deg.empty()) {
    if (auto s = check_isb_deg(o.isb_deg[0], o.isb_deg[1], o.isb_deg[2]); !s) {
      return Error{s.error().code, "--isb: " + s.error().message};
    }
    return Target{rotation_from_isb(deg_to_rad(o.isb_deg[0]), deg_to_rad(o.isb_deg[1]),
                                    deg_to_rad(o.isb_deg[2])),
                  mode, format("ISB %.1f %.1f %.1f", o.isb_deg[0], o.isb_deg[1], o.isb_deg[2])};
  }
  if (!o.quaternion.empty()) {
    auto r = Rotation::from_quaternion(
        Quaternion::from_wxyz(o.quaternion[0], o.quaternion[1], o.quaternion[2], o.quaternion[3]));
    if (!r) {
      return Error{r.error().code, "--quaternion: " + r.error().message};
    }
    return Target{*r, mode, "quaternion"};
  }
  if (!o.axis_angle.empty()) {
    if (auto s = check_rotation_angle_deg(o.axis_angle[3], "--axis-angle"); !s) {
      return s.error();
    }
    auto r = Rotation::from_axis_angle({o.axis_angle[0], o.axis_angle[1], o.axis_angle[2]},
                                       deg_to_rad(o.axis_angle[3]));
    if (!r) {
      return Error{r.error().code, "--axis-angle: " + r.error().message};
    }
    return Target{*r, mode,
                  format("%.1f deg about [%g, %g, %g]", o.axis_angle[3], o.axis_angle[0],
                         o.axis_angle[1], o.axis_angle[2])};
  }
  const Frame to{{o.frame[0], o.frame[1], o.frame[2]},
                 {o.frame[3], o.frame[4], o.frame[5]},
                 {o.frame[6], o.frame[7], o.frame[8]}};
  auto solved = solve_frames(Frame::standard(), to, {.axis = FrameAxis::F2});
  if (!solved) {
    return Error{solved.error().code, "--frame: " + solved.error().message};
  }
  return Target{solved->rotation, mode, "frame"};
}

/// Reports an error: text on stderr and, with --json, an `error` event on
/// stdout (report_error); returns the exit status.
int fail(const DriveOptions& o, int status, const std::string& message,
         std::optional<ErrorCode> code = std::nullopt) {
  return report_error("drive", o.json, status, message, code);
}

/// The sequence file, or standard input for "-" (read once into `stdin_text`
/// and parsed from there again on later calls).
Result<sequence::Sequence> load_sequence(const std::string& path, const Rotation& start,
                                         std::optional<std::string>& stdin_text) {
  if (path != "-") {
    return sequence::load_sequence_file(path, start);
  }
  if (!stdin_text) {
    std::string text;
    std::array<char, 4096> buf{};
    while (std::cin.read(buf.data(), buf.size()) || std::cin.gcount() > 0) {
      text.append(buf.data(), static_cast<std::size_t>(std::cin.gcount()));
      if (text.size() > sequence::kMaxSequenceFileBytes) {
        return Error{ErrorCode::out_of_range, "<stdin>: more than " +
                                                  std::to_string(sequence::kMaxSequenceFileBytes) +
                                                  " bytes: not a sequence"};
      }
    }
    stdin_text = std::move(text);
  }
  return sequence::parse_sequence(*stdin_text, "<stdin>", start);
}

std::string speeds_text(const RigDescription& rig, const JointAngles& speed_rad_s) {
  std::string t;
  for (std::size_t i = 0; i < 3; ++i) {
    t += format("%s%.0f/%.0f", i == 0 ? "" : ", ", rad_to_deg(speed_rad_s[i]),
                rad_to_deg(rig.joints[i].max_speed_rad_s));
  }
  return t + " deg/s";
}

/// --check: what each planned move would do, nothing moved.
void print_check(const DriveOptions& o, const RigDescription& rig, const Rotation& start,
                 const std::vector<rig::PlannedMove>& moves) {
  double total_s = 0.0;
  for (std::size_t k = 0; k < moves.size(); ++k) {
    const rig::PlannedMove& pm = moves[k];
    const rig::MoveFacts& f = pm.facts;
    total_s += pm.move.wait_before_s + f.duration_s;
    if (o.json) {
      nlohmann::json j = json::event_json("check");
      j["index"] = k + 1;
      j["label"] = pm.move.label;
      j["where"] = pm.move.where;
      j["mode"] = std::string(to_string(pm.move.mode));
      j["duration_s"] = f.duration_s;
      j["peak_speed_deg_s"] = joint_degrees_json(f.peak_speed_rad_s);
      j["max_speed_deg_s"] =
          joint_degrees_json({rig.joints[0].max_speed_rad_s, rig.joints[1].max_speed_rad_s,
                              rig.joints[2].max_speed_rad_s});
      j["joint_travel_deg"] = joint_degrees_json(f.travel_rad);
      j["turn_deg"] = rad_to_deg(f.turn_rad);
      j["reconfigurations"] = f.reconfigurations;
      j["singular_passes"] = f.singular_passes;
      j["large_joint_travel"] = f.large_joint_travel;
      std::cout << j.dump() << '\n';
      continue;
    }
    std::printf("%3zu  %s  (%s)\n", k + 1, pm.move.label.c_str(),
                std::string(to_string(pm.move.mode)).c_str());
    std::printf(
        "     %.2f s; peak joint speeds %s; arm turns %.1f deg, joints travel %.0f, %.0f, "
        "%.0f deg\n",
        f.duration_s, speeds_text(rig, f.peak_speed_rad_s).c_str(), rad_to_deg(f.turn_rad),
        rad_to_deg(f.travel_rad[0]), rad_to_deg(f.travel_rad[1]), rad_to_deg(f.travel_rad[2]));
    std::printf(
        "     %zu reconfiguration%s (aligned joints turning together, the arm still); "
        "near a singular pose %zu time%s\n",
        f.reconfigurations, f.reconfigurations == 1 ? "" : "s", f.singular_passes,
        f.singular_passes == 1 ? "" : "s");
    if (f.large_joint_travel) {
      std::printf("     CAUTION: %s\n", rig::large_travel_text(rig, f).c_str());
    }
  }
  if (o.json) {
    nlohmann::json j = json::event_json("check_summary");
    j["moves"] = moves.size();
    j["would_run"] = true;
    j["time_s"] = total_s;
    j["start"] = json::pose_json(start);
    std::cout << j.dump() << '\n';
  } else {
    std::printf(
        "\nChecked: all %zu move%s would run, about %.1f s with the waits; nothing "
        "moved.\n",
        moves.size(), moves.size() == 1 ? "" : "s", total_s);
  }
}

/// The session, opened as --resume asks: a latched fault acknowledged.
/// Without --resume a latched fault refuses the run, saying how to go on.
Result<std::unique_ptr<RigSession>> open_drive_session(const DriveOptions& o,
                                                       const RigDescription& rig,
                                                       const std::string& rig_path,
                                                       SessionOptions so) {
  so.acknowledge_latched = o.resume;
  auto session = swingspin::rig::open_session(rig, rig_path, o.backend, so);
  if (!session && session.error().code == ErrorCode::invalid_state && !o.resume) {
    return Error{session.error().code,
                 session.error().message +
                     ". To acknowledge it, run the command again with --resume: it clears the "
                     "fault, measures where the arm stands and goes on from there"};
  }
  return session;
}

/// --resume: what was acknowledged, and the pose measured before planning.
void report_resume(const DriveOptions& o, const RigSession& s, const Rotation& start) {
  if (!o.resume) {
    return;
  }
  const std::string& ack = s.acknowledged_at_open();
  if (o.json) {
    nlohmann::json j = json::event_json("resume");
    j["acknowledged"] = ack.empty() ? nlohmann::json(nullptr) : nlohmann::json(ack);
    j["start"] = json::pose_json(start);
    std::cout << j.dump() << '\n' << std::flush;
    return;
  }
  std::printf(
      "  resume: %s; the arm stands at ISB %s (measured), every move is planned from "
      "there\n",
      ack.empty() ? "nothing was latched" : ack.c_str(), isb_columns(start).c_str());
}

void progress_line(const MoveProgress& p) {
  const int width = 30;
  const int filled = static_cast<int>(p.fraction * width);
  std::printf("\r  [%-*.*s] %3.0f%%  %-11s  ISB %s ", width, filled,
              "##############################", 100.0 * p.fraction,
              std::string(to_string(p.phase)).c_str(), isb_columns(p.q_thorax_humerus).c_str());
  std::fflush(stdout);
}

}  // namespace

int run_drive(const DriveOptions& options) {
  if (!options.recording_path.empty()) {
    return run_playback(options);
  }
  auto mode = parse_plan_mode(options.mode);
  if (!mode) {
    return fail(options, 2, "--mode: " + mode.error().message, mode.error().code);
  }
  const std::string rig_path =
      options.rig_path.empty() ? rigfile::default_rig_path() : options.rig_path;
  auto rig = rigfile::load_rig_file(rig_path);
  if (!rig) {
    return fail(options, 1, rig.error().message, rig.error().code);
  }
  // A bad target or sequence file is refused before any device is opened.
  std::optional<std::string> stdin_text;
  std::optional<Target> single;
  if (!options.sequence_path.empty()) {
    if (auto seq = load_sequence(options.sequence_path, Rotation::identity(), stdin_text); !seq) {
      return fail(options, 1, seq.error().message, seq.error().code);
    }
  } else {
    auto t = target_from_options(options, *mode);
    if (!t) {
      return fail(options, 2, t.error().message, t.error().code);
    }
    single = *t;
  }
  // The broker's options too, before any device is opened.
  if (Status st = check_mqtt_options(options.mqtt); !st) {
    return fail(options, rig::is_usage_error(st.error()) ? 2 : 1, st.error().message,
                st.error().code);
  }
  SessionOptions so;
  so.rate_hz = options.rate_hz;
  so.realtime = options.realtime;
  auto session = open_drive_session(options, *rig, rig_path, so);
  if (!session) {
    return fail(options, 1, session.error().message, session.error().code);
  }
  RigSession& s = **session;
  RigSession::install_stop_signals();
  const Rotation start = s.measured_orientation();
  CommandStation station("drive");
  if (Status st = station.start(
          options.mqtt,
          {{"rig", rig_path}, {"backend", s.backend_description()}, {"rate_hz", options.rate_hz}});
      !st) {
    return fail(options, rig::is_usage_error(st.error()) ? 2 : 1, st.error().message,
                st.error().code);
  }
  station.watch(s);

  // The whole lesson: every move, and the wait before it.
  std::vector<rig::LessonMove> lesson;
  if (single) {
    lesson.push_back({single->q_thorax_humerus, single->mode, single->label, "", 0.0});
  } else {
    // Parsed from where the rig stands (relative steps before the first
    // absolute one are relative to it).
    auto seq = load_sequence(options.sequence_path, start, stdin_text);
    if (!seq) {
      return fail(options, 1, seq.error().message, seq.error().code);
    }
    const std::string source = options.sequence_path == "-" ? "<stdin>" : options.sequence_path;
    double pending_wait = 0.0;
    for (const sequence::Step& st : seq->steps) {
      if (st.kind == sequence::StepKind::wait) {
        pending_wait += st.wait_s;
        continue;
      }
      lesson.push_back(
          {st.target, st.mode,
           st.label.empty() ? format("line %zu: %s", st.line, st.text.c_str()) : st.label,
           format("%s:%zu", source.c_str(), st.line), pending_wait});
      pending_wait = 0.0;
    }
  }
  // Planned and checked whole, each move from where the one before ends,
  // before anything moves.
  PlanOptions po;
  po.period_s = 1.0 / options.rate_hz;
  auto planned = rig::plan_lesson(*rig, rig_path, s.controller().command_rad(), lesson, po);
  if (!planned) {
    return fail(options, 1, planned.error().message, planned.error().code);
  }
  if (options.check) {
    if (!options.json) {
      std::printf("swingspin drive --check: %s (%s), %s, %.0f Hz\n\n", rig->name.c_str(),
                  rig_path.c_str(), s.backend_description().c_str(), options.rate_hz);
    }
    print_check(options, *rig, start, *planned);
    return 0;
  }

  const bool tty = isatty(STDOUT_FILENO) == 1 && !options.json;
  if (!options.json) {
    std::printf("swingspin drive: %s (%s), %s, %.0f Hz\n", rig->name.c_str(), rig_path.c_str(),
                s.backend_description().c_str(), options.rate_hz);
    std::printf("  checked: all %zu move%s can run within the joint limits\n", planned->size(),
                planned->size() == 1 ? "" : "s");
    if (!s.measures_position()) {
      std::printf("  (hobby servos report no position: the poses shown are the commands)\n");
    }
  }
  report_resume(options, s, start);
  JointAngles peak{};
  JointAngles peak_commanded{};
  double worst_error = 0.0;
  const double tolerance_rad = s.settle_tolerance_rad();
  for (std::size_t k = 0; k < planned->size(); ++k) {
    const rig::PlannedMove& pm = (*planned)[k];
    const rig::LessonMove& t = pm.move;
    s.hold(t.wait_before_s);
    if (swingspin::rig::RigSession::stop_requested()) {
      return fail(options, 1,
                  "stopped by Ctrl-C before " + t.label + " (the rig holds where it is)",
                  ErrorCode::invalid_state);
    }
    if (const ControllerState cs = s.controller().state();
        cs == ControllerState::fault || cs == ControllerState::stopped) {
      return fail(options, 1,
                  std::string(t.wait_before_s > 0.0 ? "during the wait before " : "before ") +
                      t.label + ": " + s.halt_text(),
                  ErrorCode::io);
    }
    if (!options.json) {
      std::printf("\n%s  (%s)\n", t.label.c_str(), std::string(to_string(t.mode)).c_str());
    }
    if (pm.facts.large_joint_travel) {
      const std::string caution = rig::large_travel_text(*rig, pm.facts);
      if (options.json) {
        nlohmann::json j = json::event_json("caution");
        j["label"] = t.label;
        j["message"] = caution;
        std::cout << j.dump() << '\n' << std::flush;
      } else {
        std::printf("  CAUTION: %s\n", caution.c_str());
        std::fflush(stdout);
      }
    }
    station.event("move", s.time_s(), {{"label", t.label}});
    auto m = s.run_plan(pm.plan,
                        tty || station.active()
                            ? std::function<void(const MoveProgress&)>([&](const MoveProgress& p) {
                                if (tty) {
                                  progress_line(p);
                                }
                                station.model_sample(s.time_s(), p.q_thorax_humerus);
                              })
                            : std::function<void(const MoveProgress&)>());
    if (tty) {
      std::printf("\n");
    }
    if (!m) {
      return fail(options, 1, t.label + ": " + m.error().message, m.error().code);
    }
    for (std::size_t i = 0; i < 3; ++i) {
      peak[i] = std::max(peak[i], m->peak_speed_rad_s[i]);
      peak_commanded[i] = std::max(peak_commanded[i], m->commanded_peak_speed_rad_s[i]);
    }
    worst_error = std::max(worst_error, m->error_rad);
    station.event("reached", s.time_s(),
                  {{"label", t.label},
                   {"error_deg", rad_to_deg(m->error_rad)},
                   {"q_thorax_humerus", json::rotation_json(m->reached)}});
    const SwingSpin rel = relative_to_start(start, m->reached);
    if (options.json) {
      json::MoveReport report;
      report.label = t.label;
      report.mode = t.mode;
      report.target = t.target;
      report.reached = m->reached;
      report.error_rad = m->error_rad;
      report.planned = m->swing_spin;
      report.from_start = rel;
      report.time_s = m->time_taken_s;
      report.peak_speed_rad_s = m->peak_speed_rad_s;
      nlohmann::json j = json::move_report_json("move", report);
      j["commanded_peak_speed_deg_s"] = joint_degrees_json(m->commanded_peak_speed_rad_s);
      j["proven_speed_deg_s"] = joint_degrees_json(m->proven_speed_rad_s);
      std::cout << j.dump() << '\n' << std::flush;
    } else {
      std::printf("  planned: swing %.1f deg, then spin %.1f deg\n",
                  rad_to_deg(m->swing_spin.swing_angle_rad),
                  rad_to_deg(m->swing_spin.spin_angle_rad));
      std::printf("  %s ISB %s  error %.3f deg  in %.2f s\n",
                  s.measures_position() ? "reached:  " : "commanded:",
                  isb_columns(m->reached).c_str(), rad_to_deg(m->error_rad), m->time_taken_s);
      std::printf("  from the start: swing %.1f deg, spin %.1f deg\n",
                  rad_to_deg(rel.swing_angle_rad), rad_to_deg(rel.spin_angle_rad));
    }
    if (!m->overspeed.empty()) {
      return fail(options, 1, t.label + ": " + m->overspeed, ErrorCode::device);
    }
    if (auto short_by = rig::short_of_target(*rig, rig_path, pm, *m, tolerance_rad)) {
      return fail(options, 1, t.label + ": " + *short_by, ErrorCode::out_of_range);
    }
  }
  const drivers::LoopStats st = s.loop_stats();
  if (options.json) {
    nlohmann::json summary = json::event_json("summary");
    summary["moves"] = planned->size();
    summary["worst_error_deg"] = rad_to_deg(worst_error);
    summary["time_s"] = s.time_s();
    add_motion_summary_json(summary, peak, peak_commanded, st, s.paced());
    std::cout << summary.dump() << '\n';
  } else {
    std::printf("\nSummary: %zu move%s, worst orientation error %.3f deg, %.2f s of rig time\n",
                planned->size(), planned->size() == 1 ? "" : "s", rad_to_deg(worst_error),
                s.time_s());
    print_motion_summary(*rig, peak, peak_commanded, s.measures_position(), st, s.paced());
  }
  return 0;
}

}  // namespace swingspin::app
