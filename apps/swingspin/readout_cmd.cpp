#include "readout_cmd.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstring>
#include <deque>
#include <string_view>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "report.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/drivers/bno055.hpp"
#include "swingspin/drivers/rt_loop.hpp"
#include "swingspin/readout_io/calibration_file.hpp"
#include "swingspin/rigfile/rigfile.hpp"

namespace swingspin::app {
namespace {

volatile std::sig_atomic_t g_stop = 0;  // NOLINT: set by the signal handler

extern "C" void on_readout_stop(int /*signal*/) {
  g_stop = 1;
}

using nlohmann::json;

/// Degrees for a person: rounded to `decimals`, and never "-0.0".
double shown(double rad, int decimals = 1) {
  const double scale = std::pow(10.0, decimals);
  const double d = std::round(rad_to_deg(rad) * scale) / scale;
  return d == 0.0 ? 0.0 : d;
}

json wxyz_json(const Rotation& q) {
  const std::array<double, 4> c = q.canonical().wxyz();
  return json::array({c[0], c[1], c[2], c[3]});
}

json vec_json(const Eigen::Vector3d& v) {
  return json::array({v.x(), v.y(), v.z()});
}

json optional_vec_json(const std::optional<Eigen::Vector3d>& v) {
  return v ? vec_json(*v) : json(nullptr);
}

std::string vec_text(const Eigen::Vector3d& v) {
  auto c = [](double x) { return std::abs(x) < 0.005 ? 0.0 : x; };
  return format("[%5.2f %5.2f %5.2f]", c(v.x()), c(v.y()), c(v.z()));
}

/// ESC [ K: clear to the end of the line (ECMA-48 EL); ESC [ H: cursor
/// home (CUP); ESC [ J: clear to the end of the screen (ED).
constexpr std::string_view kClearLine = "\x1b[K";
constexpr std::string_view kHome = "\x1b[H";
constexpr std::string_view kClearRest = "\x1b[J";
constexpr std::string_view kHideCursor = "\x1b[?25l";
constexpr std::string_view kShowCursor = "\x1b[?25h";
constexpr std::string_view kClearScreen = "\x1b[2J";

std::string singular_text(const HumerothoracicAngles& a) {
  switch (a.singularity) {
    case IsbSingularity::arm_at_side:
      return format(
          "arm at the side (singular): only plane + axial = %.1f deg is defined; the plane is "
          "held at %.1f",
          shown(a.defined_rad), shown(a.plane_rad));
    case IsbSingularity::arm_overhead:
      return format(
          "arm overhead (singular): only axial - plane = %.1f deg is defined; the plane is held "
          "at %.1f",
          shown(a.defined_rad), shown(a.plane_rad));
    case IsbSingularity::none:
      break;
  }
  return {};
}

std::string sample_state(const FrameView& v) {
  const SourceStatus& st = v.status;
  if (st.fault != DeviceFault::none && st.fault != DeviceFault::timeout) {
    return "FAULT " + std::string(to_string(st.fault)) +
           (st.fault_message.empty() ? "" : ": " + st.fault_message);
  }
  if (st.stale) {
    return "STALE: no fresh sample";
  }
  if (st.finished) {
    return "end of recording";
  }
  return v.sample ? "live" : "waiting for the first sample";
}

std::string cal_status_text(const FrameView& v) {
  std::string s = v.status.sensor_calibration
                      ? format("sensor cal %u/3", *v.status.sensor_calibration)
                      : std::string("sensor cal --");
  if (!v.status.calibration_detail.empty()) {
    s += " (" + v.status.calibration_detail + ")";
  }
  return s;
}

}  // namespace

// --- pieces -----------------------------------------------------------------------------

SensorMounting nominal_mounting(const RigDescription& rig, const Eigen::Vector3d& up_world,
                                bool thorax_sensor) {
  SensorMounting m;
  m.q_humerus_imu = rig.q_humerus_imu;
  m.q_world_thorax = nominal_world_thorax(up_world);
  if (thorax_sensor) {
    m.q_thorax_thorax_imu = Rotation::identity();
  }
  return m;
}

readout_io::RecordedAngles displayed_angles(const AnatomicalReadout& r) {
  return {r.isb.plane_rad, r.isb.elevation_rad, r.isb.axial_rad, r.swing_spin.swing_rad,
          r.swing_spin.spin_rad};
}

json sample_json(const SourceSample& s, const AnatomicalReadout& r, const SourceStatus& status,
                 SourceKind kind) {
  json j;
  j["t_s"] = s.t_s;
  j["source"] = std::string(to_string(kind));
  j["calibrated"] = r.calibrated;
  j["sensor_calibration"] = s.sensor_calibration ? json(*s.sensor_calibration) : json(nullptr);
  j["stale"] = s.stale || status.stale;
  j["age_s"] = std::max(0.0, status.now_s - s.t_s);
  j["q_world_imu"] = wxyz_json(s.q_world_imu);
  if (s.q_world_thorax_imu) {
    j["q_world_thorax_imu"] = wxyz_json(*s.q_world_thorax_imu);
  }
  j["q_thorax_humerus"] = wxyz_json(r.q_thorax_humerus);
  j["isb"] = {{"plane_deg", rad_to_deg(r.isb.plane_rad)},
              {"elevation_deg", rad_to_deg(r.isb.elevation_rad)},
              {"axial_deg", rad_to_deg(r.isb.axial_rad)},
              {"singularity", std::string(to_string(r.isb.singularity))},
              {"defined_deg", rad_to_deg(r.isb.defined_rad)}};
  j["swing_spin"] = {{"swing_deg", rad_to_deg(r.swing_spin.swing_rad)},
                     {"swing_axis", optional_vec_json(r.swing_spin.swing_axis_thorax)},
                     {"spin_deg", rad_to_deg(r.swing_spin.spin_rad)},
                     {"spin_defined", r.swing_spin.spin_defined}};
  j["globe"] = {
      {"plane_deg", r.globe.plane_defined ? json(rad_to_deg(r.globe.plane_rad)) : json(nullptr)},
      {"elevation_deg", rad_to_deg(r.globe.elevation_rad)}};
  j["helical"] = {{"angle_deg", rad_to_deg(r.helical.angle_rad)},
                  {"axis", optional_vec_json(r.helical.axis_thorax)}};
  j["axes"] = {{"X", vec_json(r.axes_thorax.col(0))},
               {"Y", vec_json(r.axes_thorax.col(1))},
               {"Z", vec_json(r.axes_thorax.col(2))}};
  j["thorax_source"] = std::string(to_string(r.thorax_source));
  if (s.raw) {
    j["raw"] = {{"accel_mps2", vec_json(s.raw->accel_mps2)},
                {"gyro_rad_s", vec_json(s.raw->gyro_rad_s)},
                {"mag_uT", optional_vec_json(s.raw->mag_uT)}};
  }
  if (s.truth_q_thorax_humerus) {
    // The true pose's ISB angles with the readout's plane as the hint, so
    // the two split a singular pose alike.
    const HumerothoracicAngles t = humerothoracic_angles(
        *s.truth_q_thorax_humerus, kDefaultSingularToleranceRad, r.isb.plane_rad);
    j["truth"] = {{"q_thorax_humerus", wxyz_json(*s.truth_q_thorax_humerus)},
                  {"isb",
                   {{"plane_deg", rad_to_deg(t.plane_rad)},
                    {"elevation_deg", rad_to_deg(t.elevation_rad)},
                    {"axial_deg", rad_to_deg(t.axial_rad)}}},
                  {"error_deg",
                   rad_to_deg(r.q_thorax_humerus.angular_distance_rad(*s.truth_q_thorax_humerus))}};
  }
  if (s.recorded_angles) {
    const readout_io::RecordedAngles& a = *s.recorded_angles;
    j["recorded"] = {{"plane_deg", rad_to_deg(a.plane_rad)},
                     {"elevation_deg", rad_to_deg(a.elevation_rad)},
                     {"axial_deg", rad_to_deg(a.axial_rad)},
                     {"swing_deg", rad_to_deg(a.swing_rad)},
                     {"spin_deg", rad_to_deg(a.spin_rad)}};
  }
  return j;
}

std::string render_frame(const FrameView& v) {
  std::vector<std::string> lines;
  lines.push_back("swingspin " + v.command + " | " + v.source);
  lines.push_back(format("calibration   %s", v.calibration.c_str()));
  lines.push_back("              " + cal_status_text(v));
  {
    std::string s = v.sample ? format("samples       t %9.3f s", v.sample->t_s)
                             : std::string("samples       t       --");
    s += v.rate_hz ? format("   %6.1f Hz", *v.rate_hz) : std::string("       -- Hz");
    s += format(" (nominal %.0f)", v.nominal_rate_hz);
    s += v.status.age_s ? format("   age %6.3f s", *v.status.age_s) : std::string("   age    --");
    s += "   " + sample_state(v);
    lines.push_back(s);
  }
  if (v.readout) {
    const AnatomicalReadout& r = *v.readout;
    const bool singular = r.isb.singularity != IsbSingularity::none;
    const char* mark = singular ? "*" : " ";
    lines.push_back(format("ISB (deg)     plane %7.1f%s  elevation %7.1f   axial %7.1f%s",
                           shown(r.isb.plane_rad), mark, shown(r.isb.elevation_rad),
                           shown(r.isb.axial_rad), mark));
    lines.emplace_back(
        "              plane 0 = abduction, 90 = forward flexion; elevation + raised; axial + "
        "internal");
    lines.push_back("              " + singular_text(r.isb));
    std::string sw = format("swing/spin    swing %6.1f deg", shown(r.swing_spin.swing_rad));
    sw += r.swing_spin.swing_axis_thorax ? " about " + vec_text(*r.swing_spin.swing_axis_thorax)
                                         : std::string(" (none)                 ");
    sw += r.swing_spin.spin_defined ? format("   spin %6.1f deg", shown(r.swing_spin.spin_rad))
                                    : std::string("   spin undefined (a half-turn swing)");
    sw += "   from the reference pose";
    lines.push_back(sw);
    lines.push_back(
        (r.globe.plane_defined ? format("globe         plane %7.1f", shown(r.globe.plane_rad))
                               : std::string("globe         plane      -- (at the pole)")) +
        format("   elevation %7.1f   (direction of the arm)", shown(r.globe.elevation_rad)));
    lines.push_back(format("helical axis  %6.1f deg", shown(r.helical.angle_rad)) +
                    (r.helical.axis_thorax ? " about " + vec_text(*r.helical.axis_thorax)
                                           : std::string(" (no rotation)")) +
                    "   from the reference pose");
    const std::array<double, 4> q = r.q_thorax_humerus.canonical().wxyz();
    lines.push_back(
        format("quaternion    w %8.5f  x %8.5f  y %8.5f  z %8.5f   q_thorax_humerus, w first", q[0],
               q[1], q[2], q[3]));
    lines.push_back("axes          X " + vec_text(r.axes_thorax.col(0)) + "  Y " +
                    vec_text(r.axes_thorax.col(1)) + "  Z " + vec_text(r.axes_thorax.col(2)) +
                    "   humerus in thorax");
    if (v.sample && v.sample->truth_q_thorax_humerus) {
      const Rotation& truth = *v.sample->truth_q_thorax_humerus;
      const HumerothoracicAngles t =
          humerothoracic_angles(truth, kDefaultSingularToleranceRad, r.isb.plane_rad);
      lines.push_back(
          format("rig pose      plane %7.1f   elevation %7.1f   axial %7.1f   readout error "
                 "%.2f deg (simulated ground truth)",
                 shown(t.plane_rad), shown(t.elevation_rad), shown(t.axial_rad),
                 rad_to_deg(r.q_thorax_humerus.angular_distance_rad(truth))));
    } else if (v.sample && v.sample->recorded_angles) {
      const readout_io::RecordedAngles& a = *v.sample->recorded_angles;
      lines.push_back(
          format("recorded      plane %7.1f   elevation %7.1f   axial %7.1f   swing %6.1f   spin "
                 "%6.1f",
                 shown(a.plane_rad), shown(a.elevation_rad), shown(a.axial_rad), shown(a.swing_rad),
                 shown(a.spin_rad)));
    } else {
      lines.emplace_back();
    }
  } else {
    for (int i = 0; i < 9; ++i) {
      lines.emplace_back(i == 0 ? "              (no sample yet)" : "");
    }
  }
  lines.push_back(v.recording.empty() ? std::string() : "recording     " + v.recording);
  if (!v.web_url.empty()) {
    lines.push_back("browser view  " + v.web_url);
  }
  lines.push_back((v.display_hz ? format("display %.0f Hz", *v.display_hz) : std::string()) +
                  "   Ctrl-C quits");
  std::string out(kHome);
  for (const std::string& l : lines) {
    out += l;
    out += kClearLine;
    out += '\n';
  }
  out += kClearRest;
  return out;
}

std::string render_line(const FrameView& v) {
  std::string s = v.sample ? format("t %9.3f s", v.sample->t_s) : std::string("t        -- s");
  if (v.readout) {
    const AnatomicalReadout& r = *v.readout;
    s += format("  ISB plane %6.1f elev %6.1f axial %6.1f", shown(r.isb.plane_rad),
                shown(r.isb.elevation_rad), shown(r.isb.axial_rad));
    if (r.isb.singularity != IsbSingularity::none) {
      s += r.isb.singularity == IsbSingularity::arm_at_side ? " (arm at side: plane+axial "
                                                            : " (overhead: axial-plane ";
      s += format("%.1f)", shown(r.isb.defined_rad));
    }
    s += format("  swing %6.1f", shown(r.swing_spin.swing_rad));
    s += r.swing_spin.spin_defined ? format(" spin %6.1f", shown(r.swing_spin.spin_rad))
                                   : std::string(" spin undefined");
  }
  s += v.rate_hz ? format("  %.1f Hz", *v.rate_hz) : std::string("  -- Hz");
  if (v.status.age_s) {
    s += format("  age %.3f s", *v.status.age_s);
  }
  if (v.status.sensor_calibration) {
    s += format("  sensor cal %u", *v.status.sensor_calibration);
  }
  s += v.calibrated ? "  calibrated" : "  UNCALIBRATED";
  if (v.status.stale) {
    s += "  STALE";
  }
  if (v.status.fault != DeviceFault::none && v.status.fault != DeviceFault::timeout) {
    s += "  FAULT " + std::string(to_string(v.status.fault));
  }
  if (v.readout && v.sample && v.sample->truth_q_thorax_humerus) {
    s += format("  error vs rig %.2f deg",
                rad_to_deg(v.readout->q_thorax_humerus.angular_distance_rad(
                    *v.sample->truth_q_thorax_humerus)));
  }
  s += '\n';
  return s;
}

// --- the loop ---------------------------------------------------------------------------

void install_readout_signals() {
  g_stop = 0;
  struct sigaction action {};
  action.sa_handler = on_readout_stop;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  struct sigaction ignore {};
  ignore.sa_handler = SIG_IGN;  // NOLINT(cppcoreguidelines-pro-type-cstyle-cast)
  sigemptyset(&ignore.sa_mask);
  sigaction(SIGPIPE, &ignore, nullptr);
}

bool readout_stop_requested() noexcept {
  return g_stop != 0;
}

namespace {

/// Writes all of `text` to the file descriptor (one write() normally; more
/// only if the terminal takes it in parts). False on an error (EPIPE, ...).
bool write_all(int fd, std::string_view text) {
  while (!text.empty()) {
    const ssize_t n = ::write(fd, text.data(), text.size());
    if (n < 0) {
      if (errno == EINTR) {
        continue;
      }
      return false;
    }
    text.remove_prefix(static_cast<std::size_t>(n));
  }
  return true;
}

/// Hides the cursor while a frame display runs; shows it again however the
/// loop ends.
class TerminalGuard {
 public:
  TerminalGuard(std::FILE* out, bool active) : out_(out), active_(active) {
    if (active_) {
      std::fflush(out_);
      std::string s(kHideCursor);
      s += kClearScreen;
      (void)write_all(fileno(out_), s);
    }
  }
  TerminalGuard(const TerminalGuard&) = delete;
  TerminalGuard& operator=(const TerminalGuard&) = delete;
  TerminalGuard(TerminalGuard&&) = delete;
  TerminalGuard& operator=(TerminalGuard&&) = delete;
  ~TerminalGuard() {
    if (active_) {
      (void)write_all(fileno(out_), kShowCursor);
    }
  }

 private:
  std::FILE* out_;
  bool active_;
};

/// Events (samples, frames) per second over the last second of a clock:
/// it falls to 0 when they stop coming.
class RateMeter {
 public:
  void add(double t_s) {
    if (!first_s_) {
      first_s_ = t_s;
    }
    times_.push_back(t_s);
  }
  [[nodiscard]] std::optional<double> rate_hz(double now_s) {
    while (!times_.empty() && times_.front() <= now_s - 1.0) {
      times_.pop_front();
    }
    if (!first_s_) {
      return std::nullopt;
    }
    if (now_s - *first_s_ >= 1.0) {
      return static_cast<double>(times_.size());  // per the last second
    }
    if (times_.size() < 2 || times_.back() <= times_.front()) {
      return std::nullopt;  // too early to tell
    }
    return static_cast<double>(times_.size() - 1) / (times_.back() - times_.front());
  }

 private:
  std::optional<double> first_s_;
  std::deque<double> times_;
};

}  // namespace

Result<LoopResult> run_display_loop(SampleSource& source, ReadoutPipeline& pipeline,
                                    const LoopConfig& config, std::FILE* out) {
  LoopResult result;
  drivers::SystemClock wall;
  const double wall0 = wall.now_s();
  const int fd = fileno(out);
  const double frame_period = 1.0 / std::clamp(config.rate_hz, 1.0, 1000.0);
  const double poll_period =
      std::clamp(0.25 / std::max(source.nominal_rate_hz(), 1.0), 0.001, 0.005);
  TerminalGuard guard(out, config.tty && !config.json);

  FrameView view;
  view.command = config.command;
  view.source = source.description();
  view.calibration = config.calibration_text;
  view.calibrated = pipeline.calibrated();
  view.nominal_rate_hz = source.nominal_rate_hz();
  view.web_url = config.web_url;
  RateMeter sample_rate;
  RateMeter frame_rate;
  double truth_sum_sq = 0.0;
  std::optional<double> first_t;
  const double start_s = source.status().now_s;
  std::optional<double> next_line_s;
  double next_frame = wall0;
  std::vector<SourceSample> batch;
  bool write_failed = false;

  auto emit = [&](std::string_view text) {
    if (!write_failed && !write_all(fd, text)) {
      write_failed = true;
    }
  };
  auto draw = [&]() {
    view.display_hz = frame_rate.rate_hz(wall.now_s());
    view.rate_hz = sample_rate.rate_hz(view.status.now_s);
    view.samples = result.samples;
    if (config.recorder != nullptr) {
      view.recording = format("%s: %llu rows", config.recorder->path().c_str(),
                              static_cast<unsigned long long>(config.recorder->rows_written()));
    }
    emit(render_frame(view));
    ++result.frames;
    frame_rate.add(wall.now_s());
  };

  for (;;) {
    if (g_stop != 0) {
      result.interrupted = true;
      break;
    }
    batch.clear();
    if (Status st = source.poll(batch); !st) {
      return st.error();
    }
    const SourceStatus status = source.status();
    for (const SourceSample& s : batch) {
      if (config.duration_s > 0.0 && s.t_s > start_s + config.duration_s) {
        break;  // past the end: a fast source delivers in chunks
      }
      const AnatomicalReadout r = pipeline.update({s.t_s, s.q_world_imu, s.q_world_thorax_imu});
      ++result.samples;
      sample_rate.add(s.t_s);
      if (!first_t) {
        first_t = s.t_s;
      }
      result.source_s = s.t_s - *first_t;
      if (s.truth_q_thorax_humerus) {
        const double e = r.q_thorax_humerus.angular_distance_rad(*s.truth_q_thorax_humerus);
        ++result.truth_samples;
        truth_sum_sq += e * e;
        result.truth_max_rad = std::max(result.truth_max_rad, e);
      }
      if (s.recorded_angles) {
        const readout_io::RecordedAngles& a = *s.recorded_angles;
        const readout_io::RecordedAngles b = displayed_angles(r);
        const double d = std::max(
            {std::abs(a.plane_rad - b.plane_rad), std::abs(a.elevation_rad - b.elevation_rad),
             std::abs(a.axial_rad - b.axial_rad), std::abs(a.swing_rad - b.swing_rad),
             std::abs(a.spin_rad - b.spin_rad)});
        result.recorded_max_diff_rad = std::max(result.recorded_max_diff_rad.value_or(0.0), d);
      }
      if (config.json) {
        std::string line = sample_json(s, r, status, source.kind()).dump();
        line += '\n';
        emit(line);
      }
      if (config.recorder != nullptr) {
        readout_io::RecordingRow row;
        row.t_s = s.t_s;
        row.q_world_imu = s.q_world_imu;
        row.q_world_thorax_imu = s.q_world_thorax_imu;
        row.raw = s.raw;
        row.angles = displayed_angles(r);
        if (Status w = config.recorder->write(row); !w) {
          return w.error();
        }
      }
      if (config.on_sample) {
        config.on_sample(s, r, status);
      }
      view.sample = s;
      view.readout = r;
    }
    view.status = status;
    if (config.on_status) {
      config.on_status(status);
    }
    if (write_failed) {
      result.interrupted = true;  // the reader went away (a closed pipe)
      break;
    }

    const double now_wall = wall.now_s();
    const bool finished = status.finished;
    const bool out_of_time = config.duration_s > 0.0 && status.now_s - start_s >= config.duration_s;
    if (config.tty && !config.json && (now_wall >= next_frame || finished || out_of_time)) {
      draw();
      next_frame += frame_period;
      if (next_frame < now_wall) {
        next_frame = now_wall + frame_period;  // frames missed are not made up
      }
    }
    // Text lines go by the source's clock, so a sensor that has gone stale
    // (no samples) still gets its line saying so.
    if (!config.tty && !config.json) {
      if (!next_line_s) {
        next_line_s = status.now_s;
      }
      if (status.now_s >= *next_line_s || finished || out_of_time) {
        view.rate_hz = sample_rate.rate_hz(status.now_s);
        emit(render_line(view));
        *next_line_s += 1.0;
        if (*next_line_s <= status.now_s) {
          *next_line_s = status.now_s + 1.0;
        }
      }
    }
    if (finished || out_of_time) {
      break;
    }
    if (source.paced()) {
      double until = wall.now_s() + poll_period;
      if (config.tty && !config.json) {
        until = std::min(until, next_frame);
      }
      wall.sleep_until(until);
    }
  }
  result.wall_s = wall.now_s() - wall0;
  if (result.truth_samples > 0) {
    result.truth_rms_rad = std::sqrt(truth_sum_sq / static_cast<double>(result.truth_samples));
  }
  return result;
}

// --- the commands -----------------------------------------------------------------------

void add_source_options(CLI::App* sub, SourceOptions& o, bool calibrating) {
  sub->add_flag("--hardware", o.hardware,
                "Read the sensor the rig file's [devices.sensor] names: its driver (bno055, hid, "
                "bridge), port, baud, and for a BNO055 its mode, placement and calibration_file; "
                "the options below override them (the command line wins)");
  sub->add_option("--port", o.port,
                  "Read a BNO055 on this serial port: a path, a `swingspin sim` link such as "
                  "/tmp/swingspin-sim-PID/bno055, or usb:VID:PID[:SERIAL]; its baud, mode, "
                  "placement and calibration profile still come from the rig file's "
                  "[devices.sensor] (driver bno055) where not given here");
  sub->add_option("--bridge", o.bridge_port,
                  "Read the firmware bridge's MPU-6050 on this serial port (an Arduino running "
                  "firmware_bridge, or `swingspin sim --firmware`), fused by swingspin's AHRS");
  CLI::Option* hid =
      sub->add_option("--hid", o.hid_arg,
                      "Read a HID orientation sensor: /dev/hidrawN, or without a path the first "
                      "one found")
          ->expected(0, 1);
  sub->add_option("--world-up", o.world_up,
                  "The axis of the sensor's world that points up: y, z or auto (y for the "
                  "simulated rig and the bridge; z for a BNO055, real or `swingspin sim`'s, and "
                  "a HID sensor)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "y", "z"}));
  sub->add_option("--baud", o.baud,
                  "Serial baud rate of the BNO055 or the bridge (default: the rig file's "
                  "[devices.sensor] baud, else 115200)")
      ->check(CLI::Range(1200, 4000000));
  sub->add_option("--bno055-mode", o.bno055_mode,
                  "BNO055 fusion: ndof (with the magnetometer) or imu (without); default: the "
                  "rig file's [devices.sensor] mode, else ndof")
      ->check(CLI::IsMember({"ndof", "imu"}));
  sub->add_option("--bno055-placement", o.bno055_placement,
                  "BNO055 axis remap written at setup: P0..P7 (datasheet 3.4) or the chip axes "
                  "that become X,Y,Z, e.g. x,-z,y; default: the rig file's placement, else the "
                  "chip's own (P1). Samples are turned back into the chip's own axes, so the "
                  "rig's [sensor] mounting stays that of the chip")
      ->check([](const std::string& text) -> std::string {
        auto remap = drivers::bno055::parse_axis_remap(text);
        return remap ? std::string() : remap.error().message;
      });
  sub->add_option("--bno055-profile", o.bno055_profile,
                  "BNO055 calibration profile to restore at setup (saved by "
                  "--save-bno055-profile); default: the rig file's calibration_file (relative "
                  "to the rig file's folder), else none");
  CLI::Option* save =
      sub->add_option("--save-bno055-profile", o.save_profile_arg,
                      "At the end, save the BNO055's calibration profile to this file (without "
                      "one: the rig file's calibration_file); only once the chip reports itself "
                      "fully calibrated (sys 3), else nothing is written and the exit status "
                      "is 1")
          ->expected(0, 1);

  std::vector<CLI::Option*> sim;
  if (!calibrating) {
    sim.push_back(sub->add_option("--motion", o.sim.motion,
                                  "Simulated rig: the scripted motion, repeated: codman, "
                                  "circumduction, flexion, still, or a sequence file")
                      ->capture_default_str());
  }
  sim.push_back(sub->add_flag("--two-sensors", o.sim.two_sensors,
                              "Simulated rig: a second sensor on the sternum (the readout uses "
                              "the relative orientation)"));
  sim.push_back(sub->add_flag("--raw", o.sim.raw,
                              "Simulated rig: raw accelerometer/gyroscope/magnetometer sensors "
                              "fused by swingspin's AHRS instead of a fused sensor"));
  sim.push_back(sub->add_flag("--typical-errors", o.sim.typical_errors,
                              "Simulated rig: the sensors with typical noise, bias, drift, "
                              "latency and a 3 deg mounting error"));
  sim.push_back(sub->add_option("--mount-error-deg", o.sim.mount_error_deg,
                                "Simulated rig: strap the humerus sensor this far off its "
                                "nominal mounting (about --mount-error-axis)")
                    ->check(CLI::Range(-180.0, 180.0)));
  sim.push_back(sub->add_option("--mount-error-axis", o.mount_error_axis_arg,
                                "Simulated rig: the axis of the mounting error, X Y Z in sensor "
                                "axes (default 1 2 1)")
                    ->expected(3));
  sim.push_back(sub->add_option("--pace", o.sim.pace,
                                "Simulated rig: rig seconds per wall-clock second (0: as fast as "
                                "it goes)")
                    ->capture_default_str()
                    ->check(CLI::Range(0.0, 1000.0)));
  sim.push_back(sub->add_option("--motion-speed-deg-s", o.sim.motion_speed_deg_s,
                                "Simulated rig: the joints' speed for the motion (at most the "
                                "rig's limit)")
                    ->capture_default_str()
                    ->check(CLI::Range(1.0, 1000.0)));
  sim.push_back(sub->add_option("--seed", o.sim.seed, "Simulated rig: seed of the sensor noise")
                    ->capture_default_str());
  sub->parse_complete_callback([&o, hid, save, sim]() {
    if (hid->count() > 0) {
      o.hid = o.hid_arg;
    }
    if (save->count() > 0) {
      o.save_bno055_profile = o.save_profile_arg;
    }
    o.sim_options_given = std::any_of(sim.begin(), sim.end(),
                                      [](const CLI::Option* opt) { return opt->count() > 0; });
    if (o.mount_error_axis_arg.size() == 3) {
      o.sim.mount_error_axis = Eigen::Vector3d(o.mount_error_axis_arg[0], o.mount_error_axis_arg[1],
                                               o.mount_error_axis_arg[2]);
    }
  });
}

CLI::App* add_readout_command(CLI::App& app, ReadoutOptions& o) {
  CLI::App* sub = app.add_subcommand(
      "readout",
      "Live anatomical angles of a sensor on the upper arm: ISB plane/elevation/axial, swing and "
      "spin, the globe, the quaternion, in the terminal (or --json, --record). Default: the "
      "simulated rig moving through Codman's paradox.");
  sub->add_option("--rig", o.rig_path,
                  "Rig file (TOML): the sensor's nominal mounting, the simulated rig, and with "
                  "--hardware or --port the sensor's [devices.sensor]; default: the gimbal");
  add_source_options(sub, o.source, false);
  sub->add_option("--calibration", o.calibration_path,
                  "Calibration file from `swingspin calibrate` (without one the readout is "
                  "uncalibrated: the rig's nominal mounting)");
  sub->add_flag("--json", o.json, "One JSON object per sample, flushed (docs/READOUT.md)");
  sub->add_option("--record", o.record_path,
                  "Write every sample to this CSV file (header with units and the calibration; "
                  "flushed per row)");
  sub->add_option("--rate-hz", o.rate_hz, "Terminal refresh rate")
      ->capture_default_str()
      ->check(CLI::Range(20.0, 100.0));
  sub->add_option("--duration", o.duration_s,
                  "Stop after this many seconds of sensor time (0: at Ctrl-C)")
      ->check(CLI::Range(0.0, 1e7));
  add_web_options(sub, o.web);
  sub->footer(
      "Angles in degrees, ISB (Wu et al. 2005), right arm: plane of elevation 0 = abduction, 90 = "
      "forward flexion; elevation positive raised; axial rotation positive internal. "
      "Quaternions w first. A sensor: --hardware (the rig file's [devices.sensor]) or --port / "
      "--hid / --bridge; the command line wins over the rig file. See docs/READOUT.md.");
  return sub;
}

CLI::App* add_replay_command(CLI::App& app, ReplayOptions& o) {
  CLI::App* sub = app.add_subcommand(
      "replay", "Play a recording made with `swingspin readout --record` through the readout.");
  sub->add_option("FILE", o.path, "The recording (CSV)")->required();
  sub->add_option("--rig", o.rig_path,
                  "Rig file, for a recording without a mounting in its header (default: the "
                  "gimbal)");
  sub->add_flag("--json", o.json, "One JSON object per sample, flushed (docs/READOUT.md)");
  sub->add_option("--speed", o.speed, "Times the recorded pace (0: as fast as it goes)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1000.0));
  sub->add_option("--rate-hz", o.rate_hz, "Terminal refresh rate")
      ->capture_default_str()
      ->check(CLI::Range(20.0, 100.0));
  add_web_options(sub, o.web);
  return sub;
}

namespace {

int fail(const char* command, const std::string& message, int code) {
  std::fprintf(stderr, "swingspin %s: %s\n", command, message.c_str());
  return code;
}

void print_summary(const char* command, const LoopResult& r, std::FILE* to,
                   const readout_io::RecordingWriter* recorder) {
  std::fprintf(to, "swingspin %s: %llu samples over %.2f s of sensor time", command,
               static_cast<unsigned long long>(r.samples), r.source_s);
  if (r.samples > 1 && r.source_s > 0.0) {
    std::fprintf(to, " (%.1f Hz)", static_cast<double>(r.samples - 1) / r.source_s);
  }
  if (r.frames > 0 && r.wall_s > 0.0) {
    std::fprintf(to, "; display %.1f Hz (%llu frames in %.2f s)",
                 static_cast<double>(r.frames) / r.wall_s,
                 static_cast<unsigned long long>(r.frames), r.wall_s);
  }
  std::fprintf(to, "%s\n", r.interrupted ? "; stopped" : "");
  if (r.truth_samples > 0) {
    std::fprintf(to, "  readout vs the simulated rig's pose: rms %.3f deg, max %.3f deg\n",
                 rad_to_deg(r.truth_rms_rad), rad_to_deg(r.truth_max_rad));
  }
  if (r.recorded_max_diff_rad) {
    std::fprintf(to, "  recomputed angles vs the recorded ones: max difference %.2g deg\n",
                 rad_to_deg(*r.recorded_max_diff_rad));
  }
  if (recorder != nullptr) {
    std::fprintf(to, "  recorded %llu rows to %s\n",
                 static_cast<unsigned long long>(recorder->rows_written()),
                 recorder->path().c_str());
  }
  std::fflush(to);
}

std::string vec_words(const Eigen::Vector3d& v) {
  return format("[%g, %g, %g]", v.x(), v.y(), v.z());
}

}  // namespace

namespace {

/// Feeds the loop's samples to the browser view (when there is one) and
/// says where it is: on stderr (stdout may be JSON lines) and in the frame.
void attach_web_view(LoopConfig& config, WebPublisher& publisher, const web::WebView* view,
                     const char* command) {
  if (view == nullptr) {
    return;
  }
  config.web_url = view->url();
  std::fprintf(stderr, "swingspin %s: the browser view is at %s\n", command,
               config.web_url.c_str());
  config.on_sample = [&publisher](const SourceSample& s, const AnatomicalReadout& r,
                                  const SourceStatus& status) {
    publisher.offer(s.t_s, r, s.stale || status.stale);
  };
  config.on_status = [&publisher](const SourceStatus& status) {
    publisher.idle(status.stale || status.fault != DeviceFault::none);
  };
}

}  // namespace

int run_readout(const ReadoutOptions& options) {
  constexpr const char* kCmd = "readout";
  if (std::string why = conflicting_source_options(options.source); !why.empty()) {
    return fail(kCmd, why, 2);
  }
  const std::string rig_path =
      options.rig_path.empty() ? rigfile::default_rig_path() : options.rig_path;
  auto rig = rigfile::load_rig_file(rig_path);
  if (!rig) {
    return fail(kCmd, rig.error().message, 1);
  }
  auto resolved = resolve_source_options(options.source, rig_path);
  if (!resolved) {
    return fail(kCmd, resolved.error().message, is_usage_error(resolved.error()) ? 2 : 1);
  }
  for (const std::string& w : resolved->warnings) {
    std::fprintf(stderr, "swingspin %s: warning: %s\n", kCmd, w.c_str());
  }
  const SourceOptions& source_options = resolved->options;
  // The calibration before the sensor: a bad file fails before a device opens.
  std::optional<readout_io::CalibrationFile> calibration;
  if (!options.calibration_path.empty()) {
    auto c = readout_io::load_calibration(options.calibration_path);
    if (!c) {
      return fail(kCmd, c.error().message, 1);
    }
    calibration = std::move(c).value();
  }
  // The browser view before the sensor and the recording: a port in use
  // fails before a device opens or a file is made.
  auto view = start_web_view(options.web);
  if (!view) {
    return fail(kCmd, view.error().message, 1);
  }
  auto source = open_source(*rig, source_options);
  if (!source) {
    return fail(kCmd, source.error().message, is_usage_error(source.error()) ? 2 : 1);
  }
  SampleSource& src = **source;

  ReadoutPipeline pipeline(nominal_mounting(*rig, src.up_world(), src.has_thorax_sensor()));
  std::string calibration_text;
  if (calibration) {
    const SegmentCalibration& c = calibration->calibration;
    pipeline.set_calibration(c);
    calibration_text = "calibrated from " + options.calibration_path + " (" +
                       (calibration->created_utc.empty() ? "" : calibration->created_utc + ", ") +
                       "heading: " + std::string(to_string(c.heading_source)) + ")";
    if (!c.up_world.normalized().isApprox(src.up_world(), 1e-6)) {
      std::fprintf(stderr,
                   "swingspin readout: warning: %s was made with the world's up along %s, but "
                   "this sensor's world has it along %s (see --world-up)\n",
                   options.calibration_path.c_str(), vec_words(c.up_world).c_str(),
                   vec_words(src.up_world()).c_str());
    }
    if (c.mounting.q_thorax_thorax_imu && !src.has_thorax_sensor()) {
      std::fprintf(stderr,
                   "swingspin readout: warning: %s is for two sensors, but this source has no "
                   "sternum sensor: the thorax is taken to stand as it stood at calibration\n",
                   options.calibration_path.c_str());
    }
  } else {
    calibration_text = "UNCALIBRATED: the nominal mounting of rig " + rig->name +
                       ", the world's vertical as the thorax's (run `swingspin calibrate`)";
  }

  std::optional<readout_io::RecordingWriter> recorder;
  if (!options.record_path.empty()) {
    readout_io::RecordingHeader header;
    header.created_utc = readout_io::utc_timestamp_now();
    header.source = src.description();
    header.calibration = calibration ? options.calibration_path : std::string();
    // The mounting in use, also uncalibrated (then with "calibration:
    // none"), so that a replay reproduces the readout exactly.
    header.mounting = pipeline.mounting();
    auto w = readout_io::RecordingWriter::create(options.record_path, header);
    if (!w) {
      return fail(kCmd, w.error().message, 1);
    }
    recorder = std::move(w).value();
  }

  WebPublisher publisher(view->get(), src.description());

  LoopConfig config;
  config.json = options.json;
  config.tty = isatty(STDOUT_FILENO) == 1 && !options.json;
  config.rate_hz = options.rate_hz;
  config.duration_s = options.duration_s;
  config.command = kCmd;
  config.calibration_text = calibration_text;
  config.recorder = recorder ? &*recorder : nullptr;
  attach_web_view(config, publisher, view->get(), kCmd);
  install_readout_signals();
  if (!config.tty && !config.json) {
    std::printf("swingspin readout | %s\n%s\n", src.description().c_str(),
                calibration_text.c_str());
    std::fflush(stdout);
  }
  auto result = run_display_loop(src, pipeline, config, stdout);
  publisher.flush();
  if (recorder) {
    if (Status st = recorder->close(); !st && result) {
      return fail(kCmd, st.error().message, 1);
    }
  }
  if (!result) {
    return fail(kCmd, result.error().message, 1);
  }
  print_summary(kCmd, *result, options.json ? stderr : stdout, recorder ? &*recorder : nullptr);
  if (source_options.save_bno055_profile) {
    const std::string& path = *source_options.save_bno055_profile;
    if (Status st = src.save_sensor_profile(path); !st) {
      return fail(kCmd, st.error().message, 1);
    }
    std::fprintf(options.json ? stderr : stdout,
                 "  BNO055 calibration profile saved to %s (restored at setup when the rig "
                 "file's [devices.sensor] calibration_file or --bno055-profile names it)\n",
                 path.c_str());
  }
  return 0;
}

int run_replay(const ReplayOptions& options) {
  constexpr const char* kCmd = "replay";
  auto recording = readout_io::read_recording(options.path);
  if (!recording) {
    return fail(kCmd, recording.error().message, 1);
  }
  for (const std::string& w : recording->warnings) {
    std::fprintf(stderr, "swingspin replay: warning: %s\n", w.c_str());
  }
  if (recording->rows.empty()) {
    return fail(kCmd, options.path + ": the recording has no samples", 1);
  }
  const readout_io::RecordingHeader header = recording->header;
  const bool thorax = recording->rows.front().q_world_thorax_imu.has_value();

  std::optional<ReadoutPipeline> pipeline;
  std::string calibration_text;
  if (header.mounting && !header.calibration.empty()) {
    pipeline.emplace(*header.mounting);
    pipeline->set_mounting(*header.mounting);
    calibration_text = "calibrated from " + header.calibration + " (as recorded)";
  } else if (header.mounting) {
    pipeline.emplace(*header.mounting);
    calibration_text = "UNCALIBRATED (as recorded): the nominal mounting the readout used";
  } else {
    const std::string rig_path =
        options.rig_path.empty() ? rigfile::default_rig_path() : options.rig_path;
    auto rig = rigfile::load_rig_file(rig_path);
    if (!rig) {
      return fail(kCmd, rig.error().message, 1);
    }
    pipeline.emplace(nominal_mounting(*rig, Eigen::Vector3d::UnitY(), thorax));
    calibration_text =
        "UNCALIBRATED: the recording names no mounting; the nominal mounting of "
        "rig " +
        rig->name + ", world Y up";
  }
  auto source = open_replay_source(std::move(recording).value(), options.speed, options.path);
  if (!source) {
    return fail(kCmd, source.error().message, 2);
  }
  auto view = start_web_view(options.web);
  if (!view) {
    return fail(kCmd, view.error().message, 1);
  }
  WebPublisher publisher(view->get(), (*source)->description());
  LoopConfig config;
  config.json = options.json;
  config.tty = isatty(STDOUT_FILENO) == 1 && !options.json;
  config.rate_hz = options.rate_hz;
  config.command = kCmd;
  config.calibration_text = calibration_text;
  attach_web_view(config, publisher, view->get(), kCmd);
  install_readout_signals();
  if (!config.tty && !config.json) {
    std::printf("swingspin replay | %s\n%s\n", (*source)->description().c_str(),
                calibration_text.c_str());
    std::fflush(stdout);
  }
  auto result = run_display_loop(**source, *pipeline, config, stdout);
  publisher.flush();
  if (!result) {
    return fail(kCmd, result.error().message, 1);
  }
  print_summary(kCmd, *result, options.json ? stderr : stdout, nullptr);
  return 0;
}

}  // namespace swingspin::app
