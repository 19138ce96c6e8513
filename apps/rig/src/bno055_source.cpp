#include "swingspin/rig/bno055_source.hpp"

#include <optional>
#include <utility>

#include "device_common.hpp"
#include "swingspin/drivers/bno055.hpp"
#include "swingspin/drivers/rt_loop.hpp"
#include "swingspin/rig/text.hpp"

namespace swingspin::rig {
namespace {

using detail::device_up;
using detail::driver_detail;
using detail::serial_opener;
using detail::up_name;

class Bno055Source final : public detail::PolledSensorSource<drivers::Bno055Sensor> {
 public:
  static Result<std::unique_ptr<SampleSource>> create(const std::string& port,
                                                      const DeviceSourceOptions& o);

  [[nodiscard]] SourceStatus status() const override;
  [[nodiscard]] SourceKind kind() const noexcept override { return SourceKind::bno055; }
  [[nodiscard]] double nominal_rate_hz() const noexcept override {
    return sensor_->options().sample_rate_hz;
  }
  Status save_sensor_profile(const std::string& path) override;

 private:
  Bno055Source() = default;
  std::string port_;
};

Result<std::unique_ptr<SampleSource>> Bno055Source::create(const std::string& port,
                                                           const DeviceSourceOptions& o) {
  drivers::Bno055Options bo;
  if (o.bno055_mode == "ndof") {
    bo.mode = drivers::Bno055FusionMode::ndof;
  } else if (o.bno055_mode == "imu") {
    bo.mode = drivers::Bno055FusionMode::imu;
  } else {
    return Error{ErrorCode::out_of_range,
                 "--bno055-mode " + o.bno055_mode + ": must be ndof or imu"};
  }
  if (!o.bno055_placement.empty()) {
    auto remap = drivers::bno055::parse_axis_remap(o.bno055_placement);
    if (!remap) {
      return Error{ErrorCode::out_of_range,
                   "--bno055-placement " + o.bno055_placement + ": " + remap.error().message};
    }
    bo.axis_remap = *remap;
  }
  // The fusion runs on the remapped axes; the driver turns each sample back
  // into the chip's own axes, which the segment calibration expects.
  bo.output_axes = drivers::Bno055OutputAxes::chip;
  if (!o.bno055_profile.empty()) {
    bo.calibration_file = o.bno055_profile;
  }
  drivers::SerialOptions so;
  so.port = port;
  so.baud = o.baud != 0 ? o.baud : 115200;
  const drivers::ByteStreamOpener opener = serial_opener(so);
  auto stream = opener();
  if (!stream) {
    // The serial port's message names the port already.
    return Error{stream.error().code, "BNO055: " + stream.error().message};
  }
  const std::string stream_name = (*stream)->name();
  std::unique_ptr<Bno055Source> s(new Bno055Source());
  auto sensor = drivers::Bno055Sensor::open(std::move(stream).value(), opener, s->clock_, bo);
  if (!sensor) {
    return Error{sensor.error().code,
                 "BNO055 on " + port + ": " +
                     driver_detail(sensor.error().message, "bno055 on " + stream_name)};
  }
  s->sensor_ = std::move(sensor).value();
  s->port_ = port;
  s->up_ = device_up(o);
  s->description_ = "BNO055 on " + port + " (" + o.bno055_mode + ", " +
                    format("%.0f Hz", bo.sample_rate_hz) + ", world " + up_name(s->up_);
  if (!o.bno055_placement.empty()) {
    s->description_ += "; placement " + o.bno055_placement + " (remap " +
                       drivers::bno055::format_axis_remap(bo.axis_remap) +
                       "), read in the chip's own axes";
  }
  if (!o.bno055_profile.empty()) {
    s->description_ += "; calibration profile restored from " + o.bno055_profile;
  }
  s->description_ += ")";
  return std::unique_ptr<SampleSource>(std::move(s));
}

Status Bno055Source::save_sensor_profile(const std::string& path) {
  const std::optional<drivers::bno055::CalibrationStatus> c = sensor_->calibration();
  if (!c || c->sys < 3) {
    return Error{
        ErrorCode::out_of_range,
        "BNO055 on " + port_ + ": calibration profile not saved to " + path +
            (c ? format(": the chip is not fully calibrated yet (sys %u gyr %u acc %u mag %u; "
                        "sys 3 is needed): keep it still, then turn it slowly about each axis "
                        "and hold it in a few orientations",
                        c->sys, c->gyr, c->acc, c->mag)
               : std::string(": no calibration status read from the chip yet"))};
  }
  if (Status st = sensor_->save_calibration(path); !st) {
    return Error{st.error().code,
                 "BNO055 on " + port_ + ": " + driver_detail(st.error().message, sensor_->name())};
  }
  return {};
}

SourceStatus Bno055Source::status() const {
  SourceStatus st = driver_status();
  st.fault_message = sensor_->fault_message();
  if (!polling_.reconnect_error().empty()) {
    st.fault_message += (st.fault_message.empty() ? "" : "; ") + std::string("reconnecting: ") +
                        polling_.reconnect_error();
  }
  if (std::optional<drivers::bno055::CalibrationStatus> c = sensor_->calibration()) {
    st.sensor_calibration = c->sys;
    st.calibration_detail = format("sys %u gyr %u acc %u mag %u", c->sys, c->gyr, c->acc, c->mag);
  }
  return st;
}
}  // namespace

Result<std::unique_ptr<SampleSource>> open_bno055_source(const std::string& port,
                                                         const DeviceSourceOptions& options) {
  return Bno055Source::create(port, options);
}

}  // namespace swingspin::rig
