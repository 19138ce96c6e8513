// Every file the program writes reads back as what was written, over
// seeded random content: calibration files (format_calibration ->
// parse_calibration), recordings (RecordingWriter -> read_recording), BNO055
// calibration profiles (format_calibration_file -> parse_calibration_file)
// and rig files edited by `jog` (edit_servo_calibration -> parse_rig). The
// expectations are the written values themselves (numbers to the bit,
// angles written in degrees to rounding), and for the text fields what the
// format documents: a calibration's pose name any string (TOML escapes;
// bytes that are not UTF-8 become U+FFFD), a recording header's value one
// line (control characters become U+FFFD, the ends' blanks go). Sequences
// are never written by the program, so they have no round trip.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "swingspin/core/angles.hpp"
#include "swingspin/drivers/bno055.hpp"
#include "swingspin/readout_io/calibration_file.hpp"
#include "swingspin/readout_io/recording.hpp"
#include "swingspin/rigfile/rig_edit.hpp"
#include "swingspin/rigfile/rigfile.hpp"
#include "temp_dir.hpp"

#ifndef SWINGSPIN_TEST_RIGS_DIR
#error "SWINGSPIN_TEST_RIGS_DIR must name the source tree's rigs/ folder"
#endif

namespace swingspin {
namespace {

using ::testing::HasSubstr;

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class Random {
 public:
  explicit Random(std::uint64_t seed) : rng_(seed) {}
  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng_);
  }
  int pick(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  bool coin() { return pick(0, 1) == 1; }
  /// A finite double of any magnitude and sign, now and then a special
  /// one (zero, -0, the extremes, a subnormal).
  double any_finite() {
    switch (pick(0, 9)) {
      case 0:
        return 0.0;
      case 1:
        return -0.0;
      case 2:
        return std::numeric_limits<double>::max() * (coin() ? 1.0 : -1.0);
      case 3:
        return std::numeric_limits<double>::denorm_min();
      default:
        return (coin() ? 1.0 : -1.0) * std::pow(10.0, uniform(-300.0, 300.0));
    }
  }
  /// An angle that is finite in degrees too.
  double angle_rad() { return coin() ? uniform(-10.0, 10.0) : any_finite() * 1e-3; }
  Rotation rotation() {
    const Eigen::Vector4d v(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
    if (v.norm() < 1e-3) {
      return Rotation::identity();
    }
    const Eigen::Vector4d u = v.normalized();
    return Rotation::from_unit(Eigen::Quaterniond(u[0], u[1], u[2], u[3]));
  }
  Eigen::Vector3d unit_vector() {
    for (;;) {
      const Eigen::Vector3d v(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
      if (v.norm() > 1e-3) {
        return v.normalized();
      }
    }
  }
  Eigen::Vector3d vector() { return {any_finite(), any_finite(), any_finite()}; }
  /// Text of code points: ASCII (controls, quotes, backslashes among them),
  /// DEL, Latin-1, CJK, an emoji.
  std::string text(int max_length) {
    std::string out;
    for (int i = 0, n = pick(0, max_length); i < n; ++i) {
      const int kind = pick(0, 9);
      std::uint32_t cp = 0;
      if (kind < 5) {
        cp = static_cast<std::uint32_t>(pick(0x20, 0x7E));
      } else if (kind == 5) {
        cp = static_cast<std::uint32_t>(pick(0x00, 0x1F));
      } else if (kind == 6) {
        const std::array<std::uint32_t, 4> specials = {'"', '\\', 0x7F, ' '};
        cp = specials[static_cast<std::size_t>(pick(0, 3))];
      } else if (kind == 7) {
        cp = static_cast<std::uint32_t>(pick(0xA0, 0xFF));
      } else if (kind == 8) {
        cp = static_cast<std::uint32_t>(pick(0x4E00, 0x9FFF));
      } else {
        cp = 0x1F9B4;  // a bone
      }
      append_utf8(out, cp);
    }
    return out;
  }
  static void append_utf8(std::string& out, std::uint32_t cp) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }

 private:
  std::mt19937_64 rng_;
};

void expect_same_rotation(const Rotation& a, const Rotation& b, const std::string& what) {
  EXPECT_EQ(a.wxyz(), b.wxyz()) << what;
}

/// Radians written as degrees and read back: equal to rounding (a few ulp).
void expect_angle(double written, double read, const std::string& what) {
  EXPECT_NEAR(read, written, 4.0 * std::numeric_limits<double>::epsilon() * std::abs(written))
      << what;
}

/// A folder of its own for each test, removed after it.
class TempDir : public file_formats_test::TempDir {
 public:
  TempDir() : file_formats_test::TempDir("swingspin_roundtrip_") {}
};

// --- calibration files -------------------------------------------------------

SegmentCalibration random_calibration(Random& rnd) {
  SegmentCalibration c;
  c.mounting.q_humerus_imu = rnd.rotation();
  if (rnd.coin()) {
    c.mounting.q_thorax_thorax_imu = rnd.rotation();
    c.q_world_thorax_imu_static = rnd.rotation();
    if (rnd.coin()) {
      c.quality.thorax_rms_deviation_rad = rnd.angle_rad();
    }
    if (rnd.coin()) {
      c.quality.thorax_max_deviation_rad = rnd.angle_rad();
    }
  }
  c.mounting.q_world_thorax = rnd.rotation();
  c.mounting.q_thorax_humerus_reference = rnd.rotation();
  c.heading_source = static_cast<HeadingSource>(rnd.pick(1, 3));
  c.up_world = rnd.unit_vector();
  c.pose_name = rnd.text(40);
  c.t_start_s = rnd.any_finite();
  c.t_end_s = rnd.any_finite();
  c.q_world_imu_static = rnd.rotation();
  c.quality.static_samples = static_cast<std::size_t>(rnd.pick(0, 1 << 30))
                             << static_cast<unsigned>(rnd.pick(0, 32));
  c.quality.static_duration_s = rnd.any_finite();
  c.quality.static_rms_deviation_rad = rnd.angle_rad();
  c.quality.static_max_deviation_rad = rnd.angle_rad();
  if (c.heading_source == HeadingSource::flexion_axis || rnd.coin()) {
    FlexionFit f;
    f.axis_imu = rnd.unit_vector();
    f.samples = static_cast<std::size_t>(rnd.pick(0, 1 << 30));
    f.range_rad = rnd.angle_rad();
    f.axis_residual_rms_rad = rnd.angle_rad();
    f.axis_tilt_rad = rnd.angle_rad();
    f.heading_change_rad = rnd.angle_rad();
    c.quality.flexion = f;
  }
  return c;
}

void expect_same_calibration(const SegmentCalibration& a, const SegmentCalibration& b,
                             const std::string& where) {
  expect_same_rotation(a.mounting.q_humerus_imu, b.mounting.q_humerus_imu,
                       where + " q_humerus_imu");
  ASSERT_EQ(a.mounting.q_thorax_thorax_imu.has_value(), b.mounting.q_thorax_thorax_imu.has_value())
      << where;
  if (a.mounting.q_thorax_thorax_imu) {
    expect_same_rotation(*a.mounting.q_thorax_thorax_imu, *b.mounting.q_thorax_thorax_imu,
                         where + " q_thorax_thorax_imu");
    expect_same_rotation(*a.q_world_thorax_imu_static, *b.q_world_thorax_imu_static,
                         where + " q_world_thorax_imu");
  }
  expect_same_rotation(a.mounting.q_world_thorax, b.mounting.q_world_thorax, where);
  expect_same_rotation(a.mounting.q_thorax_humerus_reference, b.mounting.q_thorax_humerus_reference,
                       where);
  expect_same_rotation(a.q_world_imu_static, b.q_world_imu_static, where);
  EXPECT_EQ(a.heading_source, b.heading_source) << where;
  // up_world is normalised on reading: a unit vector to rounding.
  EXPECT_LE((a.up_world - b.up_world).norm(), 4e-16) << where;
  EXPECT_EQ(a.pose_name, b.pose_name) << where;
  EXPECT_EQ(a.t_start_s, b.t_start_s) << where;
  EXPECT_EQ(a.t_end_s, b.t_end_s) << where;
  EXPECT_EQ(a.quality.static_samples, b.quality.static_samples) << where;
  EXPECT_EQ(a.quality.static_duration_s, b.quality.static_duration_s) << where;
  expect_angle(a.quality.static_rms_deviation_rad, b.quality.static_rms_deviation_rad, where);
  expect_angle(a.quality.static_max_deviation_rad, b.quality.static_max_deviation_rad, where);
  ASSERT_EQ(a.quality.thorax_rms_deviation_rad.has_value(),
            b.quality.thorax_rms_deviation_rad.has_value())
      << where;
  if (a.quality.thorax_rms_deviation_rad) {
    expect_angle(*a.quality.thorax_rms_deviation_rad, *b.quality.thorax_rms_deviation_rad, where);
  }
  ASSERT_EQ(a.quality.thorax_max_deviation_rad.has_value(),
            b.quality.thorax_max_deviation_rad.has_value())
      << where;
  if (a.quality.thorax_max_deviation_rad) {
    expect_angle(*a.quality.thorax_max_deviation_rad, *b.quality.thorax_max_deviation_rad, where);
  }
  ASSERT_EQ(a.quality.flexion.has_value(), b.quality.flexion.has_value()) << where;
  if (a.quality.flexion) {
    const FlexionFit& fa = *a.quality.flexion;
    const FlexionFit& fb = *b.quality.flexion;
    EXPECT_LE((fa.axis_imu - fb.axis_imu).norm(), 4e-16) << where;
    EXPECT_EQ(fa.samples, fb.samples) << where;
    expect_angle(fa.range_rad, fb.range_rad, where);
    expect_angle(fa.axis_residual_rms_rad, fb.axis_residual_rms_rad, where);
    expect_angle(fa.axis_tilt_rad, fb.axis_tilt_rad, where);
    expect_angle(fa.heading_change_rad, fb.heading_change_rad, where);
  }
}

TEST(CalibrationFileRoundTrip, APoseNameWithALineBreakIsWrittenEscaped) {
  // The file: it loads; written back, it must load again.
  const std::string text = readout_io::format_calibration(SegmentCalibration{}, "t");
  const std::size_t at = text.find("pose = ");
  ASSERT_NE(at, std::string::npos);
  std::string with_break = text;
  with_break.replace(at, text.find('\n', at) - at, "pose = \"a\\nb\"");
  auto loaded = readout_io::parse_calibration(with_break, "in.toml");
  ASSERT_TRUE(loaded) << loaded.error().message;
  ASSERT_EQ(loaded->calibration.pose_name, "a\nb");
  const std::string written = readout_io::format_calibration(loaded->calibration, "t");
  EXPECT_THAT(written, HasSubstr("pose = \"a\\u000Ab\"\n"));
  auto again = readout_io::parse_calibration(written, "out.toml");
  ASSERT_TRUE(again) << again.error().message << "\n" << written;
  EXPECT_EQ(again->calibration.pose_name, "a\nb");
}

TEST(CalibrationFileRoundTrip, RandomCalibrationsReadBackAsWritten) {
  Random rnd(0x43414c49u);  // "CALI"
  for (int c = 0; c < 2000; ++c) {
    const SegmentCalibration written = random_calibration(rnd);
    const std::string created = rnd.text(12);
    const std::string where = "case " + std::to_string(c);
    const std::string text = readout_io::format_calibration(written, created);
    auto read = readout_io::parse_calibration(text, "cal.toml");
    ASSERT_TRUE(read) << where << ": " << read.error().message << "\n" << text;
    EXPECT_EQ(read->created_utc, created) << where;
    expect_same_calibration(written, read->calibration, where);
    // Written again, the file is the same text (nothing drifts).
    const std::string again = readout_io::format_calibration(read->calibration, read->created_utc);
    auto reread = readout_io::parse_calibration(again, "cal2.toml");
    ASSERT_TRUE(reread) << where;
    expect_same_calibration(read->calibration, reread->calibration, where + " again");
    if (HasFailure()) {
      return;
    }
  }
}

TEST(CalibrationFileRoundTrip, BytesThatAreNotUtf8BecomeTheReplacementCharacter) {
  SegmentCalibration c;
  // A stray continuation byte, a lead byte cut short, an overlong '/', a
  // surrogate, a code point above U+10FFFF, a byte never in UTF-8.
  c.pose_name = std::string("a\x80") + "b\xC3" + "c\xC0\xAF" + "d\xED\xA0\x80" +
                "e\xF4\x90\x80\x80" + "f\xFF" + "g\xC3\xA9";
  auto read = readout_io::parse_calibration(readout_io::format_calibration(c, ""), "cal.toml");
  ASSERT_TRUE(read) << read.error().message;
  const std::string r = "\xEF\xBF\xBD";
  EXPECT_EQ(read->calibration.pose_name, "a" + r + "b" + r + "c" + r + r + "d" + r + r + r + "e" +
                                             r + r + r + r + "f" + r + "g\xC3\xA9");
}

// --- recordings ----------------------------------------------------------------

/// The header value as the format documents it: control characters as
/// U+FFFD, the blanks at the ends dropped.
std::string one_line(const std::string& s) {
  std::string out;
  for (const char ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    out += u < 0x20U || u == 0x7FU ? std::string("\xEF\xBF\xBD") : std::string(1, ch);
  }
  const auto first = out.find_first_not_of(' ');
  if (first == std::string::npos) {
    return "";
  }
  return out.substr(first, out.find_last_not_of(' ') - first + 1);
}

TEST(RecordingRoundTrip, RandomRecordingsReadBackAsWritten) {
  const TempDir dir;
  Random rnd(0x5245434fu);  // "RECO"
  for (int c = 0; c < 200; ++c) {
    const std::string where = "case " + std::to_string(c);
    readout_io::RecordingHeader header;
    header.created_utc = rnd.text(20);
    header.source = rnd.text(30);
    header.calibration = rnd.coin() ? rnd.text(30) : "";
    if (rnd.coin()) {
      SensorMounting m;
      m.q_humerus_imu = rnd.rotation();
      m.q_world_thorax = rnd.rotation();
      m.q_thorax_humerus_reference = rnd.rotation();
      if (rnd.coin()) {
        m.q_thorax_thorax_imu = rnd.rotation();
      }
      header.mounting = m;
    }
    std::vector<readout_io::RecordingRow> rows(static_cast<std::size_t>(rnd.pick(0, 30)));
    for (readout_io::RecordingRow& row : rows) {
      row.t_s = rnd.any_finite();
      row.q_world_imu = rnd.rotation();
      if (rnd.coin()) {
        row.q_world_thorax_imu = rnd.rotation();
      }
      if (rnd.coin()) {
        RawImuSample raw;
        raw.accel_mps2 = rnd.vector();
        raw.gyro_rad_s = rnd.vector();
        if (rnd.coin()) {
          raw.mag_uT = rnd.vector();
        }
        row.raw = raw;
      }
      if (rnd.coin()) {
        row.angles = readout_io::RecordedAngles{rnd.angle_rad(), rnd.angle_rad(), rnd.angle_rad(),
                                                rnd.angle_rad(), rnd.angle_rad()};
      }
    }
    const std::string path = dir.path(std::to_string(c).append(".csv"));
    {
      auto writer = readout_io::RecordingWriter::create(path, header);
      ASSERT_TRUE(writer) << writer.error().message;
      for (const auto& row : rows) {
        ASSERT_TRUE(writer->write(row)) << where;
      }
      ASSERT_TRUE(writer->close());
    }
    auto read = readout_io::read_recording(path);
    ASSERT_TRUE(read) << where << ": " << read.error().message << "\n" << read_text(path);
    EXPECT_TRUE(read->warnings.empty()) << where;
    EXPECT_EQ(read->header.created_utc, one_line(header.created_utc)) << where;
    EXPECT_EQ(read->header.source, one_line(header.source)) << where;
    // "none" is how an uncalibrated readout says so.
    const std::string calibration = one_line(header.calibration);
    EXPECT_EQ(read->header.calibration, calibration == "none" ? "" : calibration) << where;
    ASSERT_EQ(read->header.mounting.has_value(), header.mounting.has_value()) << where;
    if (header.mounting) {
      expect_same_rotation(read->header.mounting->q_humerus_imu, header.mounting->q_humerus_imu,
                           where);
      expect_same_rotation(read->header.mounting->q_world_thorax, header.mounting->q_world_thorax,
                           where);
      expect_same_rotation(read->header.mounting->q_thorax_humerus_reference,
                           header.mounting->q_thorax_humerus_reference, where);
      ASSERT_EQ(read->header.mounting->q_thorax_thorax_imu.has_value(),
                header.mounting->q_thorax_thorax_imu.has_value());
      if (header.mounting->q_thorax_thorax_imu) {
        expect_same_rotation(*read->header.mounting->q_thorax_thorax_imu,
                             *header.mounting->q_thorax_thorax_imu, where);
      }
    }
    ASSERT_EQ(read->rows.size(), rows.size()) << where;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      const auto& a = rows[k];
      const auto& b = read->rows[k];
      const std::string at = where + " row " + std::to_string(k);
      EXPECT_EQ(b.t_s, a.t_s) << at;
      expect_same_rotation(b.q_world_imu, a.q_world_imu, at);
      ASSERT_EQ(b.q_world_thorax_imu.has_value(), a.q_world_thorax_imu.has_value()) << at;
      if (a.q_world_thorax_imu) {
        expect_same_rotation(*b.q_world_thorax_imu, *a.q_world_thorax_imu, at);
      }
      ASSERT_EQ(b.raw.has_value(), a.raw.has_value()) << at;
      if (a.raw) {
        EXPECT_EQ(b.raw->accel_mps2, a.raw->accel_mps2) << at;
        EXPECT_EQ(b.raw->gyro_rad_s, a.raw->gyro_rad_s) << at;
        ASSERT_EQ(b.raw->mag_uT.has_value(), a.raw->mag_uT.has_value()) << at;
        if (a.raw->mag_uT) {
          EXPECT_EQ(*b.raw->mag_uT, *a.raw->mag_uT) << at;
        }
      }
      ASSERT_EQ(b.angles.has_value(), a.angles.has_value()) << at;
      if (a.angles) {
        expect_angle(a.angles->plane_rad, b.angles->plane_rad, at);
        expect_angle(a.angles->elevation_rad, b.angles->elevation_rad, at);
        expect_angle(a.angles->axial_rad, b.angles->axial_rad, at);
        expect_angle(a.angles->swing_rad, b.angles->swing_rad, at);
        expect_angle(a.angles->spin_rad, b.angles->spin_rad, at);
      }
    }
    if (HasFailure()) {
      return;
    }
  }
}

TEST(RecordingRoundTrip, AnAngleThatIsNotFiniteInDegreesIsNotWritten) {
  const TempDir dir;
  auto writer = readout_io::RecordingWriter::create(dir.path("r.csv"), {});
  ASSERT_TRUE(writer);
  readout_io::RecordingRow row;
  row.angles = readout_io::RecordedAngles{};
  row.angles->spin_rad = 1e307;  // 5.7e308 deg: inf
  auto s = writer->write(row);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::out_of_range);
  EXPECT_EQ(writer->rows_written(), 0U);
}

// --- BNO055 calibration profiles -----------------------------------------------

TEST(Bno055ProfileRoundTrip, RandomProfilesReadBackAsWritten) {
  Random rnd(0x424e4f35u);  // "BNO5"
  const auto i16 = [&] {
    return static_cast<std::int16_t>(rnd.pick(std::numeric_limits<std::int16_t>::min(),
                                              std::numeric_limits<std::int16_t>::max()));
  };
  for (int c = 0; c < 2000; ++c) {
    drivers::bno055::CalibrationProfile p;
    for (auto* a : {&p.acc_offset, &p.mag_offset, &p.gyr_offset}) {
      for (std::int16_t& v : *a) {
        v = i16();
      }
    }
    p.acc_radius = i16();
    p.mag_radius = i16();
    std::optional<drivers::bno055::CalibrationStatus> status;
    if (rnd.coin()) {
      status = drivers::bno055::CalibrationStatus{
          static_cast<std::uint8_t>(rnd.pick(0, 3)), static_cast<std::uint8_t>(rnd.pick(0, 3)),
          static_cast<std::uint8_t>(rnd.pick(0, 3)), static_cast<std::uint8_t>(rnd.pick(0, 3))};
    }
    const std::string text = drivers::bno055::format_calibration_file(p, status);
    auto read = drivers::bno055::parse_calibration_file(text, "p.txt");
    ASSERT_TRUE(read) << "case " << c << ": " << read.error().message << "\n" << text;
    ASSERT_EQ(*read, p) << "case " << c << "\n" << text;
  }
}

// --- rig files edited by jog ---------------------------------------------------

/// The zeros for which joint `j`'s limits still map inside its servo range
/// with `direction`: [lo, hi], empty when lo > hi.
std::pair<double, double> feasible_zeros(const JointSpec& j, int direction) {
  const double per_deg = j.servo.units_per_rad * deg_to_rad(1.0);
  const double a = direction * per_deg * rad_to_deg(j.min_rad);
  const double b = direction * per_deg * rad_to_deg(j.max_rad);
  return {j.servo.min_units - std::min(a, b), j.servo.max_units - std::max(a, b)};
}

void expect_same_rig_except_servo(const RigDescription& a, const RigDescription& b,
                                  std::size_t edited, const std::string& where) {
  EXPECT_EQ(a.name, b.name) << where;
  EXPECT_EQ(a.humerus_length_m, b.humerus_length_m) << where;
  EXPECT_EQ(a.q_thorax_humerus_zero.wxyz(), b.q_thorax_humerus_zero.wxyz()) << where;
  EXPECT_EQ(a.q_humerus_imu.wxyz(), b.q_humerus_imu.wxyz()) << where;
  for (std::size_t i = 0; i < 3; ++i) {
    const JointSpec& ja = a.joints[i];
    const JointSpec& jb = b.joints[i];
    EXPECT_EQ(ja.name, jb.name) << where;
    EXPECT_EQ(ja.axis_thorax, jb.axis_thorax) << where;
    EXPECT_EQ(ja.min_rad, jb.min_rad) << where;
    EXPECT_EQ(ja.max_rad, jb.max_rad) << where;
    EXPECT_EQ(ja.max_speed_rad_s, jb.max_speed_rad_s) << where;
    EXPECT_EQ(ja.max_accel_rad_s2, jb.max_accel_rad_s2) << where;
    EXPECT_EQ(ja.servo.units_per_rad, jb.servo.units_per_rad) << where;
    EXPECT_EQ(ja.servo.min_units, jb.servo.min_units) << where;
    EXPECT_EQ(ja.servo.max_units, jb.servo.max_units) << where;
    if (i != edited) {
      EXPECT_EQ(ja.servo.zero_units, jb.servo.zero_units) << where << " joint " << i + 1;
      EXPECT_EQ(ja.servo.direction, jb.servo.direction) << where << " joint " << i + 1;
    }
  }
}

/// "gimbal_yxy" for "gimbal_yxy.toml", as a test name.
std::string rig_name(const ::testing::TestParamInfo<const char*>& param) {
  const std::string file(param.param);
  return file.substr(0, file.find('.'));
}

class RigEditRoundTrip : public ::testing::TestWithParam<const char*> {};

TEST_P(RigEditRoundTrip, RandomServoCalibrationsReadBackToTheBit) {
  const std::string text = read_text(std::string(SWINGSPIN_TEST_RIGS_DIR) + "/" + GetParam());
  auto original = rigfile::parse_rig(text, GetParam());
  ASSERT_TRUE(original) << original.error().message;
  // A decoy: a table header and the two keys inside a multi-line string,
  // which a line-based editor would take for a joint's.
  const std::string decoy = "[[joint]]\n[joint.servo]\nzero = 1\ndirection = 1\n";
  std::string decoyed = text;
  const std::size_t rig_header = decoyed.find("[rig]\n");
  ASSERT_NE(rig_header, std::string::npos);
  if (const std::size_t old = decoyed.find("\ndescription = ", rig_header);
      old != std::string::npos) {
    decoyed.erase(old + 1, decoyed.find('\n', old + 1) - old);
  }
  decoyed.insert(rig_header + 6, "description = \"\"\"\n" + decoy + "\"\"\"\n");
  auto decoyed_rig = rigfile::parse_rig(decoyed, GetParam());
  ASSERT_TRUE(decoyed_rig) << decoyed_rig.error().message;
  Random rnd(0x4a4f4721u);  // "JOG!"
  int edits = 0;
  for (int c = 0; c < 400; ++c) {
    const std::string& base = c % 2 == 0 ? text : decoyed;
    const auto joint = static_cast<std::size_t>(rnd.pick(0, 2));
    const int direction = rnd.coin() ? 1 : -1;
    const auto [lo, hi] = feasible_zeros(original->joints[joint], direction);
    if (lo > hi) {
      continue;
    }
    // Any double in range, and now and then a whole number or an end.
    double zero = rnd.uniform(lo, hi);
    const int kind = rnd.pick(0, 5);
    if (kind == 0) {
      zero = std::clamp(std::round(zero), lo, hi);
    } else if (kind == 1) {
      zero = rnd.coin() ? lo : hi;
    }
    const std::string where = std::string(GetParam()) + " case " + std::to_string(c) + " joint " +
                              std::to_string(joint + 1) + " zero " + std::to_string(zero);
    auto edited = rigfile::edit_servo_calibration(base, GetParam(), joint,
                                                  rigfile::ServoCalibration{zero, direction});
    ASSERT_TRUE(edited) << where << ": " << edited.error().message;
    auto rig = rigfile::parse_rig(*edited, GetParam());
    ASSERT_TRUE(rig) << where << ": " << rig.error().message;
    EXPECT_EQ(rig->joints[joint].servo.zero_units, zero) << where;
    EXPECT_EQ(rig->joints[joint].servo.direction, direction) << where;
    expect_same_rig_except_servo(*original, *rig, joint, where);
    if (c % 2 == 1) {
      EXPECT_NE(edited->find(decoy), std::string::npos)
          << where << ": the decoy inside the string was edited";
    }
    ++edits;
    if (HasFailure()) {
      return;
    }
  }
  EXPECT_GT(edits, 100);
}

INSTANTIATE_TEST_SUITE_P(ShippedRigs, RigEditRoundTrip,
                         ::testing::Values("gimbal_yxy.toml", "gimbal_yxy_maestro.toml",
                                           "gimbal_yxy_dynamixel.toml",
                                           "flexion_abduction_zxy.toml"),
                         rig_name);

}  // namespace
}  // namespace swingspin
