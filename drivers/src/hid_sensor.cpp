// HidOrientationSensor: descriptor-driven decoding of a Device Orientation
// sensor's input reports, on a reader thread (see hid_sensor.hpp).
#include "swingspin/drivers/hid_sensor.hpp"

#include <cmath>
#include <string>
#include <utility>

#include <Eigen/Geometry>

namespace swingspin::drivers {
namespace {

// Norm tolerance of a scaled quaternion: a 16-bit field with exponent -2
// resolves 0.01, so its norm may be off by up to about 0.01.
constexpr double kNormTolerance = 0.05;
constexpr double kDefaultPeriod_s = 0.1;

Status check_options(const HidSensorOptions& o) {
  const auto bad = [](const std::string& what) {
    return Error{ErrorCode::out_of_range, "HID sensor options: " + what};
  };
  if (o.sample_period_s && (!std::isfinite(*o.sample_period_s) || !(*o.sample_period_s > 0.0) ||
                            *o.sample_period_s > 60.0)) {
    return bad("sample_period_s must lie in (0, 60] s, got " + std::to_string(*o.sample_period_s));
  }
  if (o.stale_after_periods < 1 || o.stale_after_periods > 1000) {
    return bad("stale_after_periods must lie in [1, 1000], got " +
               std::to_string(o.stale_after_periods));
  }
  if (!std::isfinite(o.read_timeout_s) || !(o.read_timeout_s > 0.0) || o.read_timeout_s > 1.0) {
    return bad("read_timeout_s must lie in (0, 1] s, got " + std::to_string(o.read_timeout_s));
  }
  return {};
}

}  // namespace

HidOrientationSensor::HidOrientationSensor(std::unique_ptr<HidDevice> device,
                                           HidDeviceOpener reopen, Clock& clock,
                                           const HidSensorOptions& options)
    : ThreadedSensor(clock, "HID sensor " + device->path(),
                     StalenessRule{options.stale_after_periods, options.detect_frozen}),
      device_(std::move(device)),
      reopen_(std::move(reopen)),
      options_(options) {}

Result<std::unique_ptr<HidOrientationSensor>> HidOrientationSensor::open(
    std::unique_ptr<HidDevice> device, HidDeviceOpener reopen, Clock& clock,
    const HidSensorOptions& options) {
  if (!device) {
    return Error{ErrorCode::io, "HID sensor: no device given"};
  }
  if (Status ok = check_options(options); !ok) {
    return ok.error();
  }
  // The constructor is private: make_unique cannot reach it.
  std::unique_ptr<HidOrientationSensor> s(
      new HidOrientationSensor(std::move(device), std::move(reopen), clock, options));
  if (Status ok = s->reconfigure(); !ok) {
    return ok.error();
  }
  s->start_streaming(true);
  return s;
}

HidOrientationSensor::~HidOrientationSensor() {
  stop_reader();  // the reader runs run_reader() on this object's members
}

Status HidOrientationSensor::reconfigure() {
  Result<std::vector<std::uint8_t>> bytes = device_->report_descriptor();
  if (!bytes) {
    return Error{bytes.error().code, name() + ": " + bytes.error().message};
  }
  Result<hid::ReportDescriptor> descriptor = hid::parse_report_descriptor(*bytes);
  if (!descriptor) {
    return Error{descriptor.error().code, name() + ": " + descriptor.error().message};
  }
  Result<hid::OrientationLayout> layout = hid::find_orientation_layout(*descriptor);
  if (!layout) {
    return Error{layout.error().code, name() + ": " + layout.error().message};
  }
  layout_ = std::move(*layout);
  // Room for the longest input report, with its id byte: a report of
  // another sensor of a hub may be longer than ours.
  std::size_t longest = layout_.report_bytes;
  for (const hid::ReportField& f : descriptor->fields) {
    if (f.kind == hid::ReportKind::input) {
      longest = std::max(longest, descriptor->report_bytes(f.kind, f.report_id) +
                                      (descriptor->uses_report_ids ? 1 : 0));
    }
  }
  buffer_.assign(longest + 1, 0);

  set_period_s(kDefaultPeriod_s);
  if (options_.sample_period_s) {
    set_period_s(*options_.sample_period_s);
  } else if (layout_.report_interval) {
    std::vector<std::uint8_t> feature(
        std::max<std::size_t>(layout_.report_interval_report_bytes, 1), 0);
    feature[0] = layout_.report_interval_report_id;
    const int n = device_->get_feature_report(feature);
    if (n > 0) {
      const std::optional<double> interval_s = hid::decode_report_interval_s(
          layout_, std::span<const std::uint8_t>(feature.data(), static_cast<std::size_t>(n)));
      if (interval_s && *interval_s > 0.0 && *interval_s <= 60.0) {
        set_period_s(*interval_s);
      }
    }
  }
  return {};
}

Status HidOrientationSensor::reopen() {
  if (!reopen_) {
    return Error{ErrorCode::io, name() + ": no way to reopen the device (no opener given)"};
  }
  device_.reset();
  Result<std::unique_ptr<HidDevice>> d = reopen_();
  if (!d) {
    return Error{d.error().code, name() + ": reopen failed: " + d.error().message};
  }
  if (!*d) {
    return Error{ErrorCode::io, name() + ": the opener gave no device"};
  }
  device_ = std::move(*d);
  return {};
}

DeviceCounters HidOrientationSensor::device_counters() const noexcept {
  constexpr auto r = std::memory_order_relaxed;
  DeviceCounters c;
  c.transactions = counters_.reports.load(r);
  c.bad_replies = counters_.short_reports.load(r) + counters_.bad_samples.load(r);
  c.samples = counters_.samples.load(r);
  return c;
}

void HidOrientationSensor::run_reader(const std::stop_token& stop) noexcept {
  constexpr auto relaxed = std::memory_order_relaxed;
  const int timeout_ms = std::max(1, static_cast<int>(std::lround(options_.read_timeout_s * 1e3)));
  hid::OrientationReading reading;
  while (!stop.stop_requested()) {
    const int n = device_->read_report(buffer_, timeout_ms);
    if (n < 0) {
      latch(DeviceFault::link_lost, "a read failed: the device went away (reconnect())");
      return;
    }
    if (n == 0) {
      continue;
    }
    const double t_s = clock().now_s();
    counters_.reports.fetch_add(1, relaxed);
    const std::span<const std::uint8_t> report(
        buffer_.data(), std::min(buffer_.size(), static_cast<std::size_t>(n)));
    switch (hid::decode_orientation_report(layout_, report, reading)) {
      case hid::ReportMatch::other_report:
        counters_.other_reports.fetch_add(1, relaxed);
        continue;
      case hid::ReportMatch::too_short:
        counters_.short_reports.fetch_add(1, relaxed);
        continue;
      case hid::ReportMatch::ok:
        break;
    }
    if (reading.state && *reading.state != hid::SensorState::ready) {
      counters_.not_ready.fetch_add(1, relaxed);
      continue;
    }
    const Eigen::Quaterniond q(reading.wxyz[0], reading.wxyz[1], reading.wxyz[2], reading.wxyz[3]);
    const double norm = q.norm();
    if (!std::isfinite(norm) || !(std::abs(norm - 1.0) <= kNormTolerance)) {
      counters_.bad_samples.fetch_add(1, relaxed);
      continue;
    }
    Rotation r = Rotation::from_unit(q.normalized());
    if (options_.invert_quaternion) {
      r = r.inverse();
    }
    // The raw bytes of the quaternion values, for the frozen-output rule.
    std::array<std::uint8_t, 16> raw{};
    for (std::size_t k = 0; k < 4; ++k) {
      const auto v = static_cast<std::uint32_t>(reading.raw_xyzw[k]);
      for (std::size_t b = 0; b < 4; ++b) {
        raw[4 * k + b] = static_cast<std::uint8_t>((v >> (8 * b)) & 0xFFU);
      }
    }
    feed().publish(t_s, r, std::nullopt, raw);
    counters_.samples.fetch_add(1, relaxed);
  }
}

HidSensorCounters HidOrientationSensor::counters() const noexcept {
  constexpr auto r = std::memory_order_relaxed;
  return {counters_.reports.load(r),       counters_.other_reports.load(r),
          counters_.short_reports.load(r), counters_.bad_samples.load(r),
          counters_.not_ready.load(r),     counters_.samples.load(r)};
}

}  // namespace swingspin::drivers
