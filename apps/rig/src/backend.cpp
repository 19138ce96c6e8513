#include "swingspin/rig/backend.hpp"

#include <cstdio>
#include <memory>
#include <utility>

#include "swingspin/drivers/bridge.hpp"
#include "swingspin/drivers/dynamixel.hpp"
#include "swingspin/drivers/gpio.hpp"
#include "swingspin/drivers/maestro.hpp"
#include "swingspin/drivers/serial_port.hpp"
#include "swingspin/rigfile/devices.hpp"

namespace swingspin::rig {
namespace {

int default_baud(BusKind kind) {
  return kind == BusKind::dynamixel ? 57600 : 115200;
}

/// Opens the port (at open and at every reconnect); `opened` says where it
/// resolved to and through which backend, for the user.
drivers::StreamOpener serial_opener(const std::string& port, int baud,
                                    const std::shared_ptr<std::string>& opened) {
  return [port, baud, opened]() -> Result<std::unique_ptr<drivers::ByteStream>> {
    drivers::SerialOptions so;
    so.port = port;
    so.baud = baud;
    auto p = drivers::open_serial(so);
    if (!p) {
      return p.error();
    }
    *opened = (*p)->device_path() == port ? port : port + " -> " + (*p)->device_path();
    *opened += " (" + std::string((*p)->backend()) + ", " + std::to_string(baud) + " baud)";
    return std::unique_ptr<drivers::ByteStream>(std::move(p).value());
  };
}

Result<HardwareParts> open_servos(const RigDescription& rig, const rigfile::ServoPortConfig& c) {
  const BusKind kind = rig.joints[0].servo.bus;
  for (const JointSpec& j : rig.joints) {
    if (j.servo.bus != kind) {
      return Error{ErrorCode::out_of_range, "the joints are on different buses (" +
                                                std::string(to_string(kind)) + " and " +
                                                std::string(to_string(j.servo.bus)) +
                                                "): one servo controller drives all three"};
    }
  }
  const int baud = c.baud != 0 ? c.baud : default_baud(kind);
  auto opened = std::make_shared<std::string>(c.port);
  drivers::StreamOpener opener = serial_opener(c.port, baud, opened);
  HardwareParts parts;
  switch (kind) {
    case BusKind::maestro: {
      drivers::MaestroOptions mo;
      mo.framing.protocol = c.protocol == "pololu" ? drivers::maestro::Protocol::pololu
                                                   : drivers::maestro::Protocol::compact;
      mo.framing.device_number = static_cast<std::uint8_t>(c.device_number);
      mo.framing.crc = c.crc;
      mo.baud = baud;
      auto bus = drivers::MaestroBus::open(rig, nullptr, opener, mo);
      if (!bus) {
        return Error{bus.error().code, "Maestro on " + *opened + ": " + bus.error().message};
      }
      parts.bus = std::move(bus).value();
      parts.description = "Maestro on " + *opened;
      return parts;
    }
    case BusKind::dynamixel: {
      drivers::DynamixelOptions dx;
      dx.baud = baud;
      auto bus = drivers::DynamixelBus::open(rig, nullptr, opener, dx);
      if (!bus) {
        return Error{bus.error().code, "Dynamixel bus on " + *opened + ": " + bus.error().message};
      }
      parts.bus = std::move(bus).value();
      parts.description = "Dynamixel bus on " + *opened;
      return parts;
    }
    case BusKind::bridge_pwm: {
      drivers::BridgeOptions bo;
      bo.baud = baud;
      auto bus = drivers::BridgeBus::open(rig, nullptr, opener, bo);
      if (!bus) {
        return Error{bus.error().code,
                     "the firmware bridge on " + *opened + ": " + bus.error().message};
      }
      parts.bus = std::move(bus).value();
      parts.description = "the firmware bridge on " + *opened;
      return parts;
    }
  }
  return Error{ErrorCode::out_of_range, "unknown servo bus kind"};
}

}  // namespace

Result<std::unique_ptr<RigSession>> open_session(const RigDescription& rig,
                                                 const std::string& rig_path,
                                                 const BackendOptions& backend,
                                                 const SessionOptions& options) {
  if (!wants_hardware(backend)) {
    SessionOptions so = options;
    if (backend.assumed_start_rad) {
      so.sim.initial_angles_rad = *backend.assumed_start_rad;
    }
    return RigSession::open_simulated(rig, so);
  }
  rigfile::RigDevices devices;
  if (!rig_path.empty()) {
    auto d = rigfile::load_rig_devices(rig_path);
    if (!d) {
      return d.error();
    }
    devices = std::move(d).value();
  }
  rigfile::ServoPortConfig servo = devices.servos.value_or(rigfile::ServoPortConfig{});
  if (!backend.port.empty()) {
    servo.port = backend.port;
  }
  if (backend.baud != 0) {
    servo.baud = backend.baud;
  }
  if (servo.port.empty()) {
    return Error{ErrorCode::not_found,
                 "no servo port: give --port PORT (a path or usb:VID:PID), or [devices.servos] "
                 "port in the rig file " +
                     rig_path};
  }
  // The e-stop and the power line first: no motion without them when the
  // rig file asks for them, and powered servos before the bus is probed.
  std::unique_ptr<DigitalInput> estop;
  std::string estop_name;
  std::string notes;
  if (devices.estop) {
    drivers::GpioInputConfig gc;
    gc.chip = devices.estop->chip;
    gc.line = devices.estop->line;
    gc.active_low = devices.estop->active_low;
    gc.debounce.release_stable_s = devices.estop->debounce_s;
    auto in = drivers::open_gpio_input(gc);
    if (!in) {
      if (devices.estop_required) {
        return Error{in.error().code,
                     "the rig file requires an e-stop, and it cannot be opened (no hardware "
                     "motion without it): " +
                         in.error().message};
      }
      notes += "; no e-stop (" + in.error().message + ")";
    } else {
      estop_name = (*in)->description();
      notes += "; e-stop " + estop_name;
      estop = std::move(in).value();
    }
  }
  std::unique_ptr<DigitalOutput> power;
  if (devices.power_enable) {
    drivers::GpioOutputConfig gc;
    gc.chip = devices.power_enable->chip;
    gc.line = devices.power_enable->line;
    gc.active_low = devices.power_enable->active_low;
    auto out = drivers::open_gpio_output(gc);
    if (!out) {
      return Error{out.error().code, "servo power enable: " + out.error().message};
    }
    notes += "; power " + (*out)->description();
    power = std::move(out).value();
  }
  // Nothing powered or probed while the e-stop is pressed.
  if (estop && estop->asserted()) {
    return Error{ErrorCode::out_of_range,
                 "the e-stop (" + estop_name +
                     ") is pressed: release it, then start again (nothing was powered)"};
  }
  if (power) {
    power->set(true);
  }
  auto parts = open_servos(rig, servo);
  if (!parts) {
    if (power) {
      power->set(false);
    }
    return parts.error();
  }
  parts->estop = std::move(estop);
  parts->power = std::move(power);
  parts->description += notes;
  // Hobby servos cannot be read back: where the servos are is the pulse
  // the controller last sent, if it sends one; else the assumed pose.
  std::optional<JointAngles> start = backend.assumed_start_rad;
  if (!start && !parts->bus->has_position_feedback() && !parts->bus->read_positions()) {
    start = JointAngles{0.0, 0.0, 0.0};
    parts->description += "; servos assumed at the zero pose";
  }
  return RigSession::open_hardware(rig, options, std::move(parts).value(), start);
}

}  // namespace swingspin::rig
