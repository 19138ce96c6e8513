#include "readout_view.hpp"

#include <sys/ioctl.h>

#include <array>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <string_view>
#include <vector>

#include "swingspin/core/angles.hpp"
#include "swingspin/rig/text.hpp"

namespace swingspin::app {

using rig::format;
using rig::SourceStatus;

namespace {

/// Degrees for a person: rounded to `decimals`, and never "-0.0".
double shown(double rad, int decimals = 1) {
  const double scale = std::pow(10.0, decimals);
  const double d = std::round(rad_to_deg(rad) * scale) / scale;
  return d == 0.0 ? 0.0 : d;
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

/// The frame for a wide terminal (115 columns and more).
std::vector<std::string> wide_lines(const FrameView& v) {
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
  return lines;
}

// The same for a narrow terminal (80 columns, a projector font): shorter
// labels and words, the long lines split; every line within 79 columns.
std::vector<std::string> narrow_lines(const FrameView& v) {
  std::vector<std::string> lines;
  lines.push_back("swingspin " + v.command + " | " + v.source);
  lines.push_back("cal       " + v.calibration);
  lines.push_back("          " + cal_status_text(v));
  {
    std::string s = v.sample ? format("samples   t %9.3f s", v.sample->t_s)
                             : std::string("samples   t       --");
    s += v.rate_hz ? format("  %6.1f Hz", *v.rate_hz) : std::string("      -- Hz");
    s += format(" (nominal %.0f)", v.nominal_rate_hz);
    s += v.status.age_s ? format("  age %6.3f s", *v.status.age_s) : std::string("  age    --");
    lines.push_back(s);
    lines.push_back("          " + sample_state(v));
  }
  if (v.readout) {
    const AnatomicalReadout& r = *v.readout;
    const bool singular = r.isb.singularity != IsbSingularity::none;
    const char* mark = singular ? "*" : " ";
    lines.push_back(format("ISB deg   plane %7.1f%s  elevation %7.1f   axial %7.1f%s",
                           shown(r.isb.plane_rad), mark, shown(r.isb.elevation_rad),
                           shown(r.isb.axial_rad), mark));
    lines.emplace_back(
        "          plane 0 abduction, 90 flexion; elevation + raised; axial + internal");
    switch (r.isb.singularity) {
      case IsbSingularity::arm_at_side:
        lines.push_back(format("          * at the side: only plane + axial = %.1f deg is defined",
                               shown(r.isb.defined_rad)));
        break;
      case IsbSingularity::arm_overhead:
        lines.push_back(format("          * overhead: only axial - plane = %.1f deg is defined",
                               shown(r.isb.defined_rad)));
        break;
      case IsbSingularity::none:
        lines.emplace_back();
        break;
    }
    lines.push_back(format("swing     %6.1f deg", shown(r.swing_spin.swing_rad)) +
                    (r.swing_spin.swing_axis_thorax
                         ? " about " + vec_text(*r.swing_spin.swing_axis_thorax)
                         : std::string(" (no axis)")) +
                    "  from the reference");
    lines.push_back(
        r.swing_spin.spin_defined
            ? format("spin      %6.1f deg about the long axis", shown(r.swing_spin.spin_rad))
            : std::string("spin      undefined (a half-turn swing)"));
    lines.push_back((r.globe.plane_defined
                         ? format("globe     plane %7.1f", shown(r.globe.plane_rad))
                         : std::string("globe     plane      -- (at the pole)")) +
                    format("   elevation %7.1f  (arm direction)", shown(r.globe.elevation_rad)));
    lines.push_back(format("helical   %6.1f deg", shown(r.helical.angle_rad)) +
                    (r.helical.axis_thorax ? " about " + vec_text(*r.helical.axis_thorax)
                                           : std::string(" (no rotation)")) +
                    "  from the reference");
    const std::array<double, 4> q = r.q_thorax_humerus.canonical().wxyz();
    lines.push_back(format("q         w %8.5f  x %8.5f  y %8.5f  z %8.5f  thorax_humerus", q[0],
                           q[1], q[2], q[3]));
    lines.push_back("axes      X " + vec_text(r.axes_thorax.col(0)) + " Y " +
                    vec_text(r.axes_thorax.col(1)) + " Z " + vec_text(r.axes_thorax.col(2)));
    if (v.sample && v.sample->truth_q_thorax_humerus) {
      const Rotation& truth = *v.sample->truth_q_thorax_humerus;
      const HumerothoracicAngles t =
          humerothoracic_angles(truth, kDefaultSingularToleranceRad, r.isb.plane_rad);
      lines.push_back(format("rig pose  plane %7.1f   elevation %7.1f   axial %7.1f",
                             shown(t.plane_rad), shown(t.elevation_rad), shown(t.axial_rad)));
      lines.push_back(format("          readout error %.2f deg (simulated ground truth)",
                             rad_to_deg(r.q_thorax_humerus.angular_distance_rad(truth))));
    } else if (v.sample && v.sample->recorded_angles) {
      const readout_io::RecordedAngles& a = *v.sample->recorded_angles;
      lines.push_back(format("recorded  plane %7.1f   elevation %7.1f   axial %7.1f",
                             shown(a.plane_rad), shown(a.elevation_rad), shown(a.axial_rad)));
      lines.push_back(
          format("          swing %6.1f   spin %6.1f", shown(a.swing_rad), shown(a.spin_rad)));
    } else {
      lines.emplace_back();
      lines.emplace_back();
    }
  } else {
    for (int i = 0; i < 11; ++i) {
      lines.emplace_back(i == 0 ? "          (no sample yet)" : "");
    }
  }
  lines.push_back(v.recording.empty() ? std::string() : "recording " + v.recording);
  if (!v.web_url.empty()) {
    lines.push_back("browser   " + v.web_url);
  }
  lines.push_back((v.display_hz ? format("display %.0f Hz", *v.display_hz) : std::string()) +
                  "   Ctrl-C quits");
  return lines;
}

/// The first `columns` columns of a line (a code point a column; the
/// frame's own text is ASCII, a source's name may not be).
std::string clipped(const std::string& line, std::size_t columns) {
  std::size_t seen = 0;
  for (std::size_t i = 0; i < line.size(); ++i) {
    if ((static_cast<unsigned char>(line[i]) & 0xC0U) != 0x80U) {
      if (seen == columns) {
        return line.substr(0, i);
      }
      ++seen;
    }
  }
  return line;
}

}  // namespace

std::string render_frame(const FrameView& v) {
  std::vector<std::string> lines =
      v.columns > 0 && v.columns < kWideColumns ? narrow_lines(v) : wide_lines(v);
  // Never a line into the last column (a terminal may wrap there) nor onto
  // the last row (its newline would scroll): the frame stays in place.
  if (v.rows > 1 && lines.size() > v.rows - 1) {
    const std::string last = lines.back();
    lines.resize(v.rows - 2);
    lines.push_back(last);
  }
  std::string out(kHome);
  for (const std::string& l : lines) {
    out += v.columns > 0 ? clipped(l, v.columns - 1) : l;
    out += kClearLine;
    out += '\n';
  }
  out += kClearRest;
  return out;
}

TerminalSize terminal_size(int fd) {
  winsize ws{};
  if (ioctl(fd, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 0 && ws.ws_row > 0) {
    return TerminalSize{ws.ws_col, ws.ws_row};
  }
  auto from_env = [](const char* name, std::size_t fallback) {
    const char* text = std::getenv(name);  // NOLINT(concurrency-mt-unsafe): read only
    std::size_t value = 0;
    if (text != nullptr) {
      const std::string_view t(text);
      const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
      if (ec == std::errc() && end == t.data() + t.size() && value > 0 && value < 10000) {
        return value;
      }
    }
    return fallback;
  };
  return TerminalSize{from_env("COLUMNS", 80), from_env("LINES", 24)};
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

}  // namespace swingspin::app
