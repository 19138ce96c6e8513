// HID orientation sensors (USB HID sensor hubs and Device Orientation
// sensors, HID Usage Tables Sensors page 0x20) through hidapi 0.13 on
// Linux hidraw.
//
// hidapi 0.13 quirks handled here (docs/HARDWARE.md): hid_open_path on a path
// that is not a hidraw node crashes (fixed upstream in 0.14), so a path is
// opened only when a fresh hid_enumerate lists it; hid_enumerate returns
// NULL when there are no devices; hid_read_timeout returns 0 on timeout and
// -1 on error; 0.13 has no hid_get_report_descriptor, so the descriptor is
// read from sysfs (/sys/class/hidraw/hidrawN/device/report_descriptor) or,
// failing that, with the HIDIOCGRDESC ioctl on the hidraw node.
//
// The device access sits behind HidDevice (open, read a report, the
// descriptor, a feature report) so the sensor logic runs against recorded
// reports in tests.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "swingspin/core/result.hpp"
#include "swingspin/core/seams.hpp"
#include "swingspin/drivers/hid_descriptor.hpp"
#include "swingspin/drivers/sensor_reader.hpp"
#include "swingspin/drivers/threaded_sensor.hpp"

namespace swingspin::drivers {

/// One open HID device. Threading: one thread at a time. read_report and
/// get_feature_report are noexcept (they block for at most their timeout).
class HidDevice {
 public:
  HidDevice() = default;
  HidDevice(const HidDevice&) = delete;
  HidDevice& operator=(const HidDevice&) = delete;
  HidDevice(HidDevice&&) = delete;
  HidDevice& operator=(HidDevice&&) = delete;
  virtual ~HidDevice() = default;
  /// One input report into `buf` (report id first when the device numbers
  /// its reports): its length, 0 when `timeout_ms` passed first, -1 on error
  /// (the device went away). hid_read_timeout's contract.
  virtual int read_report(std::span<std::uint8_t> buf, int timeout_ms) noexcept = 0;
  /// A feature report: buf[0] holds the report id (0 when unnumbered) on
  /// entry; returns the bytes read (id first), or -1.
  virtual int get_feature_report(std::span<std::uint8_t> buf) noexcept = 0;
  /// The raw report descriptor. Setup-time.
  virtual Result<std::vector<std::uint8_t>> report_descriptor() = 0;
  [[nodiscard]] virtual const std::string& path() const noexcept = 0;
};

/// Opens a device again (for reconnect()).
using HidDeviceOpener = std::function<Result<std::unique_ptr<HidDevice>>()>;

/// An enumerated HID sensor.
struct HidSensorInfo {
  std::string path;  ///< "/dev/hidrawN"
  std::uint16_t vendor_id = 0;
  std::uint16_t product_id = 0;
  std::string serial_number;
  std::string manufacturer;
  std::string product;
  std::uint16_t usage_page = 0;  ///< 0x20
  std::uint16_t usage = 0;       ///< 0x8A Device Orientation, 0x01 a sensor hub, ...
  int interface_number = -1;
  /// The descriptor was read and has a Device Orientation quaternion.
  bool has_orientation_quaternion = false;
};

/// The sensors hid_enumerate lists on the Sensors usage page (0x20) that
/// are Device Orientation collections or whose report descriptor carries
/// the orientation quaternion; one entry per path. An empty list (no
/// error) when there are none. io when hidapi cannot initialise. Setup-time.
Result<std::vector<HidSensorInfo>> list_hid_sensors();

/// Opens `path` with hid_open_path, only after checking that a fresh
/// hid_enumerate lists it (not_found otherwise: hidapi 0.13 crashes on other
/// paths); io when the open fails (permissions: see the udev rule in the
/// README). Setup-time.
Result<std::unique_ptr<HidDevice>> open_hid_device(const std::string& path);
/// An opener of `path` for reconnect().
HidDeviceOpener hid_device_opener(std::string path);
/// The report descriptor of a hidraw node: sysfs first, then HIDIOCGRDESC.
Result<std::vector<std::uint8_t>> read_hidraw_report_descriptor(const std::string& path);
/// "/sys/class/hidraw/hidrawN/device/report_descriptor" for "/dev/hidrawN";
/// nullopt for a path that is not a hidraw node name.
std::optional<std::string> hidraw_sysfs_descriptor_path(const std::string& path);

struct HidSensorOptions {
  /// The sample period for staleness; none: the device's Report Interval
  /// property when its descriptor has one and the feature report reads
  /// (and is non-zero), else 0.1 s. A sensor that reports only on change
  /// (change sensitivity) looks stale when still: give it a long period.
  std::optional<double> sample_period_s;
  int stale_after_periods = 3;  ///< [1, 1000]
  bool detect_frozen = true;
  /// Longest block in one hid_read_timeout, (0, 1] s (bounds how long the
  /// destructor waits for the reader).
  double read_timeout_s = 0.05;
  /// The device reports world -> sensor instead of sensor -> world.
  bool invert_quaternion = false;
};

struct HidSensorCounters {
  std::uint64_t reports = 0;        ///< input reports read
  std::uint64_t other_reports = 0;  ///< reports of another id (other sensors of a hub)
  std::uint64_t short_reports = 0;  ///< reports shorter than the layout
  std::uint64_t bad_samples = 0;    ///< zero or non-finite quaternions
  std::uint64_t not_ready = 0;      ///< reports with a sensor state other than ready
  std::uint64_t samples = 0;        ///< good samples published
};

/// A Device Orientation sensor on a HidDevice: parses the report
/// descriptor (not a hard-coded layout), then a reader thread (started by
/// the factory, stopped by the destructor) reads input reports, decodes the
/// quaternion (x, y, z, w scaled by the unit exponent, normalised; a zero or
/// garbage one, norm outside 1 +- 0.05, is counted and skipped; reports
/// whose Sensor State is not ready are counted and skipped) and publishes
/// it with t_s = the clock's time at arrival. Staleness, the fault rules and
/// the lifecycle face are ThreadedSensor's (threaded_sensor.hpp): fault() is
/// link_lost once a read fails (the reader stops), else timeout while
/// stale(), else none; read() gives the newest sample only while fault() is
/// none. Only a lost link latches, so clear_fault() has nothing to clear
/// (reconnect() reopens the device, parses its descriptor again and
/// restarts the reader).
///
/// Threading and execution context as ThreadedSensor: read(), fault(),
/// stale(), age_s(), newest(), counters() are real-time safe from any
/// thread; reconnect(), status() and the destructor are setup-time, from
/// one thread.
class HidOrientationSensor final : public ThreadedSensor {
 public:
  /// not_found when the descriptor has no orientation quaternion (with the
  /// parser's detail); parse errors name the descriptor byte.
  static Result<std::unique_ptr<HidOrientationSensor>> open(std::unique_ptr<HidDevice> device,
                                                            HidDeviceOpener reopen, Clock& clock,
                                                            const HidSensorOptions& options);
  ~HidOrientationSensor() override;
  HidOrientationSensor(const HidOrientationSensor&) = delete;
  HidOrientationSensor& operator=(const HidOrientationSensor&) = delete;
  HidOrientationSensor(HidOrientationSensor&&) = delete;
  HidOrientationSensor& operator=(HidOrientationSensor&&) = delete;

  [[nodiscard]] HidSensorCounters counters() const noexcept;
  /// The sample period the staleness rule uses (period_s(): from the
  /// options or the device's Report Interval) is set at open and reconnect.
  [[nodiscard]] const hid::OrientationLayout& layout() const noexcept { return layout_; }

 private:
  HidOrientationSensor(std::unique_ptr<HidDevice> device, HidDeviceOpener reopen, Clock& clock,
                       const HidSensorOptions& options);
  void run_reader(const std::stop_token& stop) noexcept override;
  Status reopen() override;
  /// Parses the descriptor, sizes the report buffer, sets the period.
  Status reconfigure() override;
  [[nodiscard]] DeviceCounters device_counters() const noexcept override;
  [[nodiscard]] bool has_link() const noexcept override { return device_ != nullptr; }

  std::unique_ptr<HidDevice> device_;
  HidDeviceOpener reopen_;
  HidSensorOptions options_;
  hid::OrientationLayout layout_;
  std::vector<std::uint8_t> buffer_;  ///< one report, sized at reconfigure()
  struct AtomicCounters {
    std::atomic<std::uint64_t> reports{0};
    std::atomic<std::uint64_t> other_reports{0};
    std::atomic<std::uint64_t> short_reports{0};
    std::atomic<std::uint64_t> bad_samples{0};
    std::atomic<std::uint64_t> not_ready{0};
    std::atomic<std::uint64_t> samples{0};
  } counters_;
};

}  // namespace swingspin::drivers
