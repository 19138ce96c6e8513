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

class HidSource final : public SampleSource {
 public:
  static Result<std::unique_ptr<SampleSource>> create(const std::string& path,
                                                      const DeviceSourceOptions& o);

  Status poll(std::vector<SourceSample>& out) override;
  [[nodiscard]] SourceStatus status() const override;
  [[nodiscard]] const std::string& description() const noexcept override { return description_; }
  [[nodiscard]] SourceKind kind() const noexcept override { return SourceKind::hid; }
  [[nodiscard]] double nominal_rate_hz() const noexcept override {
    return 1.0 / sensor_->period_s();
  }
  [[nodiscard]] bool paced() const noexcept override { return true; }
  [[nodiscard]] Eigen::Vector3d up_world() const noexcept override { return up_; }
  [[nodiscard]] bool has_thorax_sensor() const noexcept override { return false; }

 private:
  HidSource() = default;
  drivers::SystemClock clock_;
  std::unique_ptr<drivers::HidOrientationSensor> sensor_;
  Eigen::Vector3d up_ = Eigen::Vector3d::UnitZ();
  std::optional<double> last_t_s_;
  double next_reconnect_s_ = 0.0;
  std::string reconnect_error_;
  std::string description_;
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
  s->up_ = device_up(o, false);
  s->description_ = "HID orientation sensor " + path +
                    format(" (%.0f Hz, world ", 1.0 / s->sensor_->period_s()) + up_name(s->up_) +
                    ")";
  return std::unique_ptr<SampleSource>(std::move(s));
}

Status HidSource::poll(std::vector<SourceSample>& out) {
  if (sensor_->fault() == DeviceFault::link_lost && clock_.now_s() >= next_reconnect_s_) {
    Status st = sensor_->reconnect();
    reconnect_error_ = st ? std::string() : st.error().message;
    next_reconnect_s_ = clock_.now_s() + 1.0;
  }
  std::optional<OrientationSample> s = sensor_->read();
  if (s && (!last_t_s_ || s->t_s != *last_t_s_)) {
    last_t_s_ = s->t_s;
    SourceSample o;
    o.t_s = s->t_s;
    o.q_world_imu = s->q_world_imu;
    o.sensor_calibration = s->calibration;
    out.push_back(o);
  }
  return {};
}

SourceStatus HidSource::status() const {
  SourceStatus st;
  st.now_s = clock_.now_s();
  st.age_s = sensor_->age_s();
  st.stale = sensor_->stale();
  st.fault = sensor_->fault();
  if (st.fault == DeviceFault::link_lost) {
    st.fault_message =
        "the HID device went away" +
        (reconnect_error_.empty() ? std::string() : "; reconnecting: " + reconnect_error_);
  }
  return st;
}
}  // namespace

Result<std::unique_ptr<SampleSource>> open_hid_source(const std::string& path,
                                                      const DeviceSourceOptions& options) {
  return HidSource::create(path, options);
}

}  // namespace swingspin::rig
