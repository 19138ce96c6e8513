#include "swingspin/readout_io/calibration_file.hpp"

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <sstream>
#include <system_error>

#include <toml++/toml.h>

#include "swingspin/core/angles.hpp"
#include "toml_fields.hpp"

namespace swingspin::readout_io {
namespace {

using rigfile::detail::TableReader;

// Tolerance on |q| for quaternions typed or written by other tools.
constexpr double kFileUnitTolerance = 1e-6;

std::string num(double v) {
  std::array<char, 40> buf{};
  std::snprintf(buf.data(), buf.size(), "%.17g", v);
  std::string s(buf.data());
  // A TOML float needs a '.' or an exponent ("1" would read as an integer,
  // which the reader accepts, but keep the file's types plain).
  if (s.find_first_of(".eEn") == std::string::npos) {
    s += ".0";
  }
  return s;
}

// Appended piecewise: GCC 12 warns falsely (-Wrestrict) on "[" + string.
std::string array_text(std::initializer_list<double> values) {
  std::string out;
  out += '[';
  bool first = true;
  for (const double v : values) {
    if (!first) {
      out += ", ";
    }
    out += num(v);
    first = false;
  }
  out += ']';
  return out;
}

std::string quat(const Rotation& q) {
  return array_text({q.w(), q.x(), q.y(), q.z()});
}

std::string vec3(const Eigen::Vector3d& v) {
  return array_text({v.x(), v.y(), v.z()});
}

// The length of the well-formed UTF-8 sequence at the start of `s` (1..4),
// or 0 when it is not one (a stray continuation byte, an overlong form, a
// surrogate, a code point above U+10FFFF, a sequence cut short).
std::size_t utf8_sequence_length(std::string_view s) noexcept {
  const auto b0 = static_cast<unsigned char>(s[0]);
  if (b0 < 0x80U) {
    return 1;
  }
  std::size_t n = 0;
  unsigned char lo = 0x80U;  // the second byte's range (RFC 3629, section 4)
  unsigned char hi = 0xBFU;
  if (b0 >= 0xC2U && b0 <= 0xDFU) {
    n = 2;
  } else if (b0 >= 0xE0U && b0 <= 0xEFU) {
    n = 3;
    lo = b0 == 0xE0U ? 0xA0U : 0x80U;
    hi = b0 == 0xEDU ? 0x9FU : 0xBFU;
  } else if (b0 >= 0xF0U && b0 <= 0xF4U) {
    n = 4;
    lo = b0 == 0xF0U ? 0x90U : 0x80U;
    hi = b0 == 0xF4U ? 0x8FU : 0xBFU;
  } else {
    return 0;
  }
  if (s.size() < n) {
    return 0;
  }
  for (std::size_t i = 1; i < n; ++i) {
    const auto b = static_cast<unsigned char>(s[i]);
    if (b < (i == 1 ? lo : 0x80U) || b > (i == 1 ? hi : 0xBFU)) {
      return 0;
    }
  }
  return n;
}

// A TOML basic string that reads back as `s`: quotes, backslashes and the
// control characters TOML refuses raw (U+0000..U+001F, U+007F) escaped.
// TOML text is UTF-8: a byte that is not part of a well-formed sequence
// (which no loaded file holds) is written as U+FFFD.
std::string toml_string(std::string_view s) {
  std::string out = "\"";
  std::size_t i = 0;
  while (i < s.size()) {
    const char c = s[i];
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20U || u == 0x7FU) {
      std::array<char, 8> buf{};
      std::snprintf(buf.data(), buf.size(), "\\u%04X", static_cast<unsigned>(u));
      out += buf.data();
    } else if (const std::size_t n = utf8_sequence_length(s.substr(i)); n == 0) {
      out += "\\uFFFD";
    } else {
      out += s.substr(i, n);
      i += n;
      continue;
    }
    ++i;
  }
  out += '"';
  return out;
}

Result<Rotation> read_quaternion(const TableReader& t, std::string_view key) {
  auto v = t.numbers(key, 4);
  if (!v) {
    return v.error();
  }
  const double norm =
      std::sqrt((*v)[0] * (*v)[0] + (*v)[1] * (*v)[1] + (*v)[2] * (*v)[2] + (*v)[3] * (*v)[3]);
  if (std::abs(norm - 1.0) > kFileUnitTolerance) {
    return t.error(ErrorCode::not_unit, key,
                   "not a unit quaternion [w, x, y, z] (norm " +
                       rigfile::detail::format_number(norm) + ", must be within 1e-6 of 1)");
  }
  // Written from a Rotation, it is unit to rounding: keep its bits.
  if (std::abs(norm - 1.0) <= 4.0 * std::numeric_limits<double>::epsilon()) {
    return Rotation::from_unit(Eigen::Quaterniond((*v)[0], (*v)[1], (*v)[2], (*v)[3]));
  }
  auto q = Rotation::from_quaternion(Quaternion::from_wxyz((*v)[0], (*v)[1], (*v)[2], (*v)[3]));
  if (!q) {
    return t.error(q.error().code, key, q.error().message);
  }
  return *q;
}

Result<std::optional<Rotation>> read_optional_quaternion(const TableReader& t,
                                                         std::string_view key) {
  if (!t.has(key)) {
    return std::optional<Rotation>();
  }
  auto q = read_quaternion(t, key);
  if (!q) {
    return q.error();
  }
  return std::optional<Rotation>(*q);
}

Result<double> read_angle_deg(const TableReader& t, std::string_view key) {
  auto v = t.number(key);
  if (!v) {
    return v.error();
  }
  return deg_to_rad(*v);
}

Result<std::size_t> read_count(const TableReader& t, std::string_view key) {
  auto v = t.integer(key);
  if (!v) {
    return v.error();
  }
  if (*v < 0) {
    return t.error(ErrorCode::out_of_range, key, "must be >= 0, got " + std::to_string(*v));
  }
  return static_cast<std::size_t>(*v);
}

// Sections of the file, each read into the calibration.
Status read_header(const TableReader& root, CalibrationFile& out) {
  auto t = root.table("calibration");
  if (!t) {
    return t.error();
  }
  if (auto keys = t->check_keys(
          {"format", "created_utc", "pose", "heading_source", "up_world", "t_start_s", "t_end_s"});
      !keys) {
    return keys.error();
  }
  auto format = t->integer("format");
  if (!format) {
    return format.error();
  }
  if (*format != kCalibrationFormat) {
    return t->error(ErrorCode::parse, "format",
                    "unsupported format " + std::to_string(*format) + " (this program reads " +
                        std::to_string(kCalibrationFormat) + ")");
  }
  auto created = t->string_or("created_utc", "");
  auto pose = t->string("pose");
  auto source = t->string("heading_source");
  auto up = t->vector3("up_world");
  auto t_start = t->number("t_start_s");
  auto t_end = t->number("t_end_s");
  if (!created) {
    return created.error();
  }
  if (!pose) {
    return pose.error();
  }
  if (!source) {
    return source.error();
  }
  auto heading = heading_source_from_string(*source);
  if (!heading) {
    return t->error(ErrorCode::not_found, "heading_source", heading.error().message);
  }
  if (!up) {
    return up.error();
  }
  if (up->norm() < 1e-9) {
    return t->error(ErrorCode::zero_length, "up_world", "is the zero vector");
  }
  if (!t_start) {
    return t_start.error();
  }
  if (!t_end) {
    return t_end.error();
  }
  out.created_utc = *created;
  out.calibration.pose_name = *pose;
  out.calibration.heading_source = *heading;
  out.calibration.up_world = up->normalized();
  out.calibration.t_start_s = *t_start;
  out.calibration.t_end_s = *t_end;
  return {};
}

Status read_mounting(const TableReader& root, SegmentCalibration& c) {
  auto t = root.table("mounting");
  if (!t) {
    return t.error();
  }
  if (auto keys = t->check_keys(
          {"q_humerus_imu", "q_thorax_thorax_imu", "q_world_thorax", "q_thorax_humerus_reference"});
      !keys) {
    return keys.error();
  }
  auto humerus = read_quaternion(*t, "q_humerus_imu");
  if (!humerus) {
    return humerus.error();
  }
  auto thorax = read_optional_quaternion(*t, "q_thorax_thorax_imu");
  if (!thorax) {
    return thorax.error();
  }
  auto world_thorax = read_quaternion(*t, "q_world_thorax");
  if (!world_thorax) {
    return world_thorax.error();
  }
  auto reference = read_quaternion(*t, "q_thorax_humerus_reference");
  if (!reference) {
    return reference.error();
  }
  c.mounting.q_humerus_imu = *humerus;
  c.mounting.q_thorax_thorax_imu = *thorax;
  c.mounting.q_world_thorax = *world_thorax;
  c.mounting.q_thorax_humerus_reference = *reference;
  return {};
}

Status read_static(const TableReader& root, SegmentCalibration& c) {
  auto t = root.table("static");
  if (!t) {
    return t.error();
  }
  if (auto keys = t->check_keys({"q_world_imu", "q_world_thorax_imu", "samples", "duration_s",
                                 "rms_deviation_deg", "max_deviation_deg",
                                 "thorax_rms_deviation_deg", "thorax_max_deviation_deg"});
      !keys) {
    return keys.error();
  }
  auto q = read_quaternion(*t, "q_world_imu");
  if (!q) {
    return q.error();
  }
  auto q_thorax = read_optional_quaternion(*t, "q_world_thorax_imu");
  if (!q_thorax) {
    return q_thorax.error();
  }
  if (q_thorax->has_value() != c.mounting.q_thorax_thorax_imu.has_value()) {
    return t->error(ErrorCode::parse, "q_world_thorax_imu",
                    "must be given exactly when mounting.q_thorax_thorax_imu is");
  }
  auto samples = read_count(*t, "samples");
  auto duration = t->number("duration_s");
  auto rms = read_angle_deg(*t, "rms_deviation_deg");
  auto max = read_angle_deg(*t, "max_deviation_deg");
  if (!samples) {
    return samples.error();
  }
  if (!duration) {
    return duration.error();
  }
  if (!rms) {
    return rms.error();
  }
  if (!max) {
    return max.error();
  }
  c.q_world_imu_static = *q;
  c.q_world_thorax_imu_static = *q_thorax;
  c.quality.static_samples = *samples;
  c.quality.static_duration_s = *duration;
  c.quality.static_rms_deviation_rad = *rms;
  c.quality.static_max_deviation_rad = *max;
  for (const char* key : {"thorax_rms_deviation_deg", "thorax_max_deviation_deg"}) {
    if (!t->has(key)) {
      continue;
    }
    auto v = read_angle_deg(*t, key);
    if (!v) {
      return v.error();
    }
    (std::strcmp(key, "thorax_rms_deviation_deg") == 0 ? c.quality.thorax_rms_deviation_rad
                                                       : c.quality.thorax_max_deviation_rad) = *v;
  }
  return {};
}

Status read_flexion(const TableReader& root, SegmentCalibration& c) {
  if (!root.has("flexion")) {
    if (c.heading_source == HeadingSource::flexion_axis) {
      return root.error(ErrorCode::parse, "flexion",
                        "missing (required when calibration.heading_source is flexion_axis)");
    }
    return {};
  }
  auto t = root.table("flexion");
  if (!t) {
    return t.error();
  }
  if (auto keys = t->check_keys({"axis_imu", "samples", "range_deg", "axis_residual_rms_deg",
                                 "axis_tilt_deg", "heading_change_deg"});
      !keys) {
    return keys.error();
  }
  FlexionFit f;
  auto axis = t->vector3("axis_imu");
  if (!axis) {
    return axis.error();
  }
  if (axis->norm() < 1e-9) {
    return t->error(ErrorCode::zero_length, "axis_imu", "is the zero vector");
  }
  f.axis_imu = axis->normalized();
  auto samples = read_count(*t, "samples");
  if (!samples) {
    return samples.error();
  }
  f.samples = *samples;
  struct Angle {
    const char* key;
    double* into;
  };
  for (const Angle& a :
       {Angle{"range_deg", &f.range_rad}, Angle{"axis_residual_rms_deg", &f.axis_residual_rms_rad},
        Angle{"axis_tilt_deg", &f.axis_tilt_rad},
        Angle{"heading_change_deg", &f.heading_change_rad}}) {
    auto v = read_angle_deg(*t, a.key);
    if (!v) {
      return v.error();
    }
    *a.into = *v;
  }
  c.quality.flexion = f;
  return {};
}

}  // namespace

std::string format_calibration(const SegmentCalibration& c, std::string_view created_utc) {
  std::ostringstream out;
  out << "# swingspin segment calibration (apps/readout/include/swingspin/readout_io/"
         "calibration_file.hpp).\n"
      << "# Quaternions are [w, x, y, z]; q_a_b maps b coordinates into a coordinates.\n\n"
      << "[calibration]\n"
      << "format = " << kCalibrationFormat << "\n"
      << "created_utc = " << toml_string(created_utc) << "\n"
      << "pose = " << toml_string(c.pose_name) << "\n"
      << "heading_source = " << toml_string(to_string(c.heading_source)) << "\n"
      << "up_world = " << vec3(c.up_world) << "\n"
      << "t_start_s = " << num(c.t_start_s) << "\n"
      << "t_end_s = " << num(c.t_end_s) << "\n\n"
      << "[mounting]\n"
      << "q_humerus_imu = " << quat(c.mounting.q_humerus_imu) << "\n";
  if (c.mounting.q_thorax_thorax_imu) {
    out << "q_thorax_thorax_imu = " << quat(*c.mounting.q_thorax_thorax_imu) << "\n";
  }
  out << "q_world_thorax = " << quat(c.mounting.q_world_thorax) << "\n"
      << "q_thorax_humerus_reference = " << quat(c.mounting.q_thorax_humerus_reference) << "\n\n"
      << "[static]\n"
      << "q_world_imu = " << quat(c.q_world_imu_static) << "\n";
  if (c.q_world_thorax_imu_static) {
    out << "q_world_thorax_imu = " << quat(*c.q_world_thorax_imu_static) << "\n";
  }
  out << "samples = " << c.quality.static_samples << "\n"
      << "duration_s = " << num(c.quality.static_duration_s) << "\n"
      << "rms_deviation_deg = " << num(rad_to_deg(c.quality.static_rms_deviation_rad)) << "\n"
      << "max_deviation_deg = " << num(rad_to_deg(c.quality.static_max_deviation_rad)) << "\n";
  if (c.quality.thorax_rms_deviation_rad) {
    out << "thorax_rms_deviation_deg = " << num(rad_to_deg(*c.quality.thorax_rms_deviation_rad))
        << "\n";
  }
  if (c.quality.thorax_max_deviation_rad) {
    out << "thorax_max_deviation_deg = " << num(rad_to_deg(*c.quality.thorax_max_deviation_rad))
        << "\n";
  }
  if (c.quality.flexion) {
    const FlexionFit& f = *c.quality.flexion;
    out << "\n[flexion]\n"
        << "axis_imu = " << vec3(f.axis_imu) << "\n"
        << "samples = " << f.samples << "\n"
        << "range_deg = " << num(rad_to_deg(f.range_rad)) << "\n"
        << "axis_residual_rms_deg = " << num(rad_to_deg(f.axis_residual_rms_rad)) << "\n"
        << "axis_tilt_deg = " << num(rad_to_deg(f.axis_tilt_rad)) << "\n"
        << "heading_change_deg = " << num(rad_to_deg(f.heading_change_rad)) << "\n";
  }
  return out.str();
}

Status save_calibration(const std::string& path, const SegmentCalibration& calibration,
                        std::string_view created_utc) {
  const std::string text = format_calibration(calibration, created_utc);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) {
      return Error{ErrorCode::io,
                   "cannot write calibration file " + tmp + ": " + std::strerror(errno)};
    }
    out << text;
    out.flush();
    if (!out) {
      return Error{ErrorCode::io, "cannot write calibration file " + tmp};
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    return Error{ErrorCode::io, "cannot move " + tmp + " to " + path + ": " + ec.message()};
  }
  return {};
}

Result<CalibrationFile> parse_calibration(std::string_view text, const std::string& source_name) {
  if (auto shape = rigfile::detail::check_toml_shape(text, source_name); !shape) {
    return shape.error();
  }
  toml::table document;
  try {
    document = toml::parse(text, std::string_view(source_name));
  } catch (const toml::parse_error& e) {
    return rigfile::detail::located_error(ErrorCode::parse, source_name, e.source().begin.line,
                                          "TOML syntax error: " + std::string(e.description()));
  }
  const TableReader root(document, "", "", source_name);
  if (auto keys = root.check_keys({"calibration", "mounting", "static", "flexion"}); !keys) {
    return keys.error();
  }
  CalibrationFile out;
  if (Status s = read_header(root, out); !s) {
    return s.error();
  }
  if (Status s = read_mounting(root, out.calibration); !s) {
    return s.error();
  }
  if (Status s = read_static(root, out.calibration); !s) {
    return s.error();
  }
  if (Status s = read_flexion(root, out.calibration); !s) {
    return s.error();
  }
  return out;
}

Result<CalibrationFile> load_calibration(const std::string& path) {
  auto text =
      rigfile::detail::read_text_file(path, rigfile::detail::kMaxTomlFileBytes, "calibration file");
  if (!text) {
    return text.error();
  }
  return parse_calibration(*text, path);
}

std::string utc_timestamp_now() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  std::array<char, 32> buf{};
  std::strftime(buf.data(), buf.size(), "%Y-%m-%dT%H:%M:%SZ", &utc);
  return buf.data();
}

}  // namespace swingspin::readout_io
