#include "swingspin/readout_io/recording.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <utility>

#include "swingspin/core/angles.hpp"
#include "toml_fields.hpp"

namespace swingspin::readout_io {

const std::array<std::string_view, kRecordingColumnCount> kRecordingColumns = {
    "t_s",
    "q_world_imu_w",
    "q_world_imu_x",
    "q_world_imu_y",
    "q_world_imu_z",
    "q_world_thorax_imu_w",
    "q_world_thorax_imu_x",
    "q_world_thorax_imu_y",
    "q_world_thorax_imu_z",
    "accel_x",
    "accel_y",
    "accel_z",
    "gyro_x",
    "gyro_y",
    "gyro_z",
    "mag_x",
    "mag_y",
    "mag_z",
    "plane_deg",
    "elevation_deg",
    "axial_deg",
    "swing_deg",
    "spin_deg",
};

const std::array<std::string_view, kModelColumnCount> kModelColumns = {
    "model_q_thorax_humerus_w",
    "model_q_thorax_humerus_x",
    "model_q_thorax_humerus_y",
    "model_q_thorax_humerus_z",
};

namespace {

/// Column c's name: the recording's, then the model's.
std::string_view column_name(std::size_t c) {
  return c < kRecordingColumnCount ? kRecordingColumns[c]
                                   : kModelColumns[c - kRecordingColumnCount];
}

constexpr std::string_view kMagic = "# swingspin recording ";
constexpr double kFileUnitTolerance = 1e-6;

// Column groups: first column index and width.
struct Group {
  std::size_t first;
  std::size_t count;
};
constexpr Group kThoraxGroup{5, 4};
constexpr Group kAccelGroup{9, 3};
constexpr Group kGyroGroup{12, 3};
constexpr Group kMagGroup{15, 3};
constexpr Group kAnglesGroup{18, 5};
constexpr Group kModelGroup{kRecordingColumnCount, kModelColumnCount};

void append_number(std::string& line, double v) {
  std::array<char, 32> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  line.append(buf.data(), r.ptr);
}

void append_fields(std::string& line, const double* values, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    line += ',';
    append_number(line, values[i]);
  }
}

void append_empty(std::string& line, std::size_t n) {
  line.append(n, ',');
}

std::string mounting_line(std::string_view key, const Rotation& q) {
  std::string out = "# mounting.";
  out += key;
  out += ":";
  for (double v : q.wxyz()) {
    out += ' ';
    append_number(out, v);
  }
  out += '\n';
  return out;
}

bool row_finite(const RecordingRow& row) {
  bool ok = std::isfinite(row.t_s);
  if (row.raw) {
    ok = ok && row.raw->accel_mps2.allFinite() && row.raw->gyro_rad_s.allFinite() &&
         (!row.raw->mag_uT || row.raw->mag_uT->allFinite());
  }
  if (row.angles) {
    // Written in degrees: finite there too (1e307 rad is not).
    const RecordedAngles& a = *row.angles;
    for (const double v : {a.plane_rad, a.elevation_rad, a.axial_rad, a.swing_rad, a.spin_rad}) {
      ok = ok && std::isfinite(rad_to_deg(v));
    }
  }
  return ok;
}

// A header value as one line that reads back as written: control
// characters become U+FFFD, the blanks at the ends (which the reader drops)
// go.
std::string header_value(std::string_view value) {
  std::string out;
  out.reserve(value.size());
  for (const char c : value) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20U || u == 0x7FU) {
      out += "\xEF\xBF\xBD";
    } else {
      out += c;
    }
  }
  const std::size_t first = out.find_first_not_of(' ');
  if (first == std::string::npos) {
    return {};
  }
  return out.substr(first, out.find_last_not_of(' ') - first + 1);
}

Error located(ErrorCode code, const std::string& source, std::size_t line, std::string_view what) {
  return Error{code, source + ":" + std::to_string(line) + ": " + std::string(what)};
}

std::vector<std::string_view> split(std::string_view line, char sep) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t end = line.find(sep, start);
    if (end == std::string_view::npos) {
      out.push_back(line.substr(start));
      return out;
    }
    out.push_back(line.substr(start, end - start));
    start = end + 1;
  }
}

std::optional<double> parse_number(std::string_view s) {
  while (!s.empty() && s.front() == ' ') {
    s.remove_prefix(1);
  }
  while (!s.empty() && (s.back() == ' ' || s.back() == '\r')) {
    s.remove_suffix(1);
  }
  if (!s.empty() && s.front() == '+') {
    s.remove_prefix(1);
  }
  double v = 0.0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size() || !std::isfinite(v)) {
    return std::nullopt;
  }
  return v;
}

Result<Rotation> to_rotation(const std::array<double, 4>& v, std::string_view what) {
  const double norm = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
  if (std::abs(norm - 1.0) > kFileUnitTolerance) {
    return Error{ErrorCode::not_unit,
                 std::string(what) + ": not a unit quaternion (norm " + std::to_string(norm) + ")"};
  }
  // A quaternion written from a Rotation is unit to rounding: keep its
  // bits (renormalising would move the last one).
  if (std::abs(norm - 1.0) <= 4.0 * std::numeric_limits<double>::epsilon()) {
    return Rotation::from_unit(Eigen::Quaterniond(v[0], v[1], v[2], v[3]));
  }
  auto q = Rotation::from_quaternion(Quaternion::from_wxyz(v[0], v[1], v[2], v[3]));
  if (!q) {
    return Error{q.error().code, std::string(what) + ": " + q.error().message};
  }
  return *q;
}

// A row's fields (already split) into a RecordingRow.
class RowParser {
 public:
  RowParser(const std::vector<std::string_view>& fields, const std::string& source,
            std::size_t line)
      : fields_(fields), source_(source), line_(line) {}

  // A group: all present (values filled) or all empty (false).
  Result<bool> group(Group g, double* out) const {
    std::size_t empty = 0;
    for (std::size_t i = 0; i < g.count; ++i) {
      if (trimmed(fields_[g.first + i]).empty()) {
        ++empty;
      }
    }
    if (empty == g.count) {
      return false;
    }
    for (std::size_t i = 0; i < g.count; ++i) {
      const std::size_t c = g.first + i;
      const auto v = parse_number(fields_[c]);
      if (!v) {
        const std::string what =
            trimmed(fields_[c]).empty()
                ? "empty while the rest of its group is given (all or none)"
                : "not a finite number: \"" + std::string(trimmed(fields_[c])) + "\"";
        return error(c, what);
      }
      out[i] = *v;
    }
    return true;
  }

  [[nodiscard]] Error error(std::size_t column, std::string_view what) const {
    return located(ErrorCode::parse, source_, line_,
                   "column " + std::string(column_name(column)) + ": " + std::string(what));
  }
  [[nodiscard]] std::size_t line() const { return line_; }

 private:
  static std::string_view trimmed(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.back() == '\r' || s.back() == ' ')) {
      if (s.front() == ' ') {
        s.remove_prefix(1);
      } else {
        s.remove_suffix(1);
      }
    }
    return s;
  }

  const std::vector<std::string_view>& fields_;
  const std::string& source_;
  std::size_t line_;
};

Result<RecordingRow> parse_row(std::string_view text, const std::string& source, std::size_t line,
                               bool model_columns) {
  const std::vector<std::string_view> fields = split(text, ',');
  const std::size_t expected = kRecordingColumnCount + (model_columns ? kModelColumnCount : 0);
  if (fields.size() != expected) {
    return located(
        ErrorCode::parse, source, line,
        "expected " + std::to_string(expected) + " fields, got " + std::to_string(fields.size()));
  }
  const RowParser p(fields, source, line);
  RecordingRow row;
  std::array<double, 5> v{};
  if (auto t = p.group(Group{0, 1}, v.data()); !t || !*t) {
    return t ? p.error(0, "missing (every row needs its time)") : t.error();
  }
  row.t_s = v[0];
  std::array<double, 4> q{};
  if (auto ok = p.group(Group{1, 4}, q.data()); !ok || !*ok) {
    return ok ? p.error(1, "missing (every row needs the humerus sensor)") : ok.error();
  }
  auto imu = to_rotation(q, kRecordingColumns[1]);
  if (!imu) {
    return located(imu.error().code, source, line, "column " + imu.error().message);
  }
  row.q_world_imu = *imu;
  auto thorax = p.group(kThoraxGroup, q.data());
  if (!thorax) {
    return thorax.error();
  }
  if (*thorax) {
    auto r = to_rotation(q, kRecordingColumns[kThoraxGroup.first]);
    if (!r) {
      return located(r.error().code, source, line, "column " + r.error().message);
    }
    row.q_world_thorax_imu = *r;
  }
  std::array<double, 3> accel{};
  std::array<double, 3> gyro{};
  std::array<double, 3> mag{};
  auto has_accel = p.group(kAccelGroup, accel.data());
  if (!has_accel) {
    return has_accel.error();
  }
  auto has_gyro = p.group(kGyroGroup, gyro.data());
  if (!has_gyro) {
    return has_gyro.error();
  }
  auto has_mag = p.group(kMagGroup, mag.data());
  if (!has_mag) {
    return has_mag.error();
  }
  if (*has_accel != *has_gyro) {
    return p.error(*has_accel ? kGyroGroup.first : kAccelGroup.first,
                   "the raw accelerometer and gyroscope come together");
  }
  if (*has_mag && !*has_accel) {
    return p.error(kAccelGroup.first, "a raw magnetometer sample needs the accelerometer's");
  }
  if (*has_accel) {
    RawImuSample raw;
    raw.t_s = row.t_s;
    raw.accel_mps2 = Eigen::Vector3d(accel[0], accel[1], accel[2]);
    raw.gyro_rad_s = Eigen::Vector3d(gyro[0], gyro[1], gyro[2]);
    if (*has_mag) {
      raw.mag_uT = Eigen::Vector3d(mag[0], mag[1], mag[2]);
    }
    row.raw = raw;
  }
  auto has_angles = p.group(kAnglesGroup, v.data());
  if (!has_angles) {
    return has_angles.error();
  }
  if (*has_angles) {
    row.angles = RecordedAngles{deg_to_rad(v[0]), deg_to_rad(v[1]), deg_to_rad(v[2]),
                                deg_to_rad(v[3]), deg_to_rad(v[4])};
  }
  if (model_columns) {
    auto has_model = p.group(kModelGroup, q.data());
    if (!has_model) {
      return has_model.error();
    }
    if (*has_model) {
      auto r = to_rotation(q, kModelColumns[0]);
      if (!r) {
        return located(r.error().code, source, line, "column " + r.error().message);
      }
      row.q_thorax_humerus_model = *r;
    }
  }
  return row;
}

Status parse_header_line(std::string_view body, RecordingHeader& h, const std::string& source,
                         std::size_t line, SensorMounting& mounting, int& mounting_keys) {
  const std::size_t colon = body.find(':');
  if (colon == std::string_view::npos) {
    return {};  // free text (the units' continuation lines)
  }
  const std::string_view key = body.substr(0, colon);
  std::string_view value = body.substr(colon + 1);
  while (!value.empty() && value.front() == ' ') {
    value.remove_prefix(1);
  }
  while (!value.empty() && (value.back() == '\r' || value.back() == ' ')) {
    value.remove_suffix(1);
  }
  if (key == "created_utc") {
    h.created_utc = std::string(value);
  } else if (key == "source") {
    h.source = std::string(value);
  } else if (key == "calibration") {
    h.calibration = value == "none" ? std::string() : std::string(value);
  } else if (key.starts_with("mounting.")) {
    const std::string_view name = key.substr(std::string_view("mounting.").size());
    const std::vector<std::string_view> parts = split(value, ' ');
    std::array<double, 4> q{};
    if (parts.size() != 4) {
      return located(ErrorCode::parse, source, line,
                     "header " + std::string(key) + ": expected 4 numbers w x y z");
    }
    for (std::size_t i = 0; i < 4; ++i) {
      const auto v = parse_number(parts[i]);
      if (!v) {
        return located(
            ErrorCode::parse, source, line,
            "header " + std::string(key) + ": not a number: \"" + std::string(parts[i]) + "\"");
      }
      q[i] = *v;
    }
    auto r = to_rotation(q, "header " + std::string(key));
    if (!r) {
      return located(r.error().code, source, line, r.error().message);
    }
    if (name == "q_humerus_imu") {
      mounting.q_humerus_imu = *r;
    } else if (name == "q_world_thorax") {
      mounting.q_world_thorax = *r;
    } else if (name == "q_thorax_thorax_imu") {
      mounting.q_thorax_thorax_imu = *r;
    } else if (name == "q_thorax_humerus_reference") {
      mounting.q_thorax_humerus_reference = *r;
    } else {
      return located(ErrorCode::parse, source, line,
                     "header " + std::string(key) + ": unknown mounting key");
    }
    ++mounting_keys;
  }
  return {};
}

}  // namespace

void RecordingWriter::FileCloser::operator()(std::FILE* f) const noexcept {
  if (f != nullptr) {
    std::fclose(f);
  }
}

RecordingWriter::RecordingWriter(std::string path, std::FILE* file) noexcept
    : path_(std::move(path)), file_(file) {}

Result<RecordingWriter> RecordingWriter::create(const std::string& path,
                                                const RecordingHeader& header, bool replace) {
  // "x": O_EXCL, the file must not exist (C11, glibc).
  std::FILE* f = std::fopen(path.c_str(), replace ? "wb" : "wbx");
  if (f == nullptr && !replace && errno == EEXIST) {
    return Error{ErrorCode::io, "the recording " + path +
                                    " exists: not overwritten (--force replaces it, or record "
                                    "to another file)"};
  }
  if (f == nullptr) {
    return Error{ErrorCode::io, "cannot create recording " + path + ": " + std::strerror(errno)};
  }
  RecordingWriter w(path, f);
  w.model_columns_ = header.model_columns;
  w.line_.reserve(512);
  std::string text;
  text += kMagic;
  text += std::to_string(kRecordingFormat);
  text += "\n# created_utc: " + header_value(header.created_utc) + "\n";
  text += "# source: " + header_value(header.source) + "\n";
  const std::string calibration = header_value(header.calibration);
  text += "# calibration: " + (calibration.empty() ? std::string("none") : calibration) + "\n";
  if (header.mounting) {
    const SensorMounting& m = *header.mounting;
    text += mounting_line("q_humerus_imu", m.q_humerus_imu);
    text += mounting_line("q_world_thorax", m.q_world_thorax);
    if (m.q_thorax_thorax_imu) {
      text += mounting_line("q_thorax_thorax_imu", *m.q_thorax_thorax_imu);
    }
    text += mounting_line("q_thorax_humerus_reference", m.q_thorax_humerus_reference);
  }
  text +=
      "# units: t_s s; q_* unit quaternion w,x,y,z (sensor -> world); accel m/s^2, gyro rad/s,\n"
      "#   mag uT (raw humerus sensor, sensor axes); *_deg the readout in degrees\n"
      "# rows: flushed one by one\n";
  for (std::size_t i = 0; i < kRecordingColumnCount; ++i) {
    if (i != 0) {
      text += ',';
    }
    text += kRecordingColumns[i];
  }
  if (header.model_columns) {
    for (const std::string_view name : kModelColumns) {
      text += ',';
      text += name;
    }
  }
  text += '\n';
  if (std::fwrite(text.data(), 1, text.size(), f) != text.size() || std::fflush(f) != 0) {
    return Error{ErrorCode::io, "cannot write recording " + path + ": " + std::strerror(errno)};
  }
  return w;
}

Status RecordingWriter::write(const RecordingRow& row) {
  if (!file_) {
    return Error{ErrorCode::io, "recording " + path_ + " is closed"};
  }
  if (!row_finite(row)) {
    return Error{ErrorCode::out_of_range,
                 "recording " + path_ + ": a row with a non-finite value was not written"};
  }
  if (row.q_thorax_humerus_model && !model_columns_) {
    return Error{ErrorCode::out_of_range, "recording " + path_ +
                                              ": a row with the model's pose, in a file "
                                              "created without the model's columns"};
  }
  line_.clear();
  append_number(line_, row.t_s);
  const auto imu = row.q_world_imu.wxyz();
  append_fields(line_, imu.data(), 4);
  if (row.q_world_thorax_imu) {
    const auto t = row.q_world_thorax_imu->wxyz();
    append_fields(line_, t.data(), 4);
  } else {
    append_empty(line_, 4);
  }
  if (row.raw) {
    append_fields(line_, row.raw->accel_mps2.data(), 3);
    append_fields(line_, row.raw->gyro_rad_s.data(), 3);
    if (row.raw->mag_uT) {
      append_fields(line_, row.raw->mag_uT->data(), 3);
    } else {
      append_empty(line_, 3);
    }
  } else {
    append_empty(line_, 9);
  }
  if (row.angles) {
    const RecordedAngles& a = *row.angles;
    const std::array<double, 5> deg = {rad_to_deg(a.plane_rad), rad_to_deg(a.elevation_rad),
                                       rad_to_deg(a.axial_rad), rad_to_deg(a.swing_rad),
                                       rad_to_deg(a.spin_rad)};
    append_fields(line_, deg.data(), 5);
  } else {
    append_empty(line_, 5);
  }
  if (model_columns_) {
    if (row.q_thorax_humerus_model) {
      const auto m = row.q_thorax_humerus_model->wxyz();
      append_fields(line_, m.data(), 4);
    } else {
      append_empty(line_, 4);
    }
  }
  line_ += '\n';
  if (std::fwrite(line_.data(), 1, line_.size(), file_.get()) != line_.size() ||
      std::fflush(file_.get()) != 0) {
    return Error{ErrorCode::io, "cannot write recording " + path_ + ": " + std::strerror(errno)};
  }
  ++rows_;
  return {};
}

Status RecordingWriter::close() {
  if (!file_) {
    return {};
  }
  std::FILE* f = file_.release();
  if (std::fclose(f) != 0) {
    return Error{ErrorCode::io, "cannot close recording " + path_ + ": " + std::strerror(errno)};
  }
  return {};
}

Result<Recording> parse_recording(std::string_view text, const std::string& source_name) {
  Recording out;
  SensorMounting mounting;
  int mounting_keys = 0;
  bool seen_magic = false;
  bool seen_columns = false;
  std::size_t line_no = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    ++line_no;
    const std::size_t end = text.find('\n', pos);
    const bool complete = end != std::string_view::npos;
    std::string_view line = text.substr(pos, complete ? end - pos : std::string_view::npos);
    pos = complete ? end + 1 : text.size();
    if (!line.empty() && line.back() == '\r') {
      line.remove_suffix(1);
    }
    if (!seen_magic) {
      if (!line.starts_with(kMagic)) {
        return located(ErrorCode::parse, source_name, line_no,
                       "not a swingspin recording (the first line must be \"# swingspin "
                       "recording 1\")");
      }
      const auto format = parse_number(line.substr(kMagic.size()));
      if (!format || *format != kRecordingFormat) {
        return located(ErrorCode::parse, source_name, line_no,
                       "unsupported recording format \"" + std::string(line.substr(kMagic.size())) +
                           "\" (this program reads " + std::to_string(kRecordingFormat) + ")");
      }
      seen_magic = true;
      continue;
    }
    if (!seen_columns && line.starts_with("#")) {
      std::string_view body = line.substr(1);
      if (body.starts_with(" ")) {
        body.remove_prefix(1);
      }
      if (Status s =
              parse_header_line(body, out.header, source_name, line_no, mounting, mounting_keys);
          !s) {
        return s.error();
      }
      continue;
    }
    if (!seen_columns) {
      const std::vector<std::string_view> names = split(line, ',');
      const bool model = names.size() == kRecordingColumnCount + kModelColumnCount;
      bool match = names.size() == kRecordingColumnCount || model;
      for (std::size_t i = 0; match && i < names.size(); ++i) {
        match = names[i] == column_name(i);
      }
      if (!match) {
        return located(ErrorCode::parse, source_name, line_no,
                       "the column names are not those of recording format 1 (t_s,"
                       "q_world_imu_w,...,spin_deg, and with the model's columns "
                       "model_q_thorax_humerus_w,...,model_q_thorax_humerus_z)");
      }
      out.header.model_columns = model;
      seen_columns = true;
      continue;
    }
    if (!complete) {
      out.warnings.push_back(source_name + ":" + std::to_string(line_no) +
                             ": the last row is cut short (no newline): skipped");
      break;
    }
    if (line.empty()) {
      continue;
    }
    auto row = parse_row(line, source_name, line_no, out.header.model_columns);
    if (!row) {
      return row.error();
    }
    row->line = line_no;
    out.rows.push_back(*row);
  }
  if (!seen_magic) {
    return located(ErrorCode::parse, source_name, 1, "empty file: not a swingspin recording");
  }
  if (!seen_columns) {
    return located(ErrorCode::parse, source_name, line_no, "the column names line is missing");
  }
  if (mounting_keys > 0) {
    out.header.mounting = mounting;
  }
  return out;
}

Result<Recording> read_recording(const std::string& path) {
  auto text = rigfile::detail::read_text_file(path, kMaxRecordingFileBytes, "recording");
  if (!text) {
    return text.error();
  }
  return parse_recording(*text, path);
}

}  // namespace swingspin::readout_io
