#include "demo_cmd.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <iostream>
#include <optional>
#include <string>

#include "report.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/core/frame_solve.hpp"
#include "swingspin/core/readout.hpp"
#include "swingspin/json/core_json.hpp"
#include "swingspin/json/report_json.hpp"
#include "swingspin/json/sample_json.hpp"
#include "swingspin/rig/data.hpp"
#include "swingspin/rig/lesson.hpp"
#include "swingspin/rig/session.hpp"
#include "swingspin/rig/text.hpp"
#include "swingspin/rigfile/rigfile.hpp"
#include "swingspin/sequence/sequence.hpp"
#include "swingspin/web/publisher.hpp"

namespace swingspin::app {
namespace {

using nlohmann::json;
using rig::MoveProgress;
using rig::MoveResult;
using rig::RigSession;
using rig::SessionOptions;

void print_json(const json& j) {
  std::cout << j.dump() << '\n' << std::flush;
}

json move_json(const char* event, const std::string& label, const MoveResult& m,
               const Rotation& start) {
  swingspin::json::MoveReport report;
  report.label = label;
  report.target = m.target;
  report.reached = m.reached;
  report.error_rad = m.error_rad;
  report.planned = m.swing_spin;
  report.from_start = relative_to_start(start, m.reached);
  report.time_s = m.time_taken_s;
  report.peak_speed_rad_s = m.peak_speed_rad_s;
  return swingspin::json::move_report_json(event, report);
}

/// Reports an error: text on stderr and, with --json, an `error` event on
/// stdout (report_error, as drive does); returns the exit status.
int fail(const DemoOptions& o, int status, const std::string& message,
         std::optional<ErrorCode> code = std::nullopt) {
  return report_error("demo", o.json, status, message, code);
}

/// A report line: {"schema", "event", ...the fields}.
json event(const char* name, const json& fields) {
  json j = swingspin::json::event_json(name);
  j.update(fields);
  return j;
}

void print_row(const std::string& index, const std::string& label, const MoveResult& m,
               const Rotation& start) {
  const SwingSpin rel = relative_to_start(start, m.reached);
  const std::string shown = label.size() > 30 ? label.substr(0, 29) + "~" : label;
  std::printf(" %2s  %-30s %s  %s  %6.3f  %6.1f %6.1f  %5.2f\n", index.c_str(), shown.c_str(),
              isb_columns(m.target).c_str(), isb_columns(m.reached).c_str(),
              rad_to_deg(m.error_rad), rad_to_deg(rel.swing_angle_rad),
              rad_to_deg(rel.spin_angle_rad), m.time_taken_s);
}

/// The readout of where the rig is: its base is the thorax, so the
/// orientation is exact (calibrated, in the sense of the browser view).
AnatomicalReadout rig_readout(double t_s, const Rotation& q_thorax_humerus) {
  AnatomicalReadout r = anatomical_readout(q_thorax_humerus);
  r.t_s = t_s;
  r.calibrated = true;
  r.thorax_source = ThoraxSource::calibration;
  return r;
}

/// With the browser view, the rig holds its last pose (and the page keeps
/// showing it) until Ctrl-C.
template <class Hold>
void keep_serving(const web::WebView* view, Hold&& hold) {
  if (view == nullptr) {
    return;
  }
  while (!RigSession::stop_requested()) {
    hold(0.25);
  }
}

/// Why two poses reached by different paths differ a little: the servos
/// rest anywhere within their deadband of each command, in the rig's own
/// terms (hobby servos in microseconds, others in their units).
std::string accuracy_text(const RigDescription& rig, const RigSession& s) {
  bool hobby = true;
  double widest_deg = 0.0;
  double widest_units = 0.0;
  for (std::size_t i = 0; i < 3; ++i) {
    const BusKind bus = rig.joints[i].servo.bus;
    hobby = hobby && (bus == BusKind::bridge_pwm || bus == BusKind::maestro);
    const double d = s.deadband_rad(i);
    if (rad_to_deg(d) > widest_deg) {
      widest_deg = rad_to_deg(d);
      widest_units = d * rig.joints[i].servo.units_per_rad;
    }
  }
  // Each end pose lies within the sum of the joints' deadbands of the same
  // commanded orientation: the two can differ by twice that.
  const double bound_deg = 2.0 * rad_to_deg(s.settle_tolerance_rad());
  return rig::format(
      "each servo rests anywhere within its deadband of the command (%s%.3g %s, up to %.2f deg "
      "a joint on this model), so two poses reached by different paths can differ by up to "
      "%.1f deg",
      hobby ? "the hobby servos' " : "", widest_units, hobby ? "us" : "counts", widest_deg,
      bound_deg);
}

/// The station's status says what it is; a session that stops or faults
/// is an event at the end (CommandStation::watch).
Status start_demo_station(CommandStation& station, const DemoOptions& o,
                          const std::string& rig_path, const std::string& seq_path, RigSession& s) {
  if (Status st = station.start(o.mqtt, {{"rig", rig_path},
                                         {"sequence", seq_path},
                                         {"backend", s.backend_description()},
                                         {"rate_hz", o.rate_hz}});
      !st) {
    return st;
  }
  station.watch(s);
  return {};
}

/// A move's end as an event: the pose reached and the error, as drive's;
/// a joint proven over its speed limit is a fault (the demo stops there).
void publish_reached(CommandStation& station, const RigSession& s, const rig::PlannedMove& pm,
                     const Result<MoveResult>& m) {
  if (m) {
    station.event("reached", s.time_s(),
                  {{"label", pm.move.label},
                   {"error_deg", rad_to_deg(m->error_rad)},
                   {"q_thorax_humerus", swingspin::json::rotation_json(m->reached)}});
    if (!m->overspeed.empty()) {
      station.event("fault", s.time_s(), {{"message", pm.move.where + ": " + m->overspeed}});
    }
  }
}

}  // namespace

int run_demo(const DemoOptions& options) {
  const std::string rig_path =
      options.rig_path.empty() ? rigfile::default_rig_path() : options.rig_path;
  auto rig = rigfile::load_rig_file(rig_path);
  if (!rig) {
    return fail(options, 1, rig.error().message, rig.error().code);
  }
  const std::string seq_path = swingspin::rig::data_path("sequences") + "/codman.seq";
  // The broker's options before anything is opened.
  if (Status st = check_mqtt_options(options.mqtt); !st) {
    return fail(options, rig::is_usage_error(st.error()) ? 2 : 1, st.error().message,
                st.error().code);
  }
  // The browser view first: a port in use fails before anything moves.
  auto view = start_web_view(options.web);
  if (!view) {
    return fail(options, 1, view.error().message, view.error().code);
  }
  SessionOptions so;
  so.rate_hz = options.rate_hz;
  // Watched in a browser, the simulated rig moves at the pace of a real one.
  so.realtime = options.realtime || *view != nullptr;
  if (*view != nullptr) {
    so.progress_hz = 60.0;
  }
  auto session = swingspin::rig::open_session(*rig, rig_path, options.backend, so);
  if (!session) {
    return fail(options, 1, session.error().message, session.error().code);
  }
  RigSession& s = **session;
  RigSession::install_stop_signals();
  CommandStation station("demo");
  if (Status st = start_demo_station(station, options, rig_path, seq_path, s); !st) {
    return fail(options, rig::is_usage_error(st.error()) ? 2 : 1, st.error().message,
                st.error().code);
  }
  web::WebPublisher publisher(view->get());
  swingspin::json::SampleInfo info;
  info.source = "rig";
  info.source_description = s.is_hardware() ? s.backend_description() : "simulated rig";
  auto show = [&](const Rotation& q_thorax_humerus) {
    if (publisher.active() || station.active()) {
      json j =
          swingspin::json::sample_json(s.time_s(), rig_readout(s.time_s(), q_thorax_humerus), info);
      station.sample(j, s.time_s());
      publisher.offer(std::move(j));
    }
  };
  // Shown in the browser or published: the pose while the arm moves and holds.
  const bool watched = publisher.active() || station.active();
  const std::function<void(const MoveProgress&)> progress =
      watched ? std::function<void(const MoveProgress&)>(
                    [&](const MoveProgress& p) { show(p.q_thorax_humerus); })
              : std::function<void(const MoveProgress&)>();
  // Holds in slices of whole ticks (about a 60th of a second, at least a
  // tick), so that the view keeps moving with the rig.
  auto hold = [&](double seconds) {
    if (!watched) {
      s.hold(seconds);
      return;
    }
    const double rate_hz = so.rate_hz;
    const auto total = static_cast<long long>(std::llround(seconds * rate_hz));
    const long long slice = std::max(1LL, std::llround(rate_hz / 60.0));
    for (long long done = 0; done < total && !RigSession::stop_requested();) {
      const long long n = std::min(slice, total - done);
      s.hold(static_cast<double>(n) / rate_hz);
      done += n;
      show(s.measured_orientation());
    }
  };
  // A move whose readings prove a joint over its speed limit is a fault
  // (MoveResult::overspeed): the demo stops there, as on any other fault.
  auto run = [&](const rig::PlannedMove& pm) -> Result<MoveResult> {
    station.event("move", s.time_s(), {{"label", pm.move.label}});
    auto m = s.run_plan(pm.plan, progress);
    show(s.measured_orientation());
    publisher.flush();
    publish_reached(station, s, pm, m);
    if (m && !m->overspeed.empty()) {
      return Error{ErrorCode::device, m->overspeed};
    }
    return m;
  };
  // Every "from the start" figure is measured from the hanging pose (the
  // zero pose of the ISB angles), wherever the rig stands when the demo
  // begins (a second run over a port starts where the first ended).
  const Rotation start = Rotation::identity();
  const Rotation found = s.measured_orientation();
  const bool away = found.angular_distance_rad(start) > s.settle_tolerance_rad();
  show(found);
  publisher.flush();
  auto seq = sequence::load_sequence_file(seq_path, start);
  if (!seq) {
    return fail(options, 1, seq.error().message, seq.error().code);
  }
  // The whole demo, planned and checked before anything moves: to the
  // hanging pose first when the arm is elsewhere, the sequence, back to
  // the start, and the direct move to the sequence's end pose.
  std::vector<rig::LessonMove> lesson;
  if (away) {
    lesson.push_back({start, PlanMode::joint, "to the hanging pose first", "", 0.0});
  }
  const sequence::Step* last_move = nullptr;
  double pending_wait = 0.0;
  for (const sequence::Step& step : seq->steps) {
    if (step.kind == sequence::StepKind::wait) {
      pending_wait += step.wait_s;
      continue;
    }
    lesson.push_back({step.target, step.mode, step.label.empty() ? step.text : step.label,
                      rig::format("%s:%zu", seq_path.c_str(), step.line), pending_wait});
    pending_wait = 0.0;
    last_move = &step;
  }
  const std::size_t codman_end_index = lesson.size();
  lesson.push_back({start, PlanMode::joint, "back to the start (joint)", "", pending_wait});
  lesson.push_back(
      {last_move->target, PlanMode::swing_then_spin, "swing then spin to the end", "", 0.0});
  PlanOptions po;
  po.period_s = 1.0 / options.rate_hz;
  const auto plan_w0 = std::chrono::steady_clock::now();
  auto planned = rig::plan_lesson(*rig, rig_path, s.controller().command_rad(), lesson, po);
  // The wall time of the run counts the planning, done here for all moves.
  const double plan_wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - plan_w0).count();
  if (!planned) {
    return fail(options, 1, planned.error().message, planned.error().code);
  }
  if (options.check) {
    for (std::size_t k = 0; k < planned->size(); ++k) {
      const rig::PlannedMove& pm = (*planned)[k];
      if (options.json) {
        print_json(event("check", {{"index", k + 1},
                                   {"label", pm.move.label},
                                   {"duration_s", pm.facts.duration_s},
                                   {"reconfigurations", pm.facts.reconfigurations},
                                   {"singular_passes", pm.facts.singular_passes},
                                   {"large_joint_travel", pm.facts.large_joint_travel}}));
      } else {
        std::printf(
            "%3zu  %-50s %5.2f s, peak joint speeds %.0f, %.0f, %.0f deg/s%s\n", k + 1,
            pm.move.label.c_str(), pm.facts.duration_s, rad_to_deg(pm.facts.peak_speed_rad_s[0]),
            rad_to_deg(pm.facts.peak_speed_rad_s[1]), rad_to_deg(pm.facts.peak_speed_rad_s[2]),
            pm.facts.large_joint_travel ? " (CAUTION: large joint travel)" : "");
      }
    }
    if (options.json) {
      print_json(event("check_summary", {{"moves", planned->size()}, {"would_run", true}}));
    } else {
      std::printf("\nChecked: the demo's %zu moves would all run on %s; nothing moved.\n",
                  planned->size(), rig->name.c_str());
    }
    return 0;
  }

  if (options.json) {
    print_json(event("start", {{"rig", rig->name},
                               {"rig_file", rig_path},
                               {"sequence", seq_path},
                               {"rate_hz", options.rate_hz},
                               {"backend", s.backend_description()},
                               {"timing", s.realtime_report()},
                               {"web_url", *view != nullptr ? json((*view)->url()) : json(nullptr)},
                               {"start", swingspin::json::pose_json(start)},
                               {"found", swingspin::json::pose_json(found)},
                               {"moves_to_hanging_first", away}}));
  } else {
    std::printf("swingspin demo: Codman's paradox on the %s\n\n",
                s.is_hardware() ? "rig" : "simulated rig");
    std::printf("  rig       %s  (%s)\n", rig->name.c_str(), rig_path.c_str());
    if (s.is_hardware()) {
      std::printf("  loop      %.0f Hz on %s\n", options.rate_hz, s.backend_description().c_str());
    } else {
      std::printf("  loop      %.0f Hz, simulated servos and sensor, no hardware\n",
                  options.rate_hz);
    }
    std::printf("  sequence  %s\n", seq_path.c_str());
    std::printf("  timing    %s\n", s.realtime_report().c_str());
    if (*view != nullptr) {
      std::printf("  browser   %s  (the 3D arm and its angles, live)\n", (*view)->url().c_str());
    }
    std::printf("\n");
  }
  // Watched in a browser: the arm waits, hanging, until someone watches.
  if (*view != nullptr && !options.web_start_now) {
    if (options.json) {
      std::fprintf(stderr, "swingspin demo: waiting for a page at %s (Ctrl-C quits)\n",
                   (*view)->url().c_str());
    } else {
      std::printf(
          "Open %s in a browser: the arm starts moving when the page is open "
          "(Ctrl-C quits).\n\n",
          (*view)->url().c_str());
      std::fflush(stdout);
    }
    while ((*view)->stats().viewers == 0) {
      if (RigSession::stop_requested()) {
        return 0;
      }
      hold(0.1);
    }
    hold(1.0);  // a moment for the page to show the arm at rest
  }
  if (away) {
    if (!options.json) {
      std::printf(
          "The arm is not hanging (it stands at %s): it moves to the hanging pose "
          "first.\n\n",
          rig::isb_text(found).c_str());
      std::fflush(stdout);
    }
    auto m = run((*planned)[0]);
    if (!m) {
      return fail(options, 1, "moving to the hanging pose: " + m.error().message, m.error().code);
    }
  }
  if (!options.json) {
    std::printf(
        "The arm hangs at the side. It makes three swings, and none of them is a spin:\n\n");
    std::printf(
        "  #  move                            target (ISB, deg)      reached (ISB, deg)    "
        "error   from the start    time\n");
    std::printf(
        "                                     plane   elev  axial    plane   elev  axial    "
        "deg     swing   spin      s\n");
  }

  int index = 0;
  MoveResult last;
  for (std::size_t k = away ? 1 : 0; k < codman_end_index; ++k) {
    const rig::PlannedMove& pm = (*planned)[k];
    hold(pm.move.wait_before_s);
    if (RigSession::stop_requested()) {
      return fail(options, 1,
                  "stopped by Ctrl-C before " + pm.move.where + " (the rig holds where it is)",
                  ErrorCode::invalid_state);
    }
    if (const ControllerState cs = s.controller().state();
        cs == ControllerState::fault || cs == ControllerState::stopped) {
      return fail(options, 1, "during the wait before " + pm.move.where + ": " + s.halt_text(),
                  ErrorCode::io);
    }
    auto m = run(pm);
    if (!m) {
      return fail(options, 1, pm.move.where + ": " + m.error().message, m.error().code);
    }
    ++index;
    last = *m;
    if (options.json) {
      json j = move_json("step", pm.move.label, *m, start);
      j["index"] = index;
      print_json(j);
    } else {
      print_row(std::to_string(index), pm.move.label, *m, start);
    }
  }

  // The paradox, measured on the rig.
  const Rotation codman_end = s.measured_orientation();
  const SwingSpin paradox = relative_to_start(start, codman_end);
  const Eigen::Vector3d long_axis_start = start.apply(humerus_long_axis());
  const Eigen::Vector3d long_axis_end = codman_end.apply(humerus_long_axis());
  const double axis_back_deg = rad_to_deg(
      std::atan2(long_axis_start.cross(long_axis_end).norm(), long_axis_start.dot(long_axis_end)));

  // The same end pose directly, by the essay's derivation: from the start
  // to the end pose the sequence commanded.
  const Eigen::Matrix3d m0 = start.matrix();
  const Eigen::Matrix3d m1 = last.target.matrix();
  auto solved = solve_frames({m0.col(0), m0.col(1), m0.col(2)}, {m1.col(0), m1.col(1), m1.col(2)},
                             {.axis = FrameAxis::F2});
  if (!solved) {
    return fail(options, 1, solved.error().message, solved.error().code);
  }
  hold((*planned)[codman_end_index].move.wait_before_s);
  auto home = run((*planned)[codman_end_index]);
  if (!home) {
    return fail(options, 1, "going back to the start: " + home.error().message, home.error().code);
  }
  auto direct = run((*planned)[codman_end_index + 1]);
  if (!direct) {
    return fail(options, 1, direct.error().message, direct.error().code);
  }
  const double agree_deg = rad_to_deg(direct->reached.angular_distance_rad(codman_end));
  const drivers::LoopStats st = s.loop_stats();
  const double wall_s = s.wall_s() + plan_wall_s;
  const double speedup = wall_s > 0.0 ? s.time_s() / wall_s : 0.0;

  if (options.json) {
    print_json(event("paradox", {{"long_axis_from_start_deg", axis_back_deg},
                                 {"axial_rotation_deg", rad_to_deg(paradox.spin_angle_rad)},
                                 {"swing_deg", rad_to_deg(paradox.swing_angle_rad)}}));
    print_json(event("frame_solve",
                     {{"swing_deg", rad_to_deg(solved->swing_spin.swing_angle_rad)},
                      {"spin_deg", rad_to_deg(solved->swing_spin.spin_angle_rad)},
                      {"kind", std::string(to_string(classify(solved->swing_spin, 1e-3)))}}));
    json d = move_json("direct", "swing then spin to the end pose", *direct, start);
    d["from_codman_end_deg"] = agree_deg;
    print_json(d);
    json loop = loop_stats_json(st, s.paced());
    loop["rig_time_s"] = s.time_s();
    loop["wall_time_s"] = wall_s;
    loop["speedup"] = speedup;
    print_json(event("loop", loop));
    keep_serving(view->get(), hold);
    return 0;
  }
  std::printf(
      "\n  * at or near a singular pose (arm within 5 deg of hanging or overhead): the ISB\n"
      "    plane and axial angles are not separately defined there (only their sum or\n"
      "    difference is), which is why the essay's swing and spin are shown beside them.\n\n");
  std::printf(
      "Codman's paradox: the arm hangs at the side again (its long axis is %.2f deg from\n"
      "where it started), yet it has turned %.1f deg about its long axis (%s rotation),\n"
      "though no step spun it: three swings added up to a spin.\n\n",
      axis_back_deg, rad_to_deg(paradox.spin_angle_rad),
      paradox.spin_angle_rad < 0.0 ? "external" : "internal");
  std::printf("The same end pose, reached directly as the essay derives it:\n");
  std::printf(
      "  the frame solve from the start to the end pose: swing %.1f deg, then a spin of\n"
      "  %.1f deg about the long axis (%s)\n",
      rad_to_deg(solved->swing_spin.swing_angle_rad), rad_to_deg(solved->swing_spin.spin_angle_rad),
      std::string(to_string(classify(solved->swing_spin, 1e-3))).c_str());
  std::printf(
      "\n  #  move                            target (ISB, deg)      reached (ISB, deg)    "
      "error   from the start    time\n");
  print_row("", "back to the start (joint)", *home, start);
  print_row("", "swing then spin to the end", *direct, start);
  std::printf("\n  the direct move ends %.3f deg from Codman's end pose: %s.\n\n", agree_deg,
              accuracy_text(*rig, s).c_str());
  std::printf(
      "Loop: %llu ticks at %.0f Hz, %llu overruns;\n      %s;\n      %.1f s of rig time in %.3f "
      "s (%.0fx real time)\n",
      static_cast<unsigned long long>(st.ticks), options.rate_hz,
      static_cast<unsigned long long>(st.overruns), loop_stats_text(st, s.paced()).c_str(),
      s.time_s(), wall_s, speedup);
  if (*view != nullptr) {
    std::printf("\nThe browser view stays at %s; Ctrl-C quits.\n", (*view)->url().c_str());
    std::fflush(stdout);
  }
  keep_serving(view->get(), hold);
  return 0;
}

}  // namespace swingspin::app
