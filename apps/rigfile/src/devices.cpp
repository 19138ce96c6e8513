#include "swingspin/rigfile/devices.hpp"

#include <cmath>
#include <string>
#include <utility>

#include <toml++/toml.h>

#include "toml_fields.hpp"

namespace swingspin::rigfile {
namespace {

using detail::TableReader;

// Baud rates a serial servo controller or sensor may use: the standard
// termios rates and the Dynamixel's (up to 4.5 Mbps).
bool plausible_baud(std::int64_t baud) {
  return baud >= 1200 && baud <= 4'500'000;
}

Result<int> read_baud(const TableReader& t) {
  auto baud = t.integer_or("baud", 0);
  if (!baud) {
    return baud.error();
  }
  if (*baud != 0 && !plausible_baud(*baud)) {
    return t.error(ErrorCode::out_of_range, "baud",
                   "must be a baud rate within 1200..4500000, got " + std::to_string(*baud));
  }
  return static_cast<int>(*baud);
}

Result<std::string> read_port(const TableReader& t, bool required) {
  auto port = required ? t.string("port") : t.string_or("port", "");
  if (!port) {
    return port.error();
  }
  if (required && port->empty()) {
    return t.error(ErrorCode::out_of_range, "port",
                   "must name a serial port (e.g. \"/dev/ttyACM0\") or a USB identity "
                   "(\"usb:VID:PID\"), got \"\"");
  }
  return port;
}

Result<ServoPortConfig> read_servos(const TableReader& t) {
  if (auto keys = t.check_keys({"port", "baud", "protocol", "device_number", "crc"}); !keys) {
    return keys.error();
  }
  ServoPortConfig c;
  auto port = read_port(t, true);
  if (!port) {
    return port.error();
  }
  c.port = std::move(*port);
  auto baud = read_baud(t);
  if (!baud) {
    return baud.error();
  }
  c.baud = *baud;
  auto protocol = t.string_or("protocol", "compact");
  if (!protocol) {
    return protocol.error();
  }
  if (*protocol != "compact" && *protocol != "pololu") {
    return t.error(ErrorCode::out_of_range, "protocol",
                   "must be \"compact\" or \"pololu\" (the Maestro's serial protocols), got \"" +
                       *protocol + "\"");
  }
  c.protocol = std::move(*protocol);
  auto device = t.integer_or("device_number", 12);
  if (!device) {
    return device.error();
  }
  if (*device < 0 || *device > 127) {
    return t.error(
        ErrorCode::out_of_range, "device_number",
        "must be within 0..127 (a Maestro device number), got " + std::to_string(*device));
  }
  c.device_number = static_cast<int>(*device);
  auto crc = t.boolean_or("crc", false);
  if (!crc) {
    return crc.error();
  }
  c.crc = *crc;
  return c;
}

Result<SensorPortConfig> read_sensor(const TableReader& t) {
  if (auto keys = t.check_keys({"driver", "port", "baud", "mode", "placement", "calibration_file"});
      !keys) {
    return keys.error();
  }
  SensorPortConfig c;
  auto driver = t.string("driver");
  if (!driver) {
    return driver.error();
  }
  if (*driver != "bno055" && *driver != "hid" && *driver != "bridge") {
    return t.error(ErrorCode::out_of_range, "driver",
                   "must be \"bno055\", \"hid\" or \"bridge\", got \"" + *driver + "\"");
  }
  c.driver = std::move(*driver);
  auto port = read_port(t, c.driver == "bno055");
  if (!port) {
    return port.error();
  }
  c.port = std::move(*port);
  auto baud = read_baud(t);
  if (!baud) {
    return baud.error();
  }
  c.baud = *baud;
  auto mode = t.string_or("mode", "ndof");
  if (!mode) {
    return mode.error();
  }
  if (*mode != "ndof" && *mode != "imu") {
    return t.error(
        ErrorCode::out_of_range, "mode",
        "must be \"ndof\" (with the magnetometer) or \"imu\" (without), got \"" + *mode + "\"");
  }
  c.mode = std::move(*mode);
  auto placement = t.string_or("placement", "");
  if (!placement) {
    return placement.error();
  }
  if (!placement->empty() && (placement->size() != 2 || (*placement)[0] != 'P' ||
                              (*placement)[1] < '0' || (*placement)[1] > '7')) {
    return t.error(ErrorCode::out_of_range, "placement",
                   "must be one of the BNO055 placements \"P0\"..\"P7\" (datasheet 3.4), got \"" +
                       *placement + "\"");
  }
  c.placement = std::move(*placement);
  auto calibration = t.string_or("calibration_file", "");
  if (!calibration) {
    return calibration.error();
  }
  c.calibration_file = std::move(*calibration);
  return c;
}

Result<GpioLineConfig> read_gpio(const TableReader& t, bool is_estop) {
  Status keys = is_estop ? t.check_keys({"chip", "line", "active_low", "debounce_ms", "required"})
                         : t.check_keys({"chip", "line", "active_low"});
  if (!keys) {
    return keys.error();
  }
  GpioLineConfig c;
  auto chip = t.string("chip");
  if (!chip) {
    return chip.error();
  }
  auto line = t.string("line");
  if (!line) {
    return line.error();
  }
  if (chip->empty()) {
    return t.error(ErrorCode::out_of_range, "chip",
                   "must name a GPIO chip (e.g. \"gpiochip0\"), got \"\"");
  }
  if (line->empty()) {
    return t.error(ErrorCode::out_of_range, "line",
                   "must name a GPIO line (e.g. \"ESTOP\"), got \"\"");
  }
  c.chip = std::move(*chip);
  c.line = std::move(*line);
  auto active_low = t.boolean_or("active_low", true);
  if (!active_low) {
    return active_low.error();
  }
  c.active_low = *active_low;
  if (is_estop) {
    auto debounce_ms = t.number_or("debounce_ms", 10.0);
    if (!debounce_ms) {
      return debounce_ms.error();
    }
    if (*debounce_ms < 0.0 || *debounce_ms > 1000.0) {
      return t.error(ErrorCode::out_of_range, "debounce_ms",
                     "must be within 0..1000 ms, got " + detail::format_number(*debounce_ms));
    }
    c.debounce_s = *debounce_ms / 1000.0;
  }
  return c;
}

}  // namespace

Result<RigDevices> parse_rig_devices(std::string_view toml_text, const std::string& source_name) {
  if (auto shape = detail::check_toml_shape(toml_text, source_name); !shape) {
    return shape.error();
  }
  toml::table document;
  try {
    document = toml::parse(toml_text, std::string_view(source_name));
  } catch (const toml::parse_error& e) {
    return detail::located_error(ErrorCode::parse, source_name, e.source().begin.line,
                                 std::string("TOML syntax error: ") + std::string(e.description()));
  }
  RigDevices devices;
  const TableReader root(document, "", "", source_name);
  if (!root.has("devices")) {
    return devices;
  }
  auto d = root.table("devices");
  if (!d) {
    return d.error();
  }
  if (auto keys = d->check_keys({"servos", "sensor", "estop", "power_enable"}); !keys) {
    return keys.error();
  }
  if (d->has("servos")) {
    auto t = d->table("servos");
    if (!t) {
      return t.error();
    }
    auto servos = read_servos(*t);
    if (!servos) {
      return servos.error();
    }
    devices.servos = std::move(*servos);
  }
  if (d->has("sensor")) {
    auto t = d->table("sensor");
    if (!t) {
      return t.error();
    }
    auto sensor = read_sensor(*t);
    if (!sensor) {
      return sensor.error();
    }
    devices.sensor = std::move(*sensor);
  }
  if (d->has("estop")) {
    auto t = d->table("estop");
    if (!t) {
      return t.error();
    }
    auto estop = read_gpio(*t, true);
    if (!estop) {
      return estop.error();
    }
    auto required = t->boolean_or("required", true);
    if (!required) {
      return required.error();
    }
    devices.estop = std::move(*estop);
    devices.estop_required = *required;
  }
  if (d->has("power_enable")) {
    auto t = d->table("power_enable");
    if (!t) {
      return t.error();
    }
    auto power = read_gpio(*t, false);
    if (!power) {
      return power.error();
    }
    devices.power_enable = std::move(*power);
  }
  return devices;
}

Result<RigDevices> load_rig_devices(const std::string& path) {
  auto text = detail::read_text_file(path, detail::kMaxTomlFileBytes, "rig file");
  if (!text) {
    return text.error();
  }
  return parse_rig_devices(*text, path);
}

}  // namespace swingspin::rigfile
