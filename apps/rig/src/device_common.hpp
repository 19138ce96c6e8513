// What the device sources share (not public): the vertical of a device's
// world, the serial port opener, and message helpers.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "swingspin/core/result.hpp"
#include "swingspin/core/seams.hpp"
#include "swingspin/drivers/rt_loop.hpp"
#include "swingspin/drivers/serial_port.hpp"
#include "swingspin/rig/device_source.hpp"
#include "swingspin/rig/source.hpp"

namespace swingspin::rig::detail {

/// The world's vertical: the one given, else Z up (a BNO055's or a HID
/// sensor's earth frame, on any port).
Eigen::Vector3d device_up(const DeviceSourceOptions& o);

/// Opens the serial port (at open, and again at every reconnect).
std::function<Result<std::unique_ptr<drivers::ByteStream>>()> serial_opener(
    const drivers::SerialOptions& options);

/// "Z up" or "Y up", for a description.
std::string up_name(const Eigen::Vector3d& up);

/// The driver's message without its own prefix `driver_name` ("bno055 on
/// NAME"; the source's own names the port: one "BNO055 on PORT: ..." in the
/// end).
std::string driver_detail(const std::string& message, const std::string& driver_name);

/// What the BNO055 and HID sources do around their driver (a threaded
/// orientation sensor: read(), fault(), reconnect(), age_s(), stale()): a
/// lost link is re-opened from poll() at most once a second (setup-time:
/// it blocks for the driver's reply timeouts, and the display pauses), and
/// only a sample newer than the last one counts.
template <class Sensor>
class SensorPolling {
 public:
  /// Re-opens a lost link when due; then the newest sample, when it is new.
  std::optional<OrientationSample> poll(Sensor& sensor, const Clock& clock) {
    if (sensor.fault() == DeviceFault::link_lost && clock.now_s() >= next_reconnect_s_) {
      Status st = sensor.reconnect();
      reconnect_error_ = st ? std::string() : st.error().message;
      next_reconnect_s_ = clock.now_s() + 1.0;
    }
    std::optional<OrientationSample> s = sensor.read();
    if (!s || (last_t_s_ && s->t_s == *last_t_s_)) {
      return std::nullopt;
    }
    last_t_s_ = s->t_s;
    return s;
  }
  /// The status's part that comes from the driver: now, age, stale, fault.
  SourceStatus status(const Sensor& sensor, const Clock& clock) const {
    SourceStatus st;
    st.now_s = clock.now_s();
    st.age_s = sensor.age_s();
    st.stale = sensor.stale();
    st.fault = sensor.fault();
    return st;
  }
  /// Why the last attempt to re-open the link failed; empty when it did not.
  [[nodiscard]] const std::string& reconnect_error() const noexcept { return reconnect_error_; }

 private:
  std::optional<double> last_t_s_;
  double next_reconnect_s_ = 0.0;
  std::string reconnect_error_;
};

/// The part the BNO055 and HID sources share: one threaded orientation
/// sensor on the system clock, read through SensorPolling, in a world
/// whose vertical the options give. A sample is passed on as the driver
/// gives it (in the sensor's own axes: the BNO055 driver turns a remapped
/// sample back itself, Bno055OutputAxes::chip).
template <class Sensor>
class PolledSensorSource : public SampleSource {
 public:
  Status poll(std::vector<SourceSample>& out) override {
    if (std::optional<OrientationSample> s = polling_.poll(*sensor_, clock_)) {
      SourceSample o;
      o.t_s = s->t_s;
      o.q_world_imu = s->q_world_imu;
      o.sensor_calibration = s->calibration;
      o.stale = false;  // the driver's read() gives no sample while stale
      out.push_back(o);
    }
    return {};
  }
  [[nodiscard]] const std::string& description() const noexcept override { return description_; }
  [[nodiscard]] bool paced() const noexcept override { return true; }
  [[nodiscard]] Eigen::Vector3d up_world() const noexcept override { return up_; }
  [[nodiscard]] bool has_thorax_sensor() const noexcept override { return false; }

 protected:
  /// The status's part that comes from the driver.
  [[nodiscard]] SourceStatus driver_status() const { return polling_.status(*sensor_, clock_); }

  // The clock first: the sensor's reader uses it until the sensor is gone.
  drivers::SystemClock clock_;
  std::unique_ptr<Sensor> sensor_;
  Eigen::Vector3d up_ = Eigen::Vector3d::UnitZ();
  SensorPolling<Sensor> polling_;
  std::string description_;
};

}  // namespace swingspin::rig::detail
