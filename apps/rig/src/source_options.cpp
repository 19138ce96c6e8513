#include "swingspin/rig/source_options.hpp"

#include <filesystem>
#include <system_error>
#include <utility>

#include "swingspin/rig/bno055_source.hpp"
#include "swingspin/rig/bridge_source.hpp"
#include "swingspin/rig/device_source.hpp"
#include "swingspin/rig/hid_source.hpp"
#include "swingspin/rig/paired_source.hpp"
#include "swingspin/rigfile/devices.hpp"

namespace swingspin::rig {

std::string conflicting_source_options(const SourceOptions& options) {
  std::vector<std::string> given;
  if (!options.port.empty()) {
    given.emplace_back("--port");
  }
  if (options.hid) {
    given.emplace_back("--hid");
  }
  if (!options.bridge_port.empty()) {
    given.emplace_back("--bridge");
  }
  if (given.size() > 1) {
    std::string names = given[0];
    for (std::size_t i = 1; i < given.size(); ++i) {
      names += (i + 1 == given.size() ? " and " : ", ") + given[i];
    }
    return names + " name " + (given.size() == 2 ? "two" : "three") + " sensors: give one";
  }
  const bool sternum = !options.sternum_port.empty() || options.sternum_hid.has_value();
  if (!options.sternum_port.empty() && options.sternum_hid) {
    return "--sternum-port and --sternum-hid name two sternum sensors: give one";
  }
  if (sternum && !options.bridge_port.empty()) {
    return "--sternum-port / --sternum-hid go with a humerus sensor on --port or --hid (the "
           "bridge's IMU is fused in a Y-up world of its own)";
  }
  if (sternum && given.empty() && !options.hardware) {
    return "--sternum-port / --sternum-hid need the humerus sensor on --port, --hid or "
           "--hardware (the simulated rig has --two-sensors)";
  }
  if (options.hid && options.sternum_hid && *options.hid == *options.sternum_hid) {
    return "--hid and --sternum-hid name the same HID sensor: give both their paths";
  }
  if (!options.sternum_port.empty() && options.sternum_port == options.port) {
    return "--sternum-port: " + options.sternum_port + " is the humerus sensor's --port too";
  }
  if ((!given.empty() || options.hardware) && options.sim_options_given) {
    return "the simulated rig's options (--motion, --two-sensors, --raw, --typical-errors, "
           "--mount-error-deg, --pace, ...) do not apply to a sensor on --port, --hid, "
           "--bridge or --hardware";
  }
  return {};
}

bool is_usage_error(const Error& e) {
  return e.code == ErrorCode::out_of_range && e.message.starts_with("--");
}

namespace {

/// `file` as named in the rig file at `rig_path`: a relative path is taken
/// from the rig file's folder.
std::string beside_rig_file(const std::string& file, const std::string& rig_path) {
  const std::filesystem::path p(file);
  if (p.is_absolute()) {
    return file;
  }
  return (std::filesystem::path(rig_path).parent_path() / p).lexically_normal().string();
}

/// The --bno055-* options given, by name ("--bno055-mode, --bno055-placement").
std::string bno055_options_given(const SourceOptions& o) {
  std::vector<std::string> names;
  if (!o.bno055_mode.empty()) {
    names.emplace_back("--bno055-mode");
  }
  if (!o.bno055_placement.empty()) {
    names.emplace_back("--bno055-placement");
  }
  if (!o.bno055_profile.empty()) {
    names.emplace_back("--bno055-profile");
  }
  if (o.save_bno055_profile) {
    names.emplace_back("--save-bno055-profile");
  }
  std::string out;
  for (const std::string& n : names) {
    out += (out.empty() ? "" : ", ") + n;
  }
  return out;
}

}  // namespace

Result<ResolvedSourceOptions> resolve_source_options(const SourceOptions& cli,
                                                     const std::string& rig_path) {
  ResolvedSourceOptions r;
  r.options = cli;
  SourceOptions& o = r.options;
  const bool named = !o.port.empty() || o.hid || !o.bridge_port.empty();
  const bool save_to_rig_file = o.save_bno055_profile && o.save_bno055_profile->empty();
  std::optional<rigfile::RigDevices> devices;
  if ((o.hardware || !o.port.empty() || !o.bridge_port.empty() || save_to_rig_file) &&
      !rig_path.empty()) {
    auto d = rigfile::load_rig_devices(rig_path);
    if (!d) {
      return d.error();
    }
    devices = std::move(d).value();
  }
  const std::optional<rigfile::SensorPortConfig> rig_sensor =
      devices ? devices->sensor : std::nullopt;

  if (o.hardware && !named) {
    if (!rig_sensor) {
      return Error{ErrorCode::not_found,
                   "--hardware: the rig file " + (rig_path.empty() ? "(none)" : rig_path) +
                       " has no [devices.sensor] section, so it names no sensor to open: add "
                       "one (driver, port, ...; rigs/README.md, \"[devices]\"), or name the "
                       "sensor with --port, --hid or --bridge"};
    }
    if (rig_sensor->driver == "bno055") {
      o.port = rig_sensor->port;
    } else if (rig_sensor->driver == "hid") {
      o.hid = rig_sensor->port;
    } else {
      o.bridge_port = rig_sensor->port;
      if (o.bridge_port.empty() && devices->servos) {
        // One board: the servo line's port, at its baud unless given.
        o.bridge_port = devices->servos->port;
        if (o.baud == 0 && rig_sensor->baud == 0) {
          o.baud = devices->servos->baud;
        }
      }
      if (o.bridge_port.empty()) {
        return Error{ErrorCode::not_found,
                     "--hardware: the rig file " + rig_path +
                         " has [devices.sensor] driver \"bridge\" without a port, and no "
                         "[devices.servos] port either: name the bridge's serial port in one "
                         "of them, or give --bridge PORT"};
      }
    }
    if (rig_sensor->driver != "bno055") {
      std::vector<std::string> ignored;
      if (rig_sensor->mode != "ndof") {
        ignored.emplace_back("mode");
      }
      if (!rig_sensor->placement.empty()) {
        ignored.emplace_back("placement");
      }
      if (!rig_sensor->calibration_file.empty()) {
        ignored.emplace_back("calibration_file");
      }
      if (!ignored.empty()) {
        std::string keys;
        for (const std::string& k : ignored) {
          keys += (keys.empty() ? "" : ", ") + k;
        }
        r.warnings.push_back(rig_path + ": [devices.sensor] " + keys +
                             " apply to a BNO055 only; ignored for driver \"" + rig_sensor->driver +
                             "\"");
      }
    }
  }

  const bool bno055 = !o.port.empty();
  std::string rig_profile;  // the rig file's calibration_file, resolved
  if (bno055 && rig_sensor && rig_sensor->driver == "bno055") {
    if (o.baud == 0) {
      o.baud = rig_sensor->baud;
    }
    if (o.bno055_mode.empty()) {
      o.bno055_mode = rig_sensor->mode;
    }
    if (o.bno055_placement.empty()) {
      o.bno055_placement = rig_sensor->placement;
    }
    if (!rig_sensor->calibration_file.empty()) {
      rig_profile = beside_rig_file(rig_sensor->calibration_file, rig_path);
      if (o.bno055_profile.empty()) {
        std::error_code ec;
        if (std::filesystem::exists(rig_profile, ec)) {
          o.bno055_profile = rig_profile;
        } else {
          r.warnings.push_back(
              rig_path + ": [devices.sensor] calibration_file " + rig_profile +
              " does not exist yet: the BNO055 calibrates from scratch (save a profile with "
              "--save-bno055-profile once it is fully calibrated)");
        }
      }
    }
  }
  if (!o.bridge_port.empty() && rig_sensor && rig_sensor->driver == "bridge" && o.baud == 0) {
    o.baud = rig_sensor->baud;
  }

  if (!bno055) {
    if (std::string given = bno055_options_given(cli); !given.empty()) {
      return Error{ErrorCode::out_of_range,
                   given +
                       ": for a BNO055 only (--port, or --hardware with a [devices.sensor] "
                       "of driver \"bno055\"), and the sensor here is " +
                       (o.hid                    ? std::string("a HID sensor")
                        : !o.bridge_port.empty() ? std::string("the firmware bridge's IMU")
                                                 : std::string("the simulated rig's"))};
    }
  }
  if (save_to_rig_file) {
    if (rig_profile.empty()) {
      return Error{ErrorCode::out_of_range,
                   "--save-bno055-profile without a FILE saves to the rig file's "
                   "[devices.sensor] calibration_file, and " +
                       (rig_path.empty() ? std::string("there is no rig file") : rig_path) +
                       " names none (for driver \"bno055\"): give the file"};
    }
    o.save_bno055_profile = rig_profile;
  }
  return r;
}

namespace {

/// The humerus source paired with the sternum sensor the options name (a
/// BNO055 with the humerus's baud and mode but its own chip's placement
/// and no profile: those are the humerus chip's).
Result<std::unique_ptr<SampleSource>> open_sternum(std::unique_ptr<SampleSource> humerus,
                                                   const SourceOptions& options,
                                                   DeviceSourceOptions device) {
  device.bno055_placement.clear();
  device.bno055_profile.clear();
  auto sternum = !options.sternum_port.empty() ? open_bno055_source(options.sternum_port, device)
                                               : open_hid_source(*options.sternum_hid, device);
  if (!sternum) {
    return Error{sternum.error().code, "the sternum sensor: " + sternum.error().message};
  }
  return pair_with_sternum(std::move(humerus), std::move(sternum).value());
}

}  // namespace

Result<std::unique_ptr<SampleSource>> open_source(const RigDescription& rig,
                                                  const SourceOptions& options) {
  if (std::string why = conflicting_source_options(options); !why.empty()) {
    return Error{ErrorCode::out_of_range, why};
  }
  auto up = parse_world_up(options.world_up);
  if (!up) {
    return up.error();
  }
  DeviceSourceOptions device;
  device.up_world = *up;
  device.baud = options.baud;
  device.bno055_mode = options.bno055_mode.empty() ? "ndof" : options.bno055_mode;
  device.bno055_placement = options.bno055_placement;
  device.bno055_profile = options.bno055_profile;
  const bool named = !options.port.empty() || options.hid || !options.bridge_port.empty();
  if (options.hardware && !named) {
    return Error{ErrorCode::out_of_range,
                 "--hardware: the rig file's [devices.sensor] was not read "
                 "(resolve_source_options)"};
  }
  if (!options.port.empty() || options.hid) {
    auto humerus = !options.port.empty() ? open_bno055_source(options.port, device)
                                         : open_hid_source(*options.hid, device);
    if (!humerus || (options.sternum_port.empty() && !options.sternum_hid)) {
      return humerus;
    }
    return open_sternum(std::move(humerus).value(), options, device);
  }
  if (!options.bridge_port.empty()) {
    if (*up && !(*up)->isApprox(Eigen::Vector3d::UnitY())) {
      return Error{
          ErrorCode::out_of_range,
          "--world-up: the bridge's IMU is fused by swingspin's AHRS, whose world is Y up"};
    }
    return open_bridge_source(rig, options.bridge_port, device);
  }
  if (*up && !(*up)->isApprox(Eigen::Vector3d::UnitY())) {
    return Error{ErrorCode::out_of_range,
                 "--world-up: the simulated rig's sensors report in a Y-up world"};
  }
  return open_simulated_source(rig, options.sim);
}

}  // namespace swingspin::rig
