#include "swingspin/readout_io/recording_export.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <utility>

#include "swingspin/core/angles.hpp"

namespace swingspin::readout_io {
namespace {

std::string shortest(double v) {
  std::array<char, 32> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return {buf.data(), r.ptr};
}

std::string fixed(double v, int decimals) {
  std::array<char, 64> buf{};
  const int n = std::snprintf(buf.data(), buf.size(), "%.*f", decimals, v);
  if (n < 0) {
    return "nan";
  }
  if (static_cast<std::size_t>(n) < buf.size()) {
    return {buf.data(), static_cast<std::size_t>(n)};
  }
  // A value too large for the buffer (a recording's time of 1e90 s): as
  // many characters as it takes, never a read past the buffer's end.
  std::string out(static_cast<std::size_t>(n) + 1, '\0');
  std::snprintf(out.data(), out.size(), "%.*f", decimals, v);
  out.resize(static_cast<std::size_t>(n));
  return out;
}

std::string quaternion_cell(const Rotation& q) {
  const auto v = q.wxyz();
  return shortest(v[0]) + "," + shortest(v[1]) + "," + shortest(v[2]) + "," + shortest(v[3]);
}

double mean_rate_hz(const Recording& r) {
  if (r.rows.size() < 2) {
    return 0.0;
  }
  const double span = r.rows.back().t_s - r.rows.front().t_s;
  return span > 0.0 ? static_cast<double>(r.rows.size() - 1) / span : 0.0;
}

// The length of the UTF-8 sequence at s[i] (1..4), or 0 when the bytes
// there are not one (a stray continuation byte, a cut sequence, an
// overlong or surrogate form is 0 too; XML text must be well-formed UTF-8).
std::size_t utf8_length(const std::string& s, std::size_t i) {
  const auto b0 = static_cast<unsigned char>(s[i]);
  std::size_t n = 0;
  unsigned min = 0;
  if (b0 < 0x80U) {
    return 1;
  }
  if ((b0 & 0xE0U) == 0xC0U) {
    n = 2;
    min = 0x80U;
  } else if ((b0 & 0xF0U) == 0xE0U) {
    n = 3;
    min = 0x800U;
  } else if ((b0 & 0xF8U) == 0xF0U) {
    n = 4;
    min = 0x10000U;
  } else {
    return 0;
  }
  if (i + n > s.size()) {
    return 0;
  }
  unsigned cp = b0 & (0x7FU >> n);
  for (std::size_t k = 1; k < n; ++k) {
    const auto b = static_cast<unsigned char>(s[i + k]);
    if ((b & 0xC0U) != 0x80U) {
      return 0;
    }
    cp = (cp << 6U) | (b & 0x3FU);
  }
  if (cp < min || cp > 0x10FFFFU || (cp >= 0xD800U && cp <= 0xDFFFU) || cp == 0xFFFEU ||
      cp == 0xFFFFU) {
    return 0;
  }
  return n;
}

// Text for an XML element or attribute: the five specials escaped, control
// characters and bytes that are not UTF-8 as '?'.
std::string xml_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size();) {
    const char c = s[i];
    const std::size_t n = utf8_length(s, i);
    if (n == 0) {
      out += '?';
      ++i;
      continue;
    }
    if (n > 1) {
      out.append(s, i, n);
      i += n;
      continue;
    }
    ++i;
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20U || c == 0x7F) {
          out += '?';
        } else {
          out += c;
        }
    }
  }
  return out;
}

// --- the plot ----------------------------------------------------------------

struct Range {
  double lo = 0.0;
  double hi = 1.0;
};

// Tick values covering [lo, hi]: steps of 1-2-5 times a power of ten, or
// for angles (degrees) of 15, 30, 45 or 90 once the span passes 20 deg, so
// that -90, 0, 90 and 180 are ticks whenever the data reach them.
std::vector<double> ticks_covering(double lo, double hi, bool degrees) {
  if (!(hi - lo > 1e-9)) {
    lo -= 1.0;
    hi += 1.0;
  }
  const double span = hi - lo;
  double step = 0.0;
  if (degrees && span > 20.0) {
    for (const double s : {15.0, 30.0, 45.0, 90.0}) {
      step = s;
      if (span / s <= 8.0) {
        break;
      }
    }
  } else {
    const double raw = span / 6.0;
    const double p = std::pow(10.0, std::floor(std::log10(raw)));
    for (const double m : {1.0, 2.0, 5.0, 10.0}) {
      step = m * p;
      if (span / step <= 8.0) {
        break;
      }
    }
  }
  const double first = std::floor(lo / step + 1e-9) * step;
  const double last = std::ceil(hi / step - 1e-9) * step;
  const double count = std::round((last - first) / step);
  std::vector<double> out;
  if (!(std::isfinite(count) && count >= 1.0 && count <= 20.0 && first < last)) {
    // Spans beyond a double's resolution at their magnitude (times of 1e17
    // s): the ends alone.
    return {lo, hi};
  }
  for (int i = 0; i <= static_cast<int>(count); ++i) {
    const double v = first + step * i;
    out.push_back(std::abs(v) < step * 1e-9 ? 0.0 : v);
  }
  return out;
}

// Where v falls between lo and hi, 0..1 (0.5 when they are one number).
double fraction(double v, const Range& r) {
  const double span = r.hi - r.lo;
  if (!(span > 0.0) || !std::isfinite(span)) {
    return 0.5;
  }
  return std::clamp((v - r.lo) / span, -1.0, 2.0);
}

std::string tick_label(double v) {
  // Ticks are multiples of their step: at most three decimals matter.
  std::string s = fixed(v, 3);
  while (s.find('.') != std::string::npos && (s.back() == '0' || s.back() == '.')) {
    const bool dot = s.back() == '.';
    s.pop_back();
    if (dot) {
      break;
    }
  }
  return s == "-0" ? "0" : s;
}

struct Series {
  const char* name;   // also the data's name in the SVG (data-name)
  const char* label;  // the legend's
  const char* colour;
  // The value at a readout, or nullopt where it is undefined.
  std::optional<double> (*value)(const AnatomicalReadout&);
  bool wraps;  // an angle in (-180, 180]: a jump of more than 180 breaks the line
};

std::optional<double> plane_deg(const AnatomicalReadout& r) {
  return rad_to_deg(r.isb.plane_rad);
}
std::optional<double> elevation_deg(const AnatomicalReadout& r) {
  return rad_to_deg(r.isb.elevation_rad);
}
std::optional<double> axial_deg(const AnatomicalReadout& r) {
  return rad_to_deg(r.isb.axial_rad);
}
std::optional<double> swing_deg(const AnatomicalReadout& r) {
  return rad_to_deg(r.swing_spin.swing_rad);
}
std::optional<double> spin_deg(const AnatomicalReadout& r) {
  if (!r.swing_spin.spin_defined) {
    return std::nullopt;
  }
  return rad_to_deg(r.swing_spin.spin_rad);
}

constexpr double kWidth = 960.0;
constexpr double kLeft = 90.0;
constexpr double kRight = 760.0;  // the legend to the right of it

class Svg {
 public:
  void add(const std::string& s) { text_ += s; }
  void line(double x1, double y1, double x2, double y2, const std::string& attrs) {
    text_ += "<line x1=\"" + fixed(x1, 2) + "\" y1=\"" + fixed(y1, 2) + "\" x2=\"" + fixed(x2, 2) +
             "\" y2=\"" + fixed(y2, 2) + "\" " + attrs + "/>\n";
  }
  void label(double x, double y, const std::string& anchor, const std::string& text,
             const std::string& attrs = "") {
    text_ += "<text x=\"" + fixed(x, 2) + "\" y=\"" + fixed(y, 2) + "\" text-anchor=\"" + anchor +
             "\"" + (attrs.empty() ? "" : " " + attrs) + ">" + xml_escape(text) + "</text>\n";
  }
  [[nodiscard]] const std::string& text() const { return text_; }

 private:
  std::string text_;
};

// One panel: `series` against time, in the box top..bottom.
void time_panel(Svg& svg, const std::vector<AnatomicalReadout>& readouts,
                const std::vector<Series>& series, const std::string& id, const std::string& title,
                double top, double bottom) {
  double y_lo = std::numeric_limits<double>::infinity();
  double y_hi = -std::numeric_limits<double>::infinity();
  for (const AnatomicalReadout& r : readouts) {
    for (const Series& s : series) {
      if (const auto v = s.value(r)) {
        y_lo = std::min(y_lo, *v);
        y_hi = std::max(y_hi, *v);
      }
    }
  }
  if (!std::isfinite(y_lo)) {
    y_lo = 0.0;
    y_hi = 0.0;
  }
  const std::vector<double> yt = ticks_covering(y_lo, y_hi, true);
  const std::vector<double> xt = ticks_covering(readouts.front().t_s, readouts.back().t_s, false);
  const Range xr{xt.front(), xt.back()};
  const Range yr{yt.front(), yt.back()};
  auto px = [&](double t) { return kLeft + fraction(t, xr) * (kRight - kLeft); };
  auto py = [&](double v) { return bottom - fraction(v, yr) * (bottom - top); };

  svg.add("<g id=\"" + id + "\">\n");
  svg.label((kLeft + kRight) / 2.0, top - 12.0, "middle", title, "font-weight=\"bold\"");
  svg.add(R"(<rect class="plot-area" x=")" + fixed(kLeft, 2) + "\" y=\"" + fixed(top, 2) +
          "\" width=\"" + fixed(kRight - kLeft, 2) + "\" height=\"" + fixed(bottom - top, 2) +
          "\" fill=\"none\" stroke=\"#444\"/>\n");
  for (const double v : yt) {
    const double y = py(v);
    svg.line(kLeft, y, kRight, y,
             R"(class="ytick" data-value=")" + tick_label(v) + R"(" stroke="#ddd")");
    svg.label(kLeft - 6.0, y + 4.0, "end", tick_label(v));
  }
  for (const double t : xt) {
    const double x = px(t);
    svg.line(x, top, x, bottom,
             R"(class="xtick" data-value=")" + tick_label(t) + R"(" stroke="#eee")");
    svg.label(x, bottom + 16.0, "middle", tick_label(t));
  }
  svg.label((kLeft + kRight) / 2.0, bottom + 34.0, "middle", "time (s)");
  svg.add(R"(<text x="24" y=")" + fixed((top + bottom) / 2.0, 2) +
          R"(" text-anchor="middle" transform="rotate(-90 24 )" + fixed((top + bottom) / 2.0, 2) +
          ")\">angle (deg)</text>\n");
  double legend_y = top + 14.0;
  for (const Series& s : series) {
    std::string d;
    bool pen = false;
    double previous = 0.0;
    for (const AnatomicalReadout& r : readouts) {
      const auto v = s.value(r);
      if (!v) {
        pen = false;
        continue;
      }
      const bool jump = pen && s.wraps && std::abs(*v - previous) > 180.0;
      d += (!pen || jump) ? "M" : "L";
      d += fixed(px(r.t_s), 2) + " " + fixed(py(*v), 2) + " ";
      pen = true;
      previous = *v;
    }
    if (!d.empty()) {
      d.pop_back();
    }
    svg.add(std::string(R"(<path class="series" data-name=")") + s.name + "\" d=\"" + d +
            R"(" fill="none" stroke=")" + s.colour + "\" stroke-width=\"1.5\"/>\n");
    svg.line(kRight + 16.0, legend_y - 4.0, kRight + 40.0, legend_y - 4.0,
             std::string("stroke=\"") + s.colour + R"(" stroke-width="3")");
    svg.label(kRight + 46.0, legend_y, "start", s.label);
    legend_y += 20.0;
  }
  svg.add("</g>\n");
}

void globe_panel(Svg& svg, const std::vector<AnatomicalReadout>& readouts, double top) {
  constexpr double kRadius = 190.0;
  const double cx = (kLeft + kRight) / 2.0;
  const double cy = top + 40.0 + kRadius;
  svg.add(R"(<g id="globe" data-cx=")" + fixed(cx, 2) + "\" data-cy=\"" + fixed(cy, 2) +
          "\" data-radius=\"" + fixed(kRadius, 2) + "\">\n");
  svg.label(cx, top + 8.0, "middle",
            "The elbow's path on the globe (centre: arm hanging; distance: elevation; "
            "direction: plane of elevation)",
            "font-weight=\"bold\"");
  for (const double e : {45.0, 90.0, 135.0, 180.0}) {
    const double r = e / 180.0 * kRadius;
    svg.add(R"(<circle class="ring" data-value=")" + tick_label(e) + "\" cx=\"" + fixed(cx, 2) +
            "\" cy=\"" + fixed(cy, 2) + "\" r=\"" + fixed(r, 2) +
            "\" fill=\"none\" stroke=\"#ccc\"/>\n");
    svg.label(cx + r * std::cos(std::numbers::pi / 4.0) + 3.0,
              cy + r * std::sin(std::numbers::pi / 4.0) + 12.0, "start", tick_label(e) + " deg");
  }
  svg.line(cx - kRadius, cy, cx + kRadius, cy, "stroke=\"#ccc\"");
  svg.line(cx, cy - kRadius, cx, cy + kRadius, "stroke=\"#ccc\"");
  svg.label(cx + kRadius + 6.0, cy + 4.0, "start", "plane 0: abduction");
  svg.label(cx, cy - kRadius - 8.0, "middle", "plane 90: flexion");
  svg.label(cx, cy + kRadius + 18.0, "middle", "plane -90: extension");
  svg.label(cx - kRadius - 6.0, cy + 4.0, "end", "plane 180");
  std::string d;
  bool pen = false;
  for (const AnatomicalReadout& r : readouts) {
    if (!r.globe.plane_defined && r.globe.elevation_rad > std::numbers::pi / 2.0) {
      pen = false;  // overhead: no direction to draw it in
      continue;
    }
    const double dist = r.globe.elevation_rad / std::numbers::pi * kRadius;
    const double plane = r.globe.plane_defined ? r.globe.plane_rad : 0.0;
    d += pen ? "L" : "M";
    d += fixed(cx + dist * std::cos(plane), 2) + " " + fixed(cy - dist * std::sin(plane), 2) + " ";
    pen = true;
  }
  if (!d.empty()) {
    d.pop_back();
  }
  svg.add(R"(<path class="series" data-name="elbow" d=")" + d +
          "\" fill=\"none\" stroke=\"#d62728\" stroke-width=\"1.5\"/>\n");
  svg.add("</g>\n");
}

}  // namespace

std::vector<AnatomicalReadout> replay_readouts(const Recording& recording,
                                               ReadoutPipeline pipeline) {
  std::vector<AnatomicalReadout> out;
  out.reserve(recording.rows.size());
  for (const RecordingRow& row : recording.rows) {
    out.push_back(pipeline.update(ReadoutInput{row.t_s, row.q_world_imu, row.q_world_thorax_imu}));
  }
  return out;
}

std::vector<std::string> check_recording(const Recording& recording,
                                         const std::vector<AnatomicalReadout>& readouts,
                                         const std::string& name, double tolerance_deg) {
  std::vector<std::string> out;
  auto where = [&](const RecordingRow& row) {
    return name + ":" + (row.line > 0 ? std::to_string(row.line) : std::string("?")) + ": ";
  };
  std::size_t backwards = 0;
  std::size_t disagree = 0;
  const auto& rows = recording.rows;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const RecordingRow& row = rows[i];
    if (i > 0 && row.t_s < rows[i - 1].t_s) {
      if (++backwards <= kMaxWarningsPerKind) {
        out.push_back(where(row) + "the time goes backwards: t_s " + shortest(row.t_s) + " after " +
                      shortest(rows[i - 1].t_s) + " on the row before");
      }
    }
    if (!row.angles || i >= readouts.size()) {
      continue;
    }
    const RecordedAngles& a = *row.angles;
    const readout_io::RecordedAngles now{
        readouts[i].isb.plane_rad, readouts[i].isb.elevation_rad, readouts[i].isb.axial_rad,
        readouts[i].swing_spin.swing_rad, readouts[i].swing_spin.spin_rad};
    const std::array<std::pair<const char*, std::pair<double, double>>, 5> pairs = {{
        {"plane_deg", {a.plane_rad, now.plane_rad}},
        {"elevation_deg", {a.elevation_rad, now.elevation_rad}},
        {"axial_deg", {a.axial_rad, now.axial_rad}},
        {"swing_deg", {a.swing_rad, now.swing_rad}},
        {"spin_deg", {a.spin_rad, now.spin_rad}},
    }};
    std::string worst;
    double worst_deg = tolerance_deg;
    for (const auto& [column, values] : pairs) {
      const double diff_deg = std::abs(rad_to_deg(wrap_angle_rad(values.first - values.second)));
      if (diff_deg > worst_deg) {
        worst_deg = diff_deg;
        worst = std::string(column) + " " + fixed(rad_to_deg(values.first), 3) +
                " where the recomputed readout gives " + fixed(rad_to_deg(values.second), 3) +
                " (" + fixed(diff_deg, 3) + " deg apart";
      }
    }
    if (!worst.empty() && ++disagree <= kMaxWarningsPerKind) {
      out.push_back(where(row) + "the recorded angles disagree with the recomputed ones: " + worst +
                    ", more than rounding, " + tick_label(tolerance_deg) +
                    " deg): recorded with another calibration, or edited?");
    }
  }
  if (backwards > kMaxWarningsPerKind) {
    out.push_back(name + ": the time goes backwards on " +
                  std::to_string(backwards - kMaxWarningsPerKind) + " more rows");
  }
  if (disagree > kMaxWarningsPerKind) {
    out.push_back(name + ": the recorded angles disagree on " +
                  std::to_string(disagree - kMaxWarningsPerKind) + " more rows");
  }
  return out;
}

std::string opensense_orientations(const Recording& recording) {
  const bool thorax = std::any_of(recording.rows.begin(), recording.rows.end(),
                                  [](const RecordingRow& r) { return r.q_world_thorax_imu; });
  std::string out;
  out += "DataRate=" + fixed(mean_rate_hz(recording), 6) + "\n";
  out += "DataType=Quaternion\n";
  out += "version=3\n";
  out += "OpenSimVersion=4.1\n";
  out += "endheader\n";
  out += thorax ? "time\thumerus_imu\tthorax_imu\n" : "time\thumerus_imu\n";
  std::optional<Rotation> last_thorax;
  for (const RecordingRow& row : recording.rows) {
    if (row.q_world_thorax_imu) {
      last_thorax = row.q_world_thorax_imu;
    }
    out += shortest(row.t_s);
    out += '\t';
    out += quaternion_cell(row.q_world_imu);
    if (thorax) {
      // Before the first sternum sample, the first one seen.
      if (!last_thorax) {
        for (const RecordingRow& later : recording.rows) {
          if (later.q_world_thorax_imu) {
            last_thorax = later.q_world_thorax_imu;
            break;
          }
        }
      }
      out += '\t';
      out += quaternion_cell(*last_thorax);
    }
    out += '\n';
  }
  return out;
}

std::string motion_file(const std::vector<AnatomicalReadout>& readouts, const std::string& name) {
  std::string out;
  out += (name.empty() ? std::string("swingspin") : name) + "\n";
  out += "version=1\n";
  out += "nRows=" + std::to_string(readouts.size()) + "\n";
  out += "nColumns=6\n";
  out += "inDegrees=yes\n";
  out +=
      "ISB humerothoracic angles (Y-X'-Y''; elevation positive raised, axial positive "
      "internal) and swing/spin of the long axis from the reference pose, in degrees; time in "
      "seconds. Written by swingspin.\n";
  out += "endheader\n";
  out += "time\tplane_of_elevation\televation\taxial_rotation\tswing\tspin\n";
  for (const AnatomicalReadout& r : readouts) {
    out += fixed(r.t_s, 6);
    for (const double v : {r.isb.plane_rad, r.isb.elevation_rad, r.isb.axial_rad,
                           r.swing_spin.swing_rad, r.swing_spin.spin_rad}) {
      out += '\t';
      out += fixed(rad_to_deg(v), 6);
    }
    out += '\n';
  }
  return out;
}

std::string svg_plot(const std::vector<AnatomicalReadout>& readouts, const std::string& title,
                     const std::string& subtitle) {
  constexpr double kHeight = 1250.0;
  Svg svg;
  svg.add("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
  svg.add(R"(<svg xmlns="http://www.w3.org/2000/svg" width=")" + fixed(kWidth, 0) + "\" height=\"" +
          fixed(kHeight, 0) + "\" viewBox=\"0 0 " + fixed(kWidth, 0) + " " + fixed(kHeight, 0) +
          "\" font-family=\"DejaVu Sans, sans-serif\" font-size=\"12\">\n");
  svg.add("<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n");
  svg.label(kWidth / 2.0, 22.0, "middle", title, R"(font-size="16" font-weight="bold")");
  if (!subtitle.empty()) {
    constexpr std::size_t kMaxSubtitle = 120;
    std::string cut = subtitle;
    if (cut.size() > kMaxSubtitle) {
      cut.resize(kMaxSubtitle);
      while (!cut.empty() && (static_cast<unsigned char>(cut.back()) & 0xC0U) == 0x80U) {
        cut.pop_back();  // not inside a UTF-8 sequence
      }
      if (!cut.empty() && static_cast<unsigned char>(cut.back()) >= 0xC0U) {
        cut.pop_back();
      }
      cut += "...";
    }
    svg.label(kWidth / 2.0, 40.0, "middle", cut, R"(font-size="11" fill="#444")");
  }
  if (!readouts.empty()) {
    time_panel(svg, readouts,
               {{"plane_deg", "plane of elevation", "#1f77b4", plane_deg, true},
                {"elevation_deg", "elevation", "#d62728", elevation_deg, false},
                {"axial_deg", "axial rotation", "#2ca02c", axial_deg, true}},
               "isb-angles", "ISB humerothoracic angles (Y-X'-Y'')", 70.0, 360.0);
    time_panel(svg, readouts,
               {{"swing_deg", "swing", "#9467bd", swing_deg, false},
                {"spin_deg", "spin", "#ff7f0e", spin_deg, true}},
               "swing-spin", "Swing and spin of the long axis (from the reference pose)", 440.0,
               730.0);
    globe_panel(svg, readouts, 790.0);
  }
  svg.add("</svg>\n");
  return svg.text();
}

Status write_text_file(const std::string& path, const std::string& text) {
  struct Closer {
    void operator()(std::FILE* f) const noexcept { std::fclose(f); }
  };
  std::unique_ptr<std::FILE, Closer> f(std::fopen(path.c_str(), "wb"));
  if (!f) {
    return Error{ErrorCode::io, "cannot create " + path + ": " + std::strerror(errno)};
  }
  if (std::fwrite(text.data(), 1, text.size(), f.get()) != text.size() ||
      std::fflush(f.get()) != 0) {
    return Error{ErrorCode::io, "cannot write " + path + ": " + std::strerror(errno)};
  }
  std::FILE* raw = f.release();
  if (std::fclose(raw) != 0) {
    return Error{ErrorCode::io, "cannot close " + path + ": " + std::strerror(errno)};
  }
  return {};
}

}  // namespace swingspin::readout_io
