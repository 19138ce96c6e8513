// Bosch BNO055 absolute orientation sensor over its UART interface, behind
// the OrientationSensor seam (core/include/swingspin/core/seams.hpp). The
// protocol is bno055_protocol.hpp (datasheet BST-BNO055-DS000); the reader
// thread, staleness and the lifecycle face are ThreadedSensor's
// (threaded_sensor.hpp). Retry figures follow the Linux kernel driver
// (drivers/iio/imu/bno055, serial back end: up to 5 retries, 100 ms
// response timeout).
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "swingspin/core/result.hpp"
#include "swingspin/core/rotation.hpp"
#include "swingspin/core/seams.hpp"
#include "swingspin/drivers/bno055_protocol.hpp"
#include "swingspin/drivers/byte_stream.hpp"
#include "swingspin/drivers/sensor_reader.hpp"
#include "swingspin/drivers/threaded_sensor.hpp"

namespace swingspin::drivers {

/// The fusion mode the sensor runs in: NDOF (accelerometer, gyroscope and
/// magnetometer: absolute heading) or IMU (no magnetometer: relative heading,
/// immune to magnetic disturbance).
enum class Bno055FusionMode : std::uint8_t { ndof, imu };

/// Who reads QUA..SYS_ERR from the chip once the sensor is set up.
enum class Bno055Polling : std::uint8_t {
  reader_thread,  ///< a thread of the sensor's own, at sample_rate_hz
  caller,         ///< no thread: the caller calls poll_once()
};

/// Whose axes the samples' "imu" frame is when the chip's axes are
/// remapped (Bno055Options::axis_remap; datasheet section 3.4).
enum class Bno055OutputAxes : std::uint8_t {
  /// As the chip reports: the remapped axes (X', Y', Z'). With the
  /// identity remap (P1) these are the chip's own.
  remapped,
  /// The chip's own axes whatever the remap: each sample is turned back,
  ///   q_world_chip = q_world_remapped * q_chip_remapped^-1
  /// with q_chip_remapped the rotation whose columns are the remapped axes
  /// in chip coordinates (bno055::remap_rotation). The world is the
  /// fusion's (gravity and magnetic north), the same with any remap, so a
  /// chip strapped the same way reports the same orientation whatever
  /// placement it was configured with.
  chip,
};

struct Bno055Options {
  Bno055FusionMode mode = Bno055FusionMode::ndof;
  /// Written to AXIS_MAP_CONFIG/SIGN at setup (a placement P0..P7, or any
  /// proper remap), so that the fusion takes the chip as mounted.
  bno055::AxisRemap axis_remap{};
  /// The frame of the samples' orientation ("imu" in q_world_imu): the
  /// remapped axes (the default, what the chip reports) or the chip's own.
  Bno055OutputAxes output_axes = Bno055OutputAxes::remapped;
  /// A profile file (format_calibration_file) restored in CONFIG mode at
  /// every setup; none: the chip calibrates from scratch.
  std::optional<std::filesystem::path> calibration_file;
  /// Reset the chip (SYS_TRIGGER RST_SYS) before configuring it.
  bool reset_on_open = false;
  /// Time to wait for each reply, (0, 10] s.
  double reply_timeout_s = 0.1;
  /// Repeats of a request after a transient failure (over-run, timeout,
  /// garbled reply), [0, 100].
  int retries = 5;
  /// Poll rate of QUA + CALIB_STAT, (0, 200] Hz; the fusion's own rate is 100 Hz.
  double sample_rate_hz = 100.0;
  /// Who polls: the sensor's own reader thread (at sample_rate_hz), or the
  /// caller, through poll_once() from its own loop (a logger on its own
  /// clock, a benchmark of one transaction).
  Bno055Polling polling = Bno055Polling::reader_thread;
  /// Staleness (sensor_reader.hpp): N periods, [1, 1000], and the frozen-output rule.
  int stale_after_periods = 3;
  bool detect_frozen = true;
  /// Requests longer than this go out in chunks with `chunk_pause_s`
  /// between them (the chip's receive buffer is small); none: one write.
  std::optional<std::size_t> write_chunk_bytes;
  double chunk_pause_s = 0.001;
};

/// Opens the transport again (for reconnect()).
using ByteStreamOpener = std::function<Result<std::unique_ptr<ByteStream>>()>;

/// Monotonic counters of a sensor's traffic (since open).
struct Bno055Counters {
  std::uint64_t transactions = 0;  ///< requests that completed (any outcome)
  std::uint64_t retries = 0;       ///< repeated requests
  std::uint64_t overruns = 0;      ///< EE 07 replies
  std::uint64_t timeouts = 0;      ///< replies that did not come in time
  std::uint64_t bad_replies = 0;   ///< malformed or unexpected replies
  std::uint64_t samples = 0;       ///< good samples published
  std::uint64_t bad_samples = 0;   ///< replies whose quaternion was zero or garbage
};

/// A BNO055 on a byte stream (its UART at 115200 8N1, PS1 high).
///
/// Setup (the factory, reconnect, save/load_calibration; setup-time, they
/// block): probe CHIP_ID, optional reset, CONFIG mode, page 0, UNIT_SEL
/// (SI: m/s^2, rad/s, rad, Celsius, Windows orientation), axis remap,
/// normal power mode, the calibration profile when a file is given, then
/// the fusion mode, with the datasheet's delays slept on the given clock.
/// Every request is repeated on a transient failure (Bno055Options::retries).
///
/// Streaming: a reader thread (started by the factory, stopped by the
/// destructor; or none with Bno055Polling::caller, see poll_once()) reads QUA..SYS_ERR (0x20..0x3A,
/// 27 bytes, one request) at sample_rate_hz and publishes each good sample (t_s: the clock's time
/// when the reply arrived) to an OrientationFeed. A zero/garbage quaternion is counted and skipped;
/// SYS_STATUS system_error, or a chip that has left fusion for three polls in a row (it reset),
/// latch device_error; a lost link latches link_lost and ends the reader. Failed polls are counted
/// and show as staleness.
///
/// Faults, staleness, read() and the reader thread are ThreadedSensor's
/// (threaded_sensor.hpp). clear_fault() after a device_error (the chip
/// reset, or reported a system error) runs the setup again on the open
/// stream; reconnect() opens the stream again first.
///
/// Threading: read(), fault(), stale(), age_s(), newest(), calibration(),
/// counters() and state() may be called from any thread, concurrently with
/// the reader; they are noexcept, allocation-free and lock-free (real-time
/// safe). reconnect(), clear_fault(), status(), save_calibration(),
/// load_calibration() and the destructor are setup-time and must not run
/// concurrently with each other (one controlling thread). Lifetimes: the
/// clock must outlive the sensor; the sensor owns the stream.
class Bno055Sensor final : public ThreadedSensor {
 public:
  /// Validates the options (out_of_range naming the field), loads the
  /// calibration file (its errors), runs setup and starts the reader.
  /// Errors say "bno055 on <stream name>: ...", e.g. "CHIP_ID read 0x00
  /// (expected 0xA0)", or timeout when the chip never answers.
  static Result<std::unique_ptr<Bno055Sensor>> open(std::unique_ptr<ByteStream> stream,
                                                    ByteStreamOpener reopen, Clock& clock,
                                                    const Bno055Options& options);
  ~Bno055Sensor() override;
  Bno055Sensor(const Bno055Sensor&) = delete;
  Bno055Sensor& operator=(const Bno055Sensor&) = delete;
  Bno055Sensor(Bno055Sensor&&) = delete;
  Bno055Sensor& operator=(Bno055Sensor&&) = delete;

  /// With Bno055Polling::caller: one poll now, on the caller's thread (one
  /// request of QUA..SYS_ERR with its retries, exactly as the reader thread
  /// polls). True when it published a new good sample; false when it did
  /// not (a failed or skipped reply, counted as the reader counts it), when
  /// a fault is latched, or when the sensor has a reader thread (nothing
  /// is sent). Staleness still counts in sample_rate_hz periods, so call it
  /// at about that rate. Real-time safe like the reader's poll (blocks at
  /// most for the reply timeouts; allocates only to latch a fault's
  /// message). Not concurrently with reconnect() or the calibration calls.
  bool poll_once() noexcept;
  /// The newest CALIB_STAT (all four parts).
  [[nodiscard]] std::optional<bno055::CalibrationStatus> calibration() const noexcept;
  [[nodiscard]] Bno055Counters counters() const noexcept;
  [[nodiscard]] const Bno055Options& options() const noexcept { return options_; }

  // reconnect(), clear_fault(), status(): ThreadedSensor's. reconnect()
  // stops the reader, opens the stream again through the opener, runs the
  // setup (the calibration file read again) and restarts the reader.
  /// Reads the 22-byte profile in CONFIG mode, returns to the fusion mode
  /// and writes the file (with CALIB_STAT at save in its header). The reader
  /// pauses meanwhile (about 30 ms without samples).
  Status save_calibration(const std::filesystem::path& path);
  /// Parses the file (errors name the line and what), then writes the
  /// profile in CONFIG mode and returns to the fusion mode. The reader
  /// pauses meanwhile.
  Status load_calibration(const std::filesystem::path& path);

 private:
  struct Transaction;
  Bno055Sensor(std::unique_ptr<ByteStream> stream, ByteStreamOpener reopen, Clock& clock,
               const Bno055Options& options);
  Status setup(const std::optional<bno055::CalibrationProfile>& profile);
  Status set_mode(bno055::OperatingMode mode);
  Status read_registers(std::uint8_t reg, std::span<std::uint8_t> out, std::string_view what);
  Status write_registers(std::uint8_t reg, std::span<const std::uint8_t> data,
                         std::string_view what);
  /// One request with its retries; fills `reply_data` for reads.
  Transaction transact(std::span<const std::uint8_t> request, std::span<std::uint8_t> reply_data,
                       bool is_read) noexcept;
  bool send(std::span<const std::uint8_t> request, Transaction& t) noexcept;
  Error error_of(const Transaction& t, std::string_view what) const;
  void start_reader() { start_streaming(options_.polling == Bno055Polling::reader_thread); }
  void run_reader(const std::stop_token& stop) noexcept override;
  Status reopen() override;
  Status reconfigure() override;
  [[nodiscard]] DeviceCounters device_counters() const noexcept override;
  [[nodiscard]] bool has_link() const noexcept override { return stream_ != nullptr; }
  void poll() noexcept;
  Status with_config_mode(const std::function<Status()>& body);

  std::unique_ptr<ByteStream> stream_;
  ByteStreamOpener reopen_;
  Bno055Options options_;
  bno055::OperatingMode fusion_mode_;
  bno055::OperatingMode mode_ = bno055::OperatingMode::config;
  /// q_chip_remapped^-1 with Bno055OutputAxes::chip, else the identity.
  Rotation q_remapped_out_ = Rotation::identity();
  std::atomic<std::uint16_t> calib_stat_{0};  ///< bit 8: valid; bits 7:0 CALIB_STAT
  struct AtomicCounters {
    std::atomic<std::uint64_t> transactions{0};
    std::atomic<std::uint64_t> retries{0};
    std::atomic<std::uint64_t> overruns{0};
    std::atomic<std::uint64_t> timeouts{0};
    std::atomic<std::uint64_t> bad_replies{0};
    std::atomic<std::uint64_t> samples{0};
    std::atomic<std::uint64_t> bad_samples{0};
  } counters_;
  int not_running_polls_ = 0;  ///< the polling thread only
};

}  // namespace swingspin::drivers
