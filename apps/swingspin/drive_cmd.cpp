#include "drive_cmd.hpp"

#include <unistd.h>

#include <cstdio>
#include <iostream>

#include "report.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/core/frame_solve.hpp"
#include "swingspin/core/isb.hpp"
#include "swingspin/json/report_json.hpp"
#include "swingspin/rig/backend.hpp"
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
  auto mode = parse_plan_mode(options.mode);
  if (!mode) {
    std::cerr << "swingspin drive: --mode: " << mode.error().message << "\n";
    return 2;
  }
  const std::string rig_path =
      options.rig_path.empty() ? rigfile::default_rig_path() : options.rig_path;
  auto rig = rigfile::load_rig_file(rig_path);
  if (!rig) {
    std::cerr << "swingspin drive: " << rig.error().message << "\n";
    return 1;
  }
  SessionOptions so;
  so.rate_hz = options.rate_hz;
  so.realtime = options.realtime;
  auto session = swingspin::rig::open_session(*rig, rig_path, options.backend, so);
  if (!session) {
    std::cerr << "swingspin drive: " << session.error().message << "\n";
    return 1;
  }
  RigSession& s = **session;
  RigSession::install_stop_signals();
  const Rotation start = s.measured_orientation();

  // Every target is resolved (and the file checked) before anything moves.
  std::vector<Target> targets;
  std::vector<double> waits;  // wait before each target
  if (!options.sequence_path.empty()) {
    auto seq = sequence::load_sequence_file(options.sequence_path, start);
    if (!seq) {
      std::cerr << "swingspin drive: " << seq.error().message << "\n";
      return 1;
    }
    double pending_wait = 0.0;
    for (const sequence::Step& st : seq->steps) {
      if (st.kind == sequence::StepKind::wait) {
        pending_wait += st.wait_s;
        continue;
      }
      targets.push_back(
          Target{st.target, st.mode,
                 st.label.empty() ? format("line %zu: %s", st.line, st.text.c_str()) : st.label});
      waits.push_back(pending_wait);
      pending_wait = 0.0;
    }
  } else {
    auto t = target_from_options(options, *mode);
    if (!t) {
      std::cerr << "swingspin drive: " << t.error().message << "\n";
      return 2;
    }
    targets.push_back(*t);
    waits.push_back(0.0);
  }

  const bool tty = isatty(STDOUT_FILENO) == 1 && !options.json;
  if (!options.json) {
    std::printf("swingspin drive: %s (%s), %s, %.0f Hz\n", rig->name.c_str(), rig_path.c_str(),
                s.backend_description().c_str(), options.rate_hz);
    if (!s.measures_position()) {
      std::printf("  (hobby servos report no position: the poses shown are the commands)\n");
    }
  }
  JointAngles peak{};
  double worst_error = 0.0;
  for (std::size_t k = 0; k < targets.size(); ++k) {
    s.hold(waits[k]);
    if (swingspin::rig::RigSession::stop_requested()) {
      std::cerr << "swingspin drive: stopped by Ctrl-C before " << targets[k].label
                << " (the rig holds where it is)\n";
      return 1;
    }
    const Target& t = targets[k];
    if (!options.json) {
      std::printf("\n%s  (%s)\n", t.label.c_str(), std::string(to_string(t.mode)).c_str());
    }
    auto m = s.move_to(t.q_thorax_humerus, t.mode,
                       tty ? std::function<void(const MoveProgress&)>(progress_line)
                           : std::function<void(const MoveProgress&)>());
    if (tty) {
      std::printf("\n");
    }
    if (!m) {
      std::cerr << "swingspin drive: " << t.label << ": " << m.error().message << "\n";
      return 1;
    }
    for (std::size_t i = 0; i < 3; ++i) {
      peak[i] = std::max(peak[i], m->peak_speed_rad_s[i]);
    }
    worst_error = std::max(worst_error, m->error_rad);
    const SwingSpin rel = relative_to_start(start, m->reached);
    if (options.json) {
      json::MoveReport report;
      report.label = t.label;
      report.mode = t.mode;
      report.target = t.q_thorax_humerus;
      report.reached = m->reached;
      report.error_rad = m->error_rad;
      report.planned = m->swing_spin;
      report.from_start = rel;
      report.time_s = m->time_taken_s;
      report.peak_speed_rad_s = m->peak_speed_rad_s;
      std::cout << json::move_report_json("move", report).dump() << '\n' << std::flush;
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
  }
  const drivers::LoopStats st = s.loop_stats();
  if (options.json) {
    nlohmann::json summary = json::event_json("summary");
    summary["moves"] = targets.size();
    summary["worst_error_deg"] = rad_to_deg(worst_error);
    summary["time_s"] = s.time_s();
    summary["peak_speed_deg_s"] =
        nlohmann::json::array({rad_to_deg(peak[0]), rad_to_deg(peak[1]), rad_to_deg(peak[2])});
    summary["overruns"] = st.overruns;
    summary["loop"] = loop_stats_json(st, s.paced());
    std::cout << summary.dump() << '\n';
  } else {
    std::printf("\nSummary: %zu move%s, worst orientation error %.3f deg, %.2f s of rig time\n",
                targets.size(), targets.size() == 1 ? "" : "s", rad_to_deg(worst_error),
                s.time_s());
    for (std::size_t i = 0; i < 3; ++i) {
      std::printf("  joint %zu %-20s peak %6.1f deg/s (limit %.0f)\n", i + 1,
                  rig->joints[i].name.c_str(), rad_to_deg(peak[i]),
                  rad_to_deg(rig->joints[i].max_speed_rad_s));
    }
    std::printf(
        "  loop: %llu ticks, %llu overruns; %s\n", static_cast<unsigned long long>(st.ticks),
        static_cast<unsigned long long>(st.overruns), loop_stats_text(st, s.paced()).c_str());
  }
  return 0;
}

}  // namespace swingspin::app
