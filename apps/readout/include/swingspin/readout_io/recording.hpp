// Recordings: every sample of a readout session as CSV, for `swingspin
// readout --record FILE` and `swingspin replay FILE`.
//
// The file (format 1): header lines starting with "# ", then one line of
// column names, then one row per sample.
//
//   # swingspin recording 1
//   # created_utc: 2025-01-31T12:00:00Z
//   # source: simulated rig
//   # calibration: cal.toml            (or "none": the readout was uncalibrated)
//   # mounting.q_humerus_imu: w x y z  (the mounting the readout used; these four
//   # mounting.q_world_thorax: w x y z  lines are written when it had one, and
//   # mounting.q_thorax_thorax_imu: w x y z     replay uses them)
//   # mounting.q_thorax_humerus_reference: w x y z
//   # units: t_s s; q_* unit quaternion w,x,y,z (sensor -> world); accel m/s^2, gyro rad/s,
//   #   mag uT (raw humerus sensor, sensor axes); *_deg the readout in degrees
//   # rows: flushed one by one
//   t_s,q_world_imu_w,q_world_imu_x,...,spin_deg
//
// Columns, in this order (kRecordingColumns): t_s; q_world_imu_w..z (the
// humerus sensor); q_world_thorax_imu_w..z (the sternum sensor); accel_x..z,
// gyro_x..z, mag_x..z (the raw humerus sample, when the orientation came
// from the AHRS); plane_deg, elevation_deg, axial_deg, swing_deg, spin_deg
// (the readout, as displayed). A group that a sample lacks is left empty
// (all its fields, never some).
//
// The model's columns (RecordingHeader::model_columns, `swingspin mirror
// --record`): four more at the end of each row, model_q_thorax_humerus_w..z
// (kModelColumns), the model's pose when the sample arrived (measured, or
// the last command on hobby servos); empty in a row without it. A reader
// takes the column names line as it comes: the 23 names, or the 23 and the
// model's 4 (still format 1: older files read as before).
//
// Durability: the writer flushes each row to the operating system as it is
// written (one write per row, about 250 bytes; at 200 Hz about 50 kB/s), so
// a killed program loses at most the row being written. It does not fsync.
// The reader therefore takes a last line without its newline as a row cut
// short: it is skipped with a warning, never an error (even when it happens
// to parse). Any other bad row is an error naming file:line and the column.
//
// Header values (created_utc, source, calibration) are one line each: the
// writer replaces a control character in them (a line break in a path)
// with U+FFFD and drops the blanks at their ends, which the reader would
// drop, so whatever it is given, the file it writes reads back.
//
// Size: the reader refuses a file over kMaxRecordingFileBytes (256 MiB,
// about 85 minutes at 200 Hz) unread.
//
// Threading: a writer is used from one thread; nothing here is real-time
// safe (file I/O): record from the display loop, not from a control tick.
#pragma once

#include <array>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "swingspin/core/ahrs.hpp"
#include "swingspin/core/result.hpp"
#include "swingspin/core/rotation.hpp"
#include "swingspin/core/segment_calibration.hpp"

namespace swingspin::readout_io {

inline constexpr int kRecordingFormat = 1;
/// read_recording refuses larger files (out_of_range).
inline constexpr std::size_t kMaxRecordingFileBytes = std::size_t{256} << 20U;
inline constexpr std::size_t kRecordingColumnCount = 23;
extern const std::array<std::string_view, kRecordingColumnCount> kRecordingColumns;
inline constexpr std::size_t kModelColumnCount = 4;
extern const std::array<std::string_view, kModelColumnCount> kModelColumns;

/// The readout as displayed, radians (written in degrees).
struct RecordedAngles {
  double plane_rad = 0.0;
  double elevation_rad = 0.0;
  double axial_rad = 0.0;
  double swing_rad = 0.0;
  double spin_rad = 0.0;
};

struct RecordingRow {
  double t_s = 0.0;
  Rotation q_world_imu = Rotation::identity();
  std::optional<Rotation> q_world_thorax_imu;
  /// The raw sample (its t_s is not written: the row's is).
  std::optional<RawImuSample> raw;
  std::optional<RecordedAngles> angles;
  /// The model's q_thorax_humerus (files with the model's columns only).
  std::optional<Rotation> q_thorax_humerus_model = std::nullopt;
  /// The file line the row was read from (1-based); 0 for a row not read
  /// from a file. The writer ignores it.
  std::size_t line = 0;
};

struct RecordingHeader {
  std::string created_utc;
  std::string source;
  /// The calibration file used, or empty for "none".
  std::string calibration;
  /// The mounting the readout used, when calibrated.
  std::optional<SensorMounting> mounting;
  /// The rows carry the model's pose (the model's columns, mirror --record).
  bool model_columns = false;
};

class RecordingWriter {
 public:
  /// Creates the file and writes the header. io on failure, and when the
  /// file exists and `replace` is false (checked atomically: O_EXCL); with
  /// `replace` an existing file is truncated.
  static Result<RecordingWriter> create(const std::string& path, const RecordingHeader& header,
                                        bool replace = true);

  /// One row, flushed. io on a failed write; out_of_range for a row with a
  /// non-finite value, angles that are not finite in degrees, or a model's
  /// pose in a file created without the model's columns (nothing is written
  /// then).
  Status write(const RecordingRow& row);
  /// Flushes and closes (also done by the destructor, ignoring errors).
  Status close();

  [[nodiscard]] std::uint64_t rows_written() const noexcept { return rows_; }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

 private:
  struct FileCloser {
    void operator()(std::FILE* f) const noexcept;
  };
  RecordingWriter(std::string path, std::FILE* file) noexcept;

  std::string path_;
  std::unique_ptr<std::FILE, FileCloser> file_;
  std::string line_;  ///< reused for each row
  std::uint64_t rows_ = 0;
  bool model_columns_ = false;
};

struct Recording {
  RecordingHeader header;
  std::vector<RecordingRow> rows;
  /// "file:line: what" for each tolerated defect (a truncated last row).
  std::vector<std::string> warnings;
};

/// Parses recording text; `source_name` names it in messages. parse for a
/// missing magic line, wrong format, wrong column names, a row with the
/// wrong number of fields or a bad number (naming line and column),
/// not_unit for a quaternion off by more than 1e-6.
Result<Recording> parse_recording(std::string_view text, const std::string& source_name);
/// Reads a file (not_found when it cannot be opened, out_of_range when it
/// is larger than kMaxRecordingFileBytes).
Result<Recording> read_recording(const std::string& path);

}  // namespace swingspin::readout_io
