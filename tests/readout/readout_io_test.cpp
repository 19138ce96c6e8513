// Calibration files and recordings (apps/readout): round trips to the bit,
// located errors, durability of rows, truncated last rows.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "readout/readout_fixtures.hpp"
#include "swingspin/readout_io/calibration_file.hpp"
#include "swingspin/readout_io/recording.hpp"
#include "swingspin/readout_io/recording_export.hpp"

namespace swingspin::readout_test {
namespace {

namespace fs = std::filesystem;
using readout_io::CalibrationFile;

class TempDir {
 public:
  TempDir() {
    std::string templ = (fs::temp_directory_path() / "swingspin-readout-XXXXXX").string();
    dir_ = mkdtemp(templ.data());
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  TempDir(TempDir&&) = delete;
  TempDir& operator=(TempDir&&) = delete;
  [[nodiscard]] std::string file(const std::string& name) const {
    return (fs::path(dir_) / name).string();
  }

 private:
  std::string dir_;
};

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

SegmentCalibration full_calibration() {
  SegmentCalibration c;
  c.mounting.q_humerus_imu = axis_angle_deg(Eigen::Vector3d(1, 2, 3), 33.3);
  c.mounting.q_thorax_thorax_imu = axis_angle_deg(Eigen::Vector3d(0, 1, 0), -90.0);
  c.mounting.q_world_thorax = axis_angle_deg(Eigen::Vector3d(0, 1, 0), 12.345678901234);
  c.mounting.q_thorax_humerus_reference = Rotation::identity();
  c.heading_source = HeadingSource::flexion_axis;
  c.up_world = Eigen::Vector3d::UnitY();
  c.pose_name = "arm hanging at the side, palm facing in \"quoted\"";
  c.t_start_s = 12.5;
  c.t_end_s = 14.75;
  c.q_world_imu_static = axis_angle_deg(Eigen::Vector3d(1, 0, 0), 1.0 / 3.0);
  c.q_world_thorax_imu_static = axis_angle_deg(Eigen::Vector3d(0, 0, 1), 0.1);
  c.quality.static_samples = 451;
  c.quality.static_duration_s = 2.25;
  c.quality.static_rms_deviation_rad = 0.0051;
  c.quality.static_max_deviation_rad = 0.0123;
  c.quality.thorax_rms_deviation_rad = 0.002;
  c.quality.thorax_max_deviation_rad = 0.004;
  FlexionFit f;
  f.axis_imu = Eigen::Vector3d(0.1, -0.2, 0.97).normalized();
  f.samples = 288;
  f.range_rad = 1.5;
  f.axis_residual_rms_rad = 0.003;
  f.axis_tilt_rad = 0.01;
  f.heading_change_rad = -0.17;
  c.quality.flexion = f;
  return c;
}

void expect_same_rotation_bits(const Rotation& a, const Rotation& b) {
  EXPECT_EQ(a.wxyz(), b.wxyz());
}

TEST(CalibrationFile, RoundTripsToTheBit) {
  const SegmentCalibration c = full_calibration();
  const std::string text = readout_io::format_calibration(c, "2025-01-31T12:00:00Z");
  auto back = readout_io::parse_calibration(text, "cal.toml");
  ASSERT_TRUE(back.has_value()) << back.error().message << "\n" << text;
  const SegmentCalibration& b = back->calibration;
  EXPECT_EQ(back->created_utc, "2025-01-31T12:00:00Z");
  expect_same_rotation_bits(b.mounting.q_humerus_imu, c.mounting.q_humerus_imu);
  ASSERT_TRUE(b.mounting.q_thorax_thorax_imu.has_value());
  expect_same_rotation_bits(*b.mounting.q_thorax_thorax_imu, *c.mounting.q_thorax_thorax_imu);
  expect_same_rotation_bits(b.mounting.q_world_thorax, c.mounting.q_world_thorax);
  expect_same_rotation_bits(b.q_world_imu_static, c.q_world_imu_static);
  EXPECT_EQ(b.heading_source, HeadingSource::flexion_axis);
  EXPECT_EQ(b.pose_name, c.pose_name);
  EXPECT_EQ(b.t_start_s, 12.5);
  EXPECT_EQ(b.t_end_s, 14.75);
  EXPECT_EQ(b.quality.static_samples, 451U);
  EXPECT_NEAR(b.quality.static_rms_deviation_rad, 0.0051, 1e-15);
  ASSERT_TRUE(b.quality.flexion.has_value());
  EXPECT_EQ(b.quality.flexion->samples, 288U);
  EXPECT_NEAR(b.quality.flexion->heading_change_rad, -0.17, 1e-15);
  EXPECT_TRUE(b.quality.flexion->axis_imu.isApprox(c.quality.flexion->axis_imu, 1e-15));
  // w first in the file.
  const Rotation& q = c.mounting.q_humerus_imu;
  EXPECT_NE(text.find("q_humerus_imu = [" + std::to_string(q.w()).substr(0, 6)), std::string::npos)
      << text;
}

TEST(CalibrationFile, OneSensorStaticOnlyRoundTripsWithoutTheOptionalTables) {
  SegmentCalibration c = full_calibration();
  c.mounting.q_thorax_thorax_imu.reset();
  c.q_world_thorax_imu_static.reset();
  c.quality.thorax_rms_deviation_rad.reset();
  c.quality.thorax_max_deviation_rad.reset();
  c.quality.flexion.reset();
  c.heading_source = HeadingSource::humerus_nominal_mounting;
  const std::string text = readout_io::format_calibration(c, "");
  EXPECT_EQ(text.find("[flexion]"), std::string::npos);
  auto back = readout_io::parse_calibration(text, "cal.toml");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_FALSE(back->calibration.mounting.q_thorax_thorax_imu.has_value());
  EXPECT_FALSE(back->calibration.quality.flexion.has_value());
}

TEST(CalibrationFile, SavesThroughATemporaryFileAndLoadsBack) {
  TempDir dir;
  const std::string path = dir.file("cal.toml");
  ASSERT_TRUE(
      readout_io::save_calibration(path, full_calibration(), readout_io::utc_timestamp_now()));
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  auto back = readout_io::load_calibration(path);
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(back->created_utc.size(), 20U);  // YYYY-MM-DDTHH:MM:SSZ
  auto missing = readout_io::load_calibration(dir.file("none.toml"));
  ASSERT_FALSE(missing.has_value());
  EXPECT_EQ(missing.error().code, ErrorCode::not_found);
  const Status bad =
      readout_io::save_calibration(dir.file("no/such/dir/cal.toml"), full_calibration(), "");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code, ErrorCode::io);
}

// Replaces the first line containing `key` with `replacement`.
std::string edited(const std::string& text, const std::string& key,
                   const std::string& replacement) {
  std::istringstream in(text);
  std::string line;
  std::string out;
  bool done = false;
  while (std::getline(in, line)) {
    if (!done && line.rfind(key, 0) == 0) {
      line = replacement;
      done = true;
    }
    out += line + "\n";
  }
  return out;
}

/// Offset of line n (from 1).
std::size_t line_start(const std::string& text, int n) {
  std::size_t pos = 0;
  for (int k = 1; k < n; ++k) {
    pos = text.find('\n', pos) + 1;
  }
  return pos;
}

int line_of(const std::string& text, const std::string& key) {
  std::istringstream in(text);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.rfind(key, 0) == 0) {
      return n;
    }
  }
  return -1;
}

TEST(CalibrationFile, ErrorsNameTheFileTheLineAndTheKey) {
  const std::string text = readout_io::format_calibration(full_calibration(), "now");
  const int q_line = line_of(text, "q_humerus_imu");
  {
    auto r = readout_io::parse_calibration(
        edited(text, "q_humerus_imu", "q_humerus_imu = [1.0, 0.2, 0.0, 0.0]"), "cal.toml");
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().code, ErrorCode::not_unit);
    EXPECT_NE(
        r.error().message.find("cal.toml:" + std::to_string(q_line) + ": mounting.q_humerus_imu"),
        std::string::npos)
        << r.error().message;
  }
  {
    auto r = readout_io::parse_calibration(edited(text, "q_humerus_imu", "# gone"), "cal.toml");
    ASSERT_FALSE(r.has_value());
    EXPECT_NE(r.error().message.find("mounting.q_humerus_imu: missing"), std::string::npos)
        << r.error().message;
  }
  {
    auto r = readout_io::parse_calibration(
        edited(text, "q_humerus_imu", "q_humerus_imu = \"identity\""), "cal.toml");
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().code, ErrorCode::parse);
  }
  {
    auto r = readout_io::parse_calibration(
        edited(text, "heading_source", "heading_source = \"compass\""), "cal.toml");
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().code, ErrorCode::not_found);
    EXPECT_NE(r.error().message.find("calibration.heading_source"), std::string::npos);
  }
  {
    auto r = readout_io::parse_calibration(edited(text, "format", "format = 2"), "cal.toml");
    ASSERT_FALSE(r.has_value());
    EXPECT_NE(r.error().message.find("unsupported format 2"), std::string::npos);
  }
  {
    auto r = readout_io::parse_calibration(edited(text, "samples", "sample = 3"), "cal.toml");
    ASSERT_FALSE(r.has_value());
    EXPECT_NE(r.error().message.find("unknown key"), std::string::npos) << r.error().message;
  }
  {
    auto r = readout_io::parse_calibration(edited(text, "t_end_s", "t_end_s = = 3"), "cal.toml");
    ASSERT_FALSE(r.has_value());
    EXPECT_NE(r.error().message.find("cal.toml:" + std::to_string(line_of(text, "t_end_s"))),
              std::string::npos)
        << r.error().message;
  }
}

// --- recordings --------------------------------------------------------------

readout_io::RecordingRow row(int i, bool thorax, bool raw, bool mag, bool angles) {
  readout_io::RecordingRow r;
  r.t_s = 0.005 * i + 1.0 / 3.0;
  r.q_world_imu = axis_angle_deg(Eigen::Vector3d(1, 2, 3), 0.7 * i + 0.123456789);
  if (thorax) {
    r.q_world_thorax_imu = axis_angle_deg(Eigen::Vector3d(0, 1, 0), -0.1 * i);
  }
  if (raw) {
    RawImuSample s;
    s.accel_mps2 = Eigen::Vector3d(0.1 * i, 9.80665, -1.0 / 7.0);
    s.gyro_rad_s = Eigen::Vector3d(1e-5, -2.5, 3.25);
    if (mag) {
      s.mag_uT = Eigen::Vector3d(25.0, -43.30127018922193, 0.5);
    }
    r.raw = s;
  }
  if (angles) {
    r.angles = readout_io::RecordedAngles{0.1, 0.2, -0.3, 0.2, -0.2};
  }
  return r;
}

void expect_same_row(const readout_io::RecordingRow& a, const readout_io::RecordingRow& b) {
  EXPECT_EQ(a.t_s, b.t_s);
  EXPECT_EQ(a.q_world_imu.wxyz(), b.q_world_imu.wxyz());
  ASSERT_EQ(a.q_world_thorax_imu.has_value(), b.q_world_thorax_imu.has_value());
  if (a.q_world_thorax_imu) {
    EXPECT_EQ(a.q_world_thorax_imu->wxyz(), b.q_world_thorax_imu->wxyz());
  }
  ASSERT_EQ(a.raw.has_value(), b.raw.has_value());
  if (a.raw) {
    EXPECT_EQ(a.raw->accel_mps2, b.raw->accel_mps2);
    EXPECT_EQ(a.raw->gyro_rad_s, b.raw->gyro_rad_s);
    ASSERT_EQ(a.raw->mag_uT.has_value(), b.raw->mag_uT.has_value());
    if (a.raw->mag_uT) {
      EXPECT_EQ(*a.raw->mag_uT, *b.raw->mag_uT);
    }
  }
  ASSERT_EQ(a.angles.has_value(), b.angles.has_value());
  if (a.angles) {
    EXPECT_NEAR(a.angles->plane_rad, b.angles->plane_rad, 1e-15);
    EXPECT_NEAR(a.angles->spin_rad, b.angles->spin_rad, 1e-15);
  }
}

readout_io::RecordingHeader header() {
  readout_io::RecordingHeader h;
  h.created_utc = "2025-01-31T12:00:00Z";
  h.source = "simulated rig";
  h.calibration = "cal.toml";
  SensorMounting m;
  m.q_humerus_imu = axis_angle_deg(Eigen::Vector3d(1, 0, 0), 10.0);
  m.q_thorax_thorax_imu = axis_angle_deg(Eigen::Vector3d(0, 0, 1), 5.0);
  h.mounting = m;
  return h;
}

TEST(Recording, RoundTripsEveryKindOfRowToTheBit) {
  TempDir dir;
  const std::string path = dir.file("rec.csv");
  std::vector<readout_io::RecordingRow> rows;
  for (int i = 0; i < 16; ++i) {
    rows.push_back(row(i, (i & 1) != 0, (i & 2) != 0, (i & 4) != 0, (i & 8) != 0));
  }
  {
    auto w = readout_io::RecordingWriter::create(path, header());
    ASSERT_TRUE(w.has_value()) << w.error().message;
    for (const auto& r : rows) {
      ASSERT_TRUE(w->write(r));
    }
    EXPECT_EQ(w->rows_written(), rows.size());
    ASSERT_TRUE(w->close());
  }
  auto back = readout_io::read_recording(path);
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_TRUE(back->warnings.empty());
  ASSERT_EQ(back->rows.size(), rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    SCOPED_TRACE(i);
    expect_same_row(rows[i], back->rows[i]);
  }
  EXPECT_EQ(back->header.source, "simulated rig");
  EXPECT_EQ(back->header.calibration, "cal.toml");
  ASSERT_TRUE(back->header.mounting.has_value());
  EXPECT_EQ(back->header.mounting->q_humerus_imu.wxyz(), header().mounting->q_humerus_imu.wxyz());
  ASSERT_TRUE(back->header.mounting->q_thorax_thorax_imu.has_value());
  const std::string text = slurp(path);
  EXPECT_NE(text.find("# units:"), std::string::npos);
  EXPECT_NE(text.find("# rows: flushed one by one"), std::string::npos);
}

TEST(Recording, EachRowIsInTheFileAsSoonAsItIsWritten) {
  TempDir dir;
  const std::string path = dir.file("rec.csv");
  auto w = readout_io::RecordingWriter::create(path, readout_io::RecordingHeader{});
  ASSERT_TRUE(w.has_value());
  ASSERT_TRUE(w->write(row(1, true, true, true, true)));
  ASSERT_TRUE(w->write(row(2, false, false, false, false)));
  // Read through another handle while the writer is still open.
  auto back = readout_io::read_recording(path);
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(back->rows.size(), 2U);
  EXPECT_FALSE(back->header.mounting.has_value());
  EXPECT_TRUE(back->header.calibration.empty());
}

TEST(Recording, ATruncatedLastRowIsSkippedWithAWarning) {
  TempDir dir;
  const std::string path = dir.file("rec.csv");
  {
    auto w = readout_io::RecordingWriter::create(path, header());
    ASSERT_TRUE(w.has_value());
    for (int i = 0; i < 5; ++i) {
      ASSERT_TRUE(w->write(row(i, true, true, true, true)));
    }
  }
  const std::string text = slurp(path);
  for (std::size_t cut : {std::size_t{1}, std::size_t{7}, std::size_t{40}}) {
    auto r =
        readout_io::parse_recording(std::string_view(text).substr(0, text.size() - cut), "rec.csv");
    ASSERT_TRUE(r.has_value()) << r.error().message;
    EXPECT_EQ(r->rows.size(), 4U) << "cut " << cut;
    ASSERT_EQ(r->warnings.size(), 1U);
    EXPECT_NE(r->warnings[0].find("cut short"), std::string::npos);
    EXPECT_EQ(r->warnings[0].rfind("rec.csv:", 0), 0U);
  }
}

TEST(Recording, ABadRowInTheMiddleIsAnErrorNamingLineAndColumn) {
  TempDir dir;
  const std::string path = dir.file("rec.csv");
  {
    auto w = readout_io::RecordingWriter::create(path, readout_io::RecordingHeader{});
    ASSERT_TRUE(w.has_value());
    for (int i = 0; i < 3; ++i) {
      ASSERT_TRUE(w->write(row(i, true, true, true, true)));
    }
  }
  const std::string text = slurp(path);
  // Without a mounting the header is 7 lines and the column names line 8:
  // the rows are lines 9, 10, 11.
  ASSERT_EQ(text.substr(line_start(text, 8), 4), "t_s,");
  std::string bad = text;
  const std::size_t w_field = bad.find(',', line_start(text, 10)) + 1;  // q_world_imu_w
  bad.replace(w_field, 3, "x.y");
  auto r = readout_io::parse_recording(bad, "rec.csv");
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("rec.csv:10: column q_world_imu_w"), std::string::npos)
      << r.error().message;

  // A group given in part: row 1's q_world_thorax_imu_w emptied.
  std::string partial = text;
  std::size_t field = line_start(text, 9);
  for (int k = 0; k < 5; ++k) {
    field = partial.find(',', field) + 1;
  }
  partial.erase(field, partial.find(',', field) - field);
  auto p = readout_io::parse_recording(partial, "rec.csv");
  ASSERT_FALSE(p.has_value());
  EXPECT_NE(p.error().message.find("column q_world_thorax_imu_w: empty while the rest"),
            std::string::npos)
      << p.error().message;
}

TEST(Recording, NotARecordingIsRefused) {
  auto a = readout_io::parse_recording("t_s,x\n1,2\n", "a.csv");
  ASSERT_FALSE(a.has_value());
  EXPECT_NE(a.error().message.find("a.csv:1: not a swingspin recording"), std::string::npos);
  auto b = readout_io::parse_recording("# swingspin recording 9\n", "b.csv");
  ASSERT_FALSE(b.has_value());
  EXPECT_NE(b.error().message.find("unsupported recording format"), std::string::npos);
  auto c = readout_io::parse_recording("# swingspin recording 1\nt_s,a,b\n", "c.csv");
  ASSERT_FALSE(c.has_value());
  EXPECT_NE(c.error().message.find("c.csv:2: the column names"), std::string::npos);
}

TEST(Recording, ARowWithANonFiniteValueIsNotWritten) {
  TempDir dir;
  auto w = readout_io::RecordingWriter::create(dir.file("rec.csv"), readout_io::RecordingHeader{});
  ASSERT_TRUE(w.has_value());
  auto r = row(0, false, true, false, false);
  r.raw->gyro_rad_s.x() = std::nan("");
  const Status s = w->write(r);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::out_of_range);
  EXPECT_EQ(w->rows_written(), 0U);
}

// Found by fuzz.recording (tests/fuzz/regressions/recording): a time too
// large for the number buffer was read past its end. The motion file
// writes it whole, digit for digit as printf does.
TEST(MotionFile, ATimeTooLargeForTheBufferIsWrittenWhole) {
  AnatomicalReadout r = anatomical_readout(Rotation::identity());
  r.t_s = 1e90;
  const std::string mot = readout_io::motion_file({r}, "huge");
  char expected[200];
  std::snprintf(expected, sizeof expected, "%.6f", 1e90);
  EXPECT_NE(mot.find(expected), std::string::npos) << mot;
  EXPECT_GT(std::string(expected).size(), 64U) << "the case is beyond the 64-byte buffer";
}

// The model's columns (mirror --record): the student's rows as before and
// the model's pose read back to the bit, empty where a row has none; an
// older reader's 23 columns still read; a model's pose in a file without
// its columns is refused, nothing written; a model group given in part is
// an error naming the line and the column.
TEST(Recording, TheModelsColumnsRoundTripToTheBit) {
  TempDir dir;
  const std::string path = dir.file("mirror.csv");
  readout_io::RecordingHeader h = header();
  h.model_columns = true;
  std::vector<readout_io::RecordingRow> rows;
  for (int i = 0; i < 6; ++i) {
    readout_io::RecordingRow r = row(i, (i & 1) != 0, (i & 2) != 0, false, true);
    if (i != 3) {
      r.q_thorax_humerus_model = axis_angle_deg(Eigen::Vector3d(1, -1, 2), 7.5 * i + 0.1);
    }
    rows.push_back(r);
  }
  {
    auto w = readout_io::RecordingWriter::create(path, h);
    ASSERT_TRUE(w.has_value()) << w.error().message;
    for (const auto& r : rows) {
      ASSERT_TRUE(w->write(r));
    }
    ASSERT_TRUE(w->close());
  }
  auto back = readout_io::read_recording(path);
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_TRUE(back->header.model_columns);
  ASSERT_EQ(back->rows.size(), rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    SCOPED_TRACE(i);
    expect_same_row(rows[i], back->rows[i]);
    ASSERT_EQ(back->rows[i].q_thorax_humerus_model.has_value(), i != 3);
    if (i != 3) {
      expect_same_rotation_bits(*rows[i].q_thorax_humerus_model,
                                *back->rows[i].q_thorax_humerus_model);
    }
  }
  const std::string text = slurp(path);
  EXPECT_NE(text.find(",spin_deg,model_q_thorax_humerus_w,model_q_thorax_humerus_x,"
                      "model_q_thorax_humerus_y,model_q_thorax_humerus_z\n"),
            std::string::npos);

  // The model group given in part: the first row's z emptied.
  const std::size_t first_row = text.find('\n', text.find(",model_q_thorax_humerus_z")) + 1;
  const std::size_t row_end = text.find('\n', first_row);
  const std::size_t last_comma = text.rfind(',', row_end);
  std::string partial = text;
  partial.erase(last_comma + 1, row_end - last_comma - 1);
  auto p = readout_io::parse_recording(partial, "mirror.csv");
  ASSERT_FALSE(p.has_value());
  EXPECT_NE(p.error().message.find("column model_q_thorax_humerus_z: empty while the rest"),
            std::string::npos)
      << p.error().message;

  // Without the model's columns: such a row is refused, and 23 fields read.
  const std::string plain = dir.file("plain.csv");
  auto w = readout_io::RecordingWriter::create(plain, header());
  ASSERT_TRUE(w.has_value());
  auto refused = w->write(rows[0]);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, ErrorCode::out_of_range);
  EXPECT_EQ(w->rows_written(), 0U);
  ASSERT_TRUE(w->write(rows[3]));
  ASSERT_TRUE(w->close());
  auto plain_back = readout_io::read_recording(plain);
  ASSERT_TRUE(plain_back.has_value()) << plain_back.error().message;
  EXPECT_FALSE(plain_back->header.model_columns);
  ASSERT_EQ(plain_back->rows.size(), 1U);
  EXPECT_FALSE(plain_back->rows[0].q_thorax_humerus_model.has_value());
}

}  // namespace
}  // namespace swingspin::readout_test
