// HidOrientationSensor on recorded descriptors and reports behind the
// HidDevice interface (these machines have no /dev/uhid), in lockstep with a
// GatedClock; and the real hidapi entry points on a machine without HID
// sensors.
#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "gated_clock.hpp"
#include "hid_test_descriptors.hpp"
#include "support/allocation_counter.hpp"
#include "swingspin/drivers/hid_sensor.hpp"

namespace swingspin::sensor_test {
namespace {

using drivers::HidDevice;
using drivers::HidOrientationSensor;
using drivers::HidSensorOptions;

/// What a recorded device plays back; the test changes it while the reader
/// sleeps.
struct Recording {
  Bytes descriptor;
  std::optional<Bytes> feature;                  ///< the feature report, or none (-1)
  std::deque<std::pair<double, Bytes>> reports;  ///< (arrival time, report)
  bool unplugged = false;
  int opens = 0;
};

class RecordedDevice final : public HidDevice {
 public:
  RecordedDevice(Recording& rec, GatedClock& clock) : rec_(rec), clock_(clock) {}

  int read_report(std::span<std::uint8_t> buf, int timeout_ms) noexcept override {
    const auto due = [&] {
      return !rec_.reports.empty() && rec_.reports.front().first <= clock_.now_s();
    };
    if (rec_.unplugged) {
      return -1;
    }
    // Like hid_read_timeout: back as soon as a report is due (the test may
    // add reports while this sleeps: look again every simulated millisecond).
    const double until = clock_.now_s() + timeout_ms / 1000.0;
    while (!due()) {
      const double before_s = clock_.now_s();
      if (before_s >= until) {
        return 0;
      }
      clock_.sleep_until(std::min(until, before_s + 0.001));
      if (rec_.unplugged) {
        return -1;
      }
      if (clock_.now_s() == before_s) {
        return 0;  // the clock let sleepers go without moving (a reader being stopped)
      }
    }
    const Bytes& r = rec_.reports.front().second;
    const std::size_t n = std::min(buf.size(), r.size());
    std::copy_n(r.begin(), n, buf.begin());
    rec_.reports.pop_front();
    return static_cast<int>(n);
  }
  int get_feature_report(std::span<std::uint8_t> buf) noexcept override {
    if (!rec_.feature) {
      return -1;
    }
    const std::size_t n = std::min(buf.size(), rec_.feature->size());
    std::copy_n(rec_.feature->begin(), n, buf.begin());
    return static_cast<int>(n);
  }
  Result<std::vector<std::uint8_t>> report_descriptor() override { return rec_.descriptor; }
  [[nodiscard]] const std::string& path() const noexcept override { return path_; }

 private:
  Recording& rec_;
  GatedClock& clock_;
  std::string path_ = "/dev/hidraw7";
};

struct Harness {
  GatedClock clock;
  Recording rec;
  std::unique_ptr<HidOrientationSensor> sensor;

  Harness() = default;
  Harness(const Harness&) = delete;
  Harness& operator=(const Harness&) = delete;
  Harness(Harness&&) = delete;
  Harness& operator=(Harness&&) = delete;
  ~Harness() {
    clock.release();
    sensor.reset();
  }

  std::unique_ptr<HidDevice> device() {
    ++rec.opens;
    return std::make_unique<RecordedDevice>(rec, clock);
  }
  Result<std::unique_ptr<HidOrientationSensor>> try_open(const HidSensorOptions& o = {}) {
    return HidOrientationSensor::open(
        device(), [this]() -> Result<std::unique_ptr<HidDevice>> { return device(); }, clock, o);
  }
  void open(const HidSensorOptions& o = {}) {
    auto s = try_open(o);
    ASSERT_TRUE(s.has_value()) << s.error().message;
    sensor = std::move(s).value();
    // The reader waits for a report: the test may change the recording
    // whenever the clock has settled.
    ASSERT_TRUE(clock.settle());
  }
  /// Reports every `period_s` from `from_s`, a quaternion turning about z by
  /// 1/100 per report (so no two are bit-identical), in the Windows layout.
  void windows_stream(double from_s, double period_s, int n) {
    for (int i = 0; i < n; ++i) {
      const auto z = static_cast<std::int16_t>(i % 50);
      const auto w = static_cast<std::int16_t>(std::lround(100.0 * std::sqrt(1.0 - z * z / 1e4)));
      rec.reports.emplace_back(from_s + period_s * i, windows_report(1, 0, 0, z, w));
    }
  }
};

TEST(HidOrientationSensor, DecodesAWindowsStyleSensorAtItsReportInterval) {
  Harness h;
  h.rec.descriptor = kWindowsOrientation;
  h.rec.feature = Bytes{0x01, 16, 0, 0, 0};  // report interval 16 ms
  h.open();
  EXPECT_DOUBLE_EQ(h.sensor->period_s(), 0.016);
  EXPECT_EQ(h.sensor->name(), "HID sensor /dev/hidraw7");
  // 90 deg about z at 0.01 resolution: z = w = 0.71.
  h.rec.reports.emplace_back(0.010, windows_report(1, 0, 0, 71, 71));
  h.rec.reports.emplace_back(0.026, windows_report(1, 0, 0, 70, 71));
  ASSERT_TRUE(h.clock.run_until(0.020));
  std::optional<OrientationSample> s = h.sensor->read();
  ASSERT_TRUE(s.has_value());
  EXPECT_NEAR(s->t_s, 0.010, 0.0011) << "stamped on arrival (the clock moves in 1 ms steps)";
  EXPECT_NEAR(s->q_world_imu.w(), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(s->q_world_imu.z(), std::sqrt(0.5), 1e-12);
  EXPECT_FALSE(s->calibration.has_value());
  ASSERT_TRUE(h.clock.run_until(0.030));
  s = h.sensor->read();
  ASSERT_TRUE(s.has_value());
  EXPECT_NEAR(s->t_s, 0.026, 0.0011);
  EXPECT_NEAR(s->q_world_imu.z(), 0.70 / std::hypot(0.70, 0.71), 1e-12);
  EXPECT_EQ(h.sensor->counters().samples, 2U);
}

TEST(HidOrientationSensor, AGivenPeriodOverridesTheDeviceAndNoneFallsBackToATenthOfASecond) {
  Harness a;
  a.rec.descriptor = kWindowsOrientation;
  a.rec.feature = Bytes{0x01, 16, 0, 0, 0};
  HidSensorOptions o;
  o.sample_period_s = 0.005;
  a.open(o);
  EXPECT_DOUBLE_EQ(a.sensor->period_s(), 0.005);
  Harness b;
  b.rec.descriptor = kWindowsOrientation;  // the feature report fails
  b.open();
  EXPECT_DOUBLE_EQ(b.sensor->period_s(), 0.1);
}

TEST(HidOrientationSensor, AHubsOtherSensorsReportsAreSkipped) {
  Harness h;
  h.rec.descriptor = kSensorHub;
  h.rec.feature = Bytes{0x02, 10, 0, 0, 0};
  h.open();
  EXPECT_DOUBLE_EQ(h.sensor->period_s(), 0.010);
  h.rec.reports.emplace_back(0.001, Bytes{0x01, 1, 0, 0, 0, 0, 0, 0});  // accelerometer
  h.rec.reports.emplace_back(0.002, hub_orientation_report(1, 2588190, 0, 0, 9659258));
  h.rec.reports.emplace_back(0.003, Bytes{0x01, 1, 0, 0, 0, 0, 0, 0});
  ASSERT_TRUE(h.clock.run_until(0.005));
  const std::optional<OrientationSample> s = h.sensor->read();
  ASSERT_TRUE(s.has_value());
  EXPECT_NEAR(s->t_s, 0.002, 0.0011);
  EXPECT_NEAR(s->q_world_imu.angle_rad(), M_PI / 6.0, 1e-6);
  EXPECT_NEAR(s->q_world_imu.x(), 0.2588190, 1e-7);
  EXPECT_EQ(h.sensor->counters().other_reports, 2U);
  EXPECT_EQ(h.sensor->counters().samples, 1U);
}

TEST(HidOrientationSensor, ReportsOfASensorThatIsNotReadyAreSkipped) {
  Harness h;
  h.rec.descriptor = kWindowsOrientation;
  h.open();
  h.rec.reports.emplace_back(0.001, windows_report(4, 0, 0, 0, 100));  // initializing
  h.rec.reports.emplace_back(0.002, windows_report(1, 0, 0, 0, 100));
  ASSERT_TRUE(h.clock.run_until(0.005));
  EXPECT_EQ(h.sensor->counters().not_ready, 1U);
  EXPECT_EQ(h.sensor->counters().samples, 1U);
  EXPECT_NEAR(h.sensor->read()->t_s, 0.002, 0.0011);
}

TEST(HidOrientationSensor, ZeroGarbageAndShortReportsAreCountedAndSkipped) {
  Harness h;
  h.rec.descriptor = kWindowsOrientation;
  h.open();
  h.rec.reports.emplace_back(0.001, windows_report(1, 0, 0, 0, 0));
  h.rec.reports.emplace_back(0.002, windows_report(1, 300, 300, 0, 0));  // norm 4.2
  h.rec.reports.emplace_back(0.003, Bytes{1, 3, 0});
  ASSERT_TRUE(h.clock.run_until(0.005));
  EXPECT_EQ(h.sensor->counters().bad_samples, 2U);
  EXPECT_EQ(h.sensor->counters().short_reports, 1U);
  EXPECT_FALSE(h.sensor->newest().has_value());
}

TEST(HidOrientationSensor, StaleThreePeriodsAfterTheLastReport) {
  Harness h;
  h.rec.descriptor = kWindowsOrientation;
  h.rec.feature = Bytes{0x01, 16, 0, 0, 0};
  h.open();
  h.windows_stream(0.016, 0.016, 10);  // the last at 0.160
  ASSERT_TRUE(h.clock.run_until(0.165, 0.0005));
  const double last_s = h.sensor->newest()->t_s;
  EXPECT_NEAR(last_s, 0.160, 0.0006);
  ASSERT_TRUE(h.clock.run_until(last_s + 0.048 - 0.0002, 0.0002));
  EXPECT_FALSE(h.sensor->stale());
  EXPECT_EQ(h.sensor->fault(), DeviceFault::none);
  ASSERT_TRUE(h.clock.run_until(last_s + 0.048 + 0.0002, 0.0002));
  EXPECT_TRUE(h.sensor->stale()) << "three periods of 16 ms";
  EXPECT_EQ(h.sensor->fault(), DeviceFault::timeout);
  EXPECT_FALSE(h.sensor->read().has_value());
  EXPECT_DOUBLE_EQ(h.sensor->newest()->t_s, last_s);
}

TEST(HidOrientationSensor, IdenticalReportsAreAFrozenSensor) {
  Harness h;
  h.rec.descriptor = kWindowsOrientation;
  h.rec.feature = Bytes{0x01, 10, 0, 0, 0};
  h.open();
  for (int i = 1; i <= 10; ++i) {
    h.rec.reports.emplace_back(0.01 * i, windows_report(1, 0, 0, 0, 100));
  }
  ASSERT_TRUE(h.clock.run_until(0.0105, 0.0005));
  const double first_s = h.sensor->newest()->t_s;  // the value's first arrival
  ASSERT_TRUE(h.clock.run_until(first_s + 0.0298, 0.0002));
  EXPECT_FALSE(h.sensor->stale());
  ASSERT_TRUE(h.clock.run_until(first_s + 0.0302, 0.0002));
  EXPECT_TRUE(h.sensor->stale()) << "bit-identical for more than three periods";
  EXPECT_LT(*h.sensor->age_s(), 0.01) << "reports keep coming";
}

TEST(HidOrientationSensor, AnUnpluggedDeviceIsLinkLostAndReconnectRecovers) {
  Harness h;
  h.rec.descriptor = kWindowsOrientation;
  h.rec.feature = Bytes{0x01, 16, 0, 0, 0};
  h.open();
  h.windows_stream(0.005, 0.016, 3);
  ASSERT_TRUE(h.clock.run_until(0.05));
  ASSERT_TRUE(h.sensor->read().has_value());
  h.rec.unplugged = true;
  EXPECT_FALSE(
      h.clock.run_until(0.1, 0.001, [&] { return h.sensor->state() == DeviceState::fault; }));
  EXPECT_EQ(h.sensor->fault(), DeviceFault::link_lost);
  EXPECT_FALSE(h.sensor->read().has_value());
  const DeviceStatus lost = h.sensor->status();
  EXPECT_EQ(lost.state, DeviceState::fault);
  EXPECT_NE(lost.last_error.find("the device went away"), std::string::npos) << lost.last_error;
  // Only a lost link latches: clear_fault() cannot help, and says so.
  const Status cleared = h.sensor->clear_fault();
  ASSERT_FALSE(cleared.ok());
  EXPECT_EQ(cleared.error().code, ErrorCode::invalid_state);
  EXPECT_EQ(h.rec.opens, 1);
  h.rec.unplugged = false;
  OrientationSensor& seam = *h.sensor;
  ASSERT_TRUE(seam.recover().ok());  // a reconnect, as the state says
  EXPECT_EQ(h.rec.opens, 2);
  ASSERT_TRUE(h.clock.settle());
  h.windows_stream(h.clock.now_s() + 0.001, 0.016, 3);
  ASSERT_TRUE(h.clock.run_until(h.clock.now_s() + 0.02));
  EXPECT_EQ(h.sensor->fault(), DeviceFault::none);
  EXPECT_TRUE(h.sensor->read().has_value());
  const DeviceStatus back = seam.status();
  EXPECT_EQ(back.counters.reconnects, 1U);
  EXPECT_TRUE(back.last_error.empty()) << back.last_error;
  EXPECT_EQ(back.counters.samples, h.sensor->counters().samples);
  EXPECT_TRUE(seam.recover().ok()) << "streaming: nothing to do";
  EXPECT_EQ(h.rec.opens, 2);
}

TEST(HidOrientationSensor, ADescriptorWithoutOrientationIsRefusedNamingWhy) {
  Harness h;
  h.rec.descriptor = {0x05, 0x20, 0x09, 0x73, 0xA1, 0x00, 0x0A, 0x53,
                      0x04, 0x75, 0x10, 0x95, 0x01, 0x81, 0x02, 0xC0};
  auto r = h.try_open();
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::not_found);
  EXPECT_EQ(r.error().message,
            "HID sensor /dev/hidraw7: HID report descriptor has no Device Orientation collection "
            "(usage 0x20:0x008A)");
  h.rec.descriptor = {0x05, 0x20, 0xC0};
  r = h.try_open();
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::parse);
  EXPECT_NE(r.error().message.find("byte 2: End Collection"), std::string::npos);
}

TEST(HidOrientationSensor, ReadIsAllocationFree) {
  Harness h;
  h.rec.descriptor = kWindowsOrientation;
  h.rec.feature = Bytes{0x01, 16, 0, 0, 0};
  h.open();
  h.windows_stream(0.001, 0.016, 3);
  ASSERT_TRUE(h.clock.run_until(0.04));
  const std::size_t before = control_test::allocation_count();
  int good = 0;
  for (int i = 0; i < 1000; ++i) {
    good += h.sensor->read().has_value() ? 1 : 0;
  }
  EXPECT_EQ(control_test::allocation_count(), before);
  EXPECT_EQ(good, 1000);
}

TEST(HidEnumeration, ListsNoSensorsWithoutErrorOnAMachineWithoutThem) {
  const auto list = drivers::list_hid_sensors();
  ASSERT_TRUE(list.has_value()) << list.error().message;
  for (const drivers::HidSensorInfo& s : *list) {
    EXPECT_EQ(s.usage_page, 0x20) << s.path;
  }
  bool any_hidraw = false;
  if (std::filesystem::exists("/dev")) {
    for (const auto& e : std::filesystem::directory_iterator("/dev")) {
      any_hidraw = any_hidraw || e.path().filename().string().rfind("hidraw", 0) == 0;
    }
  }
  if (!any_hidraw) {
    EXPECT_TRUE(list->empty());
  }
}

TEST(HidEnumeration, APathHidEnumerateDidNotListIsNeverOpened) {
  for (const std::string path : {"/dev/null", "/dev/hidraw99", "not a path"}) {
    const auto d = drivers::open_hid_device(path);
    ASSERT_FALSE(d.has_value()) << path;
    EXPECT_EQ(d.error().code, ErrorCode::not_found);
    EXPECT_NE(d.error().message.find("is not among the devices hid_enumerate lists"),
              std::string::npos);
  }
  const auto opener = drivers::hid_device_opener("/dev/hidraw99");
  EXPECT_FALSE(opener().has_value());
}

TEST(HidEnumeration, TheDescriptorPathIsDerivedFromTheHidrawNode) {
  EXPECT_EQ(drivers::hidraw_sysfs_descriptor_path("/dev/hidraw3"),
            std::optional<std::string>("/sys/class/hidraw/hidraw3/device/report_descriptor"));
  EXPECT_EQ(drivers::hidraw_sysfs_descriptor_path("hidraw12"),
            std::optional<std::string>("/sys/class/hidraw/hidraw12/device/report_descriptor"));
  EXPECT_FALSE(drivers::hidraw_sysfs_descriptor_path("/dev/hidraw").has_value());
  EXPECT_FALSE(drivers::hidraw_sysfs_descriptor_path("/dev/hidrawx1").has_value());
  EXPECT_FALSE(drivers::hidraw_sysfs_descriptor_path("/dev/ttyUSB0").has_value());
  const auto d = drivers::read_hidraw_report_descriptor("/dev/hidraw99");
  ASSERT_FALSE(d.has_value());
  EXPECT_EQ(d.error().code, ErrorCode::io);
  EXPECT_NE(d.error().message.find("/dev/hidraw99"), std::string::npos);
}

}  // namespace
}  // namespace swingspin::sensor_test
