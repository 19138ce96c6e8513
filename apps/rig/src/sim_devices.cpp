#include "swingspin/rig/sim_devices.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <system_error>
#include <thread>

#include "swingspin/core/angles.hpp"
#include "swingspin/drivers/rt_loop.hpp"
#include "swingspin/rig/data.hpp"
#include "swingspin/rigfile/devices.hpp"
#include "swingspin/sim/sim_rig.hpp"
#include "swingspin/sim/wire/bno055_device.hpp"
#include "swingspin/sim/wire/dynamixel_device.hpp"
#include "swingspin/sim/wire/maestro_device.hpp"
#if SWINGSPIN_HAVE_FIRMWARE_SIM
#include "swingspin/sim/firmware/firmware_pty.hpp"
#endif

namespace swingspin::rig {

namespace {

/// The link folder: made when missing (and then removed at the end).
struct LinkFolder {
  std::string path;
  bool made = false;
  LinkFolder() = default;
  LinkFolder(const LinkFolder&) = delete;
  LinkFolder& operator=(const LinkFolder&) = delete;
  LinkFolder(LinkFolder&&) = delete;
  LinkFolder& operator=(LinkFolder&&) = delete;
  ~LinkFolder() {
    if (made) {
      ::rmdir(path.c_str());
    }
  }
};

using sim::wire::WireServer;

bool is_hobby(BusKind bus) {
  return bus == BusKind::maestro || bus == BusKind::bridge_pwm;
}

/// The servo device a rig needs, or an error naming the mix.
Result<std::string> servo_kind(const RigDescription& rig, const std::string& asked) {
  int hobby = 0;
  int dynamixel = 0;
  for (const JointSpec& j : rig.joints) {
    hobby += is_hobby(j.servo.bus) ? 1 : 0;
    dynamixel += j.servo.bus == BusKind::dynamixel ? 1 : 0;
  }
  const std::string rig_kind = hobby == 3 ? "maestro" : dynamixel == 3 ? "dynamixel" : "";
  if (rig_kind.empty()) {
    return Error{ErrorCode::out_of_range,
                 "rig " + rig.name +
                     " mixes hobby servos and Dynamixel joints; the simulator "
                     "serves one servo controller"};
  }
  if (!asked.empty() && asked != rig_kind) {
    return Error{ErrorCode::out_of_range,
                 "--servos " + asked + " does not fit rig " + rig.name + ", whose joints are " +
                     (rig_kind == "maestro" ? "hobby servos (use maestro)"
                                            : "Dynamixel servos (use dynamixel)")};
  }
  return rig_kind;
}

std::optional<std::uint8_t> dynamixel_baud_index(int baud) {
  for (std::uint8_t i = 0; i < 8; ++i) {
    if (sim::wire::dynamixel_baud(i) == baud) {
      return i;
    }
  }
  return std::nullopt;
}

Status make_link_dir(const std::string& path, bool& made) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (!S_ISDIR(st.st_mode)) {
      return Error{ErrorCode::io, "link folder " + path + " exists and is not a folder"};
    }
    return {};
  }
  if (::mkdir(path.c_str(), 0755) != 0) {
    const int e = errno;
    return Error{ErrorCode::io, "cannot make the link folder " + path + ": " + std::strerror(e)};
  }
  made = true;
  return {};
}

}  // namespace

struct SimDevices::LinkDir : LinkFolder {};

namespace {

/// The trunk's orientation in the world (SimDevicesOptions), for both
/// sensors, and the sternum sensor when asked for.
void set_trunk(const SimDevicesOptions& options, sim::SimConfig& config) {
  const Rotation q_world_thorax =
      Rotation::from_unit_axis_angle(Eigen::Vector3d::UnitY(), deg_to_rad(options.trunk_turn_deg)) *
      Rotation::from_unit_axis_angle(Eigen::Vector3d::UnitZ(), -deg_to_rad(options.trunk_lean_deg));
  config.imu.q_world_thorax = q_world_thorax;
  if (options.sternum_sensor) {
    sim::SimImuConfig thorax = config.imu;
    thorax.seed = config.imu.seed + 1;
    thorax.q_mount_error = Rotation::identity();
    config.thorax_imu = thorax;
  }
}

}  // namespace

std::unique_ptr<SimDevices> SimDevices::start(const RigDescription& rig,
                                              const std::string& rig_path,
                                              const SimDevicesOptions& given,
                                              std::optional<SimDevicesError>& error) {
  auto fail = [&error](const Error& e, bool usage) {
    error = SimDevicesError{e, usage};
    return std::unique_ptr<SimDevices>();
  };
  std::unique_ptr<SimDevices> d(new SimDevices());
  SimDevicesOptions& options = d->options_;
  options = given;
  Result<std::string> kind = servo_kind(rig, options.servos);
  if (!kind) {
    return fail(kind.error(), true);
  }
  // The servo line as the rig file's [devices.servos] sets it up; the
  // options win.
  Result<rigfile::RigDevices> rig_devices = rigfile::load_rig_devices(rig_path);
  if (!rig_devices) {
    return fail(rig_devices.error(), false);
  }
  if (rig_devices->servos) {
    if (options.baud == 0) {
      options.baud = rig_devices->servos->baud;
    }
    options.maestro_crc = options.maestro_crc || rig_devices->servos->crc;
  }
  const std::string sensor = options.sensor.empty() ? "bno055" : options.sensor;
  if (options.link_dir.empty()) {
    return fail(Error{ErrorCode::out_of_range, "no link folder given"}, true);
  }
  d->dir_ = std::make_unique<LinkDir>();
  d->dir_->path = options.link_dir;
  if (Status made = make_link_dir(d->dir_->path, d->dir_->made); !made) {
    return fail(made.error(), false);
  }

  sim::SimConfig sim_config;
  if (options.typical_imu) {
    sim_config.imu = sim::typical_imu_config(options.seed);
  } else {
    sim_config.imu.seed = options.seed;
  }
  set_trunk(options, sim_config);
  Result<std::unique_ptr<sim::SimRig>> sim_rig = sim::SimRig::create(rig, sim_config);
  if (!sim_rig) {
    return fail(sim_rig.error(), false);
  }
  sim::wire::WireServerConfig wire;
  wire.pace = options.pace;
  wire.seed = options.seed;
  if (options.realtime_priority > 0) {
    wire.realtime_priority = options.realtime_priority;
  }
  Result<std::unique_ptr<WireServer>> created = WireServer::create(std::move(*sim_rig), wire);
  if (!created) {
    return fail(created.error(), true);
  }
  d->server_ = std::move(created).value();
  WireServer& server = *d->server_;

  std::unique_ptr<sim::wire::WireDevice> servo_device;
  std::string servo_detail;
  if (*kind == "maestro") {
    sim::wire::MaestroDeviceConfig config = sim::wire::maestro_config_for(rig);
    config.crc = options.maestro_crc;
    if (options.maestro_channels != 0) {
      config.channel_count = options.maestro_channels;
      config.channels.resize(static_cast<std::size_t>(config.channel_count));
    }
    if (options.baud != 0) {
      config.baud = options.baud;
    }
    auto device = sim::wire::MaestroDevice::create(server.rig().bus(), config);
    if (!device) {
      return fail(device.error(), true);
    }
    servo_device = std::move(device).value();
    servo_detail = "Pololu Maestro, " + std::to_string(config.channel_count) + " channels, " +
                   std::to_string(config.baud) + " baud, device " +
                   std::to_string(config.device_number) + (config.crc ? ", CRC-7" : "");
  } else {
    sim::wire::DynamixelDeviceConfig config;
    if (options.baud != 0) {
      const std::optional<std::uint8_t> index = dynamixel_baud_index(options.baud);
      if (!index) {
        return fail(Error{ErrorCode::out_of_range,
                          "--baud " + std::to_string(options.baud) +
                              " is no Dynamixel rate (9600, 57600, 115200, 1000000, 2000000, "
                              "3000000, 4000000, 4500000)"},
                    true);
      }
      config.baud_index = *index;
    }
    auto device = sim::wire::DynamixelDevice::create(server.rig().bus(), config);
    if (!device) {
      return fail(device.error(), true);
    }
    std::string ids;
    for (const JointSpec& j : rig.joints) {
      ids += (ids.empty() ? "" : ", ") + std::to_string(j.servo.channel);
    }
    servo_detail = "Dynamixel Protocol 2.0, ids " + ids + ", " +
                   std::to_string(sim::wire::dynamixel_baud(config.baud_index).value_or(0)) +
                   " baud";
    servo_device = std::move(device).value();
  }
  const std::string servo_name(servo_device->name());
  auto servo_id = server.add_device(std::move(servo_device), d->dir_->path + "/" + servo_name);
  if (!servo_id) {
    return fail(servo_id.error(), false);
  }
  d->devices_.push_back(ServedDevice{*servo_id, servo_name, servo_detail});

  if (sensor == "bno055") {
    sim::wire::Bno055DeviceConfig config;
    config.seed = options.seed;
    if (Status ok = sim::wire::Bno055Device::check(config); !ok) {
      return fail(ok.error(), true);
    }
    auto device = std::make_unique<sim::wire::Bno055Device>(server.rig().imu(), config);
    auto id = server.add_device(std::move(device), d->dir_->path + "/bno055");
    if (!id) {
      return fail(id.error(), false);
    }
    d->devices_.push_back(
        ServedDevice{*id, "bno055", "Bosch BNO055 on its UART, 115200 baud, on the humerus"});
  }
  if (options.sternum_sensor) {
    if (sensor != "bno055") {
      return fail(Error{ErrorCode::out_of_range,
                        "--sternum-sensor goes with the humerus's BNO055 (not --sensor none)"},
                  true);
    }
    sim::wire::Bno055DeviceConfig config;
    config.seed = options.seed + 1;
    auto device = std::make_unique<sim::wire::Bno055Device>(*server.rig().thorax_imu(), config);
    auto id = server.add_device(std::move(device), d->dir_->path + "/sternum_bno055");
    if (!id) {
      return fail(id.error(), false);
    }
    d->devices_.push_back(ServedDevice{*id, "bno055_sternum",
                                       "Bosch BNO055 on its UART, 115200 baud, on the sternum"});
  }

  sim::wire::LinkFaults faults;
  faults.to_device = {options.corrupt_rate, options.drop_rate};
  faults.from_device = faults.to_device;
  faults.added_latency_s = options.latency_ms * 1e-3;
  faults.jitter_s = options.jitter_ms * 1e-3;
  for (const ServedDevice& served : d->devices_) {
    if (Status ok = server.set_faults(served.id, faults); !ok) {
      return fail(ok.error(), true);
    }
  }
  if (Status ok = server.start(); !ok) {
    return fail(ok.error(), false);
  }
  return d;
}

SimDevices::~SimDevices() {
  stop();
  server_.reset();  // the links go first, then the folder (dir_)
}

std::string SimDevices::path(sim::wire::DeviceId id) const {
  return server_->path(id);
}

std::string SimDevices::slave_path(sim::wire::DeviceId id) const {
  return server_->slave_path(id);
}

bool SimDevices::connected(sim::wire::DeviceId id) const {
  return server_->connected(id);
}

sim::wire::FaultCounters SimDevices::fault_counters(sim::wire::DeviceId id) const {
  return server_->fault_counters(id);
}

std::string SimDevices::realtime_report() {
  // The thread reports its scheduling once it runs.
  for (int i = 0; i < 100 && server_->realtime_report().empty(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return server_->realtime_report();
}

std::pair<double, JointAngles> SimDevices::rig_state() {
  return server_->with_rig([](sim::SimRig& r) {
    return std::make_pair(r.clock().now_s(), r.model().joint_angles_rad());
  });
}

std::optional<Error> SimDevices::thread_error() {
  return server_->thread_error();
}

void SimDevices::stop() {
  if (server_) {
    server_->stop();
  }
}

bool firmware_board_available() noexcept {
  return SWINGSPIN_HAVE_FIRMWARE_SIM != 0;
}

int serve_firmware(const RigDescription& rig, const FirmwareBoardOptions& options,
                   const std::atomic<bool>& stop, std::ostream& out, std::ostream& err) {
  if (!(options.pace <= 100.0)) {
    err << "swingspin sim: --pace " << options.pace
        << ": the simulated board runs at most 100 times real time\n";
    return 2;
  }
#if SWINGSPIN_HAVE_FIRMWARE_SIM
  sim::FirmwareRigConfig config;
  config.mcu = options.mcu == "atmega2560" ? sim::AvrMcu::atmega2560 : sim::AvrMcu::atmega328p;
  config.elf_path = !options.elf_path.empty() ? options.elf_path
                    : config.mcu == sim::AvrMcu::atmega2560
                        ? firmware_image_path("bridge_2560.elf")
                        : firmware_image_path("bridge_328p.elf");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(config.elf_path, ec)) {
    err << "swingspin sim: no firmware image " << config.elf_path
        << (options.elf_path.empty()
                ? " (the build makes it when gcc-avr is installed: tools/setup; or give --elf)"
                : "")
        << "\n";
    return 1;
  }
  LinkFolder dir;
  dir.path = options.link_dir;
  if (Status made = make_link_dir(dir.path, dir.made); !made) {
    err << "swingspin sim: " << made.error().message << "\n";
    return 1;
  }
  sim::FirmwarePtyOptions po;
  po.link_path = dir.path + "/bridge";
  po.pace = options.pace;
  if (options.pace != 1.0) {
    err << "swingspin sim: warning: --pace " << options.pace << ": the board runs " << options.pace
        << " times the wall clock, so a driver's heartbeat and IMU time stamps (wall clock) will "
           "not match it\n";
  }
  // --status 0: no status lines (a period longer than any run).
  po.report_period_s = options.status_period_s > 0.0 ? options.status_period_s : 1e9;
  // --duration: a watch that raises its own flag with `stop`'s.
  std::atomic<bool> done{false};
  std::atomic<bool> stop_board{false};
  std::thread watch([&]() {
    const auto end =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(options.duration_s);
    while (!done.load() && !stop.load() &&
           (options.duration_s <= 0.0 || std::chrono::steady_clock::now() < end)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    stop_board.store(true);
  });
  const int code = sim::run_firmware_sim(rig, config, po, stop_board, out, err);
  done.store(true);
  watch.join();
  return code;  // the server removed its link
#else
  (void)rig;
  (void)stop;
  (void)out;
  err << "swingspin sim: this build has no firmware simulator (it needs libsimavr-dev: "
         "tools/setup)\n";
  return 2;
#endif
}

}  // namespace swingspin::rig
