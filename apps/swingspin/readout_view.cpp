#include "readout_view.hpp"

#include <array>
#include <cmath>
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

}  // namespace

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

}  // namespace swingspin::app
