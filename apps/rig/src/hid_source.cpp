#include "swingspin/rig/hid_source.hpp"

#include <optional>
#include <utility>

#include "device_common.hpp"
#include "swingspin/drivers/hid_sensor.hpp"
#include "swingspin/drivers/rt_loop.hpp"
#include "swingspin/rig/text.hpp"

namespace swingspin::rig {
namespace {

using detail::device_up;
using detail::up_name;

class HidSource final : public detail::PolledSensorSource<drivers::HidOrientationSensor> {
 public:
  static Result<std::unique_ptr<SampleSource>> create(const std::string& path,
                                                      const DeviceSourceOptions& o);

  [[nodiscard]] SourceStatus status() const override;
  [[nodiscard]] SourceKind kind() const noexcept override { return SourceKind::hid; }
  [[nodiscard]] double nominal_rate_hz() const noexcept override {
    return 1.0 / sensor_->period_s();
  }

 private:
  HidSource() = default;
};

Result<std::unique_ptr<SampleSource>> HidSource::create(const std::string& path_given,
                                                        const DeviceSourceOptions& o) {
  std::string path = path_given;
  if (path.empty()) {
    auto list = drivers::list_hid_sensors();
    if (!list) {
      return Error{list.error().code, "HID sensors: " + list.error().message};
    }
    for (const drivers::HidSensorInfo& info : *list) {
      if (info.has_orientation_quaternion) {
        path = info.path;
        break;
      }
    }
    if (path.empty()) {
      return Error{ErrorCode::not_found,
                   "no HID orientation sensor found (`swingspin devices` lists what is seen)"};
    }
  }
  auto device = drivers::open_hid_device(path);
  if (!device) {
    return Error{device.error().code, "HID sensor " + path + ": " + device.error().message};
  }
  std::unique_ptr<HidSource> s(new HidSource());
  auto sensor = drivers::HidOrientationSensor::open(
      std::move(device).value(), drivers::hid_device_opener(path), s->clock_, {});
  if (!sensor) {
    return Error{sensor.error().code, "HID sensor " + path + ": " + sensor.error().message};
  }
  s->sensor_ = std::move(sensor).value();
  s->up_ = device_up(o);
  s->description_ = "HID orientation sensor " + path +
                    format(" (%.0f Hz, world ", 1.0 / s->sensor_->period_s()) + up_name(s->up_) +
                    ")";
  return std::unique_ptr<SampleSource>(std::move(s));
}

SourceStatus HidSource::status() const {
  SourceStatus st = driver_status();
  if (st.fault == DeviceFault::link_lost) {
    st.fault_message =
        "the HID device went away" + (polling_.reconnect_error().empty()
                                          ? std::string()
                                          : "; reconnecting: " + polling_.reconnect_error());
  }
  return st;
}
}  // namespace

Result<std::unique_ptr<SampleSource>> open_hid_source(const std::string& path,
                                                      const DeviceSourceOptions& options) {
  return HidSource::create(path, options);
}

}  // namespace swingspin::rig
