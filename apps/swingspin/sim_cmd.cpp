#include "sim_cmd.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "swingspin/core/angles.hpp"
#include "swingspin/drivers/rt_loop.hpp"
#include "swingspin/rigfile/devices.hpp"
#include "swingspin/rigfile/rigfile.hpp"
#include "swingspin/sim/sim_rig.hpp"
#include "swingspin/sim/wire/dynamixel_device.hpp"
#include "swingspin/sim/wire/maestro_device.hpp"
#include "swingspin/sim/wire/wire_server.hpp"
#if SWINGSPIN_HAVE_FIRMWARE_SIM
#include "swingspin/sim/firmware/firmware_pty.hpp"
#endif
#if __has_include("swingspin/sim/wire/bno055_device.hpp")
#include "swingspin/sim/wire/bno055_device.hpp"
#define SWINGSPIN_SIM_HAS_BNO055 1
#else
#define SWINGSPIN_SIM_HAS_BNO055 0
#endif

namespace swingspin::app {
namespace {

using sim::wire::DeviceId;
using sim::wire::WireServer;

volatile std::sig_atomic_t g_stop = 0;  // NOLINT: set by the signal handler
std::atomic<bool> g_stop_flag{false};   // NOLINT: the same, for the firmware server
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void on_sim_stop(int /*signal*/) {
  g_stop = 1;
  g_stop_flag.store(true);
}

void install_signals() {
  struct sigaction action {};
  action.sa_handler = on_sim_stop;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

int fail(const std::string& message, int code) {
  std::fprintf(stderr, "swingspin sim: %s\n", message.c_str());
  return code;
}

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

/// The link folder: made when missing (and then removed at the end).
struct LinkDir {
  std::string path;
  bool made = false;
  LinkDir() = default;
  LinkDir(const LinkDir&) = delete;
  LinkDir& operator=(const LinkDir&) = delete;
  LinkDir(LinkDir&&) = delete;
  LinkDir& operator=(LinkDir&&) = delete;
  ~LinkDir() {
    if (made) {
      ::rmdir(path.c_str());
    }
  }
};

Status make_link_dir(LinkDir& dir) {
  struct stat st {};
  if (::stat(dir.path.c_str(), &st) == 0) {
    if (!S_ISDIR(st.st_mode)) {
      return Error{ErrorCode::io, "link folder " + dir.path + " exists and is not a folder"};
    }
    return {};
  }
  if (::mkdir(dir.path.c_str(), 0755) != 0) {
    const int e = errno;
    return Error{ErrorCode::io,
                 "cannot make the link folder " + dir.path + ": " + std::strerror(e)};
  }
  dir.made = true;
  return {};
}

struct Served {
  DeviceId id;
  std::string name;
  std::string detail;
};

void print_status(WireServer& server, const std::vector<Served>& devices) {
  const auto [t_s, angles] = server.with_rig([](sim::SimRig& r) {
    return std::make_pair(r.clock().now_s(), r.model().joint_angles_rad());
  });
  // + 0.0 would keep a -0.0; show a plain 0.
  auto deg = [](double rad) {
    const double d = std::round(rad_to_deg(rad) * 10.0) / 10.0;
    return d == 0.0 ? 0.0 : d;
  };
  std::printf("t %8.2f s  joints %7.1f %7.1f %7.1f deg", t_s, deg(angles[0]), deg(angles[1]),
              deg(angles[2]));
  for (const Served& d : devices) {
    const sim::wire::FaultCounters c = server.fault_counters(d.id);
    std::printf("  | %s %s in %" PRIu64 " out %" PRIu64, d.name.c_str(),
                server.connected(d.id) ? "" : "(unplugged)", c.bytes_to_device,
                c.bytes_from_device);
  }
  std::printf("\n");
  std::fflush(stdout);
}

/// `swingspin sim --firmware`: the firmware bridge on a simulated board.
int run_firmware(const RigDescription& rig, const std::string& rig_path,
                 const SimCmdOptions& options) {
  // The wire-level options are the servo controller's and the BNO055's; the
  // firmware bridge runs as the real one would (simavr's own line timing).
  std::vector<std::string> unused;
  auto unused_if = [&unused](bool given, const char* name) {
    if (given) {
      unused.emplace_back(name);
    }
  };
  unused_if(!options.servos.empty(), "--servos");
  unused_if(!options.sensor.empty(), "--sensor");
  unused_if(options.corrupt_rate != 0.0, "--corrupt");
  unused_if(options.drop_rate != 0.0, "--drop");
  unused_if(options.latency_ms != 0.0, "--latency-ms");
  unused_if(options.jitter_ms != 0.0, "--jitter-ms");
  unused_if(options.maestro_crc, "--maestro-crc");
  unused_if(options.maestro_channels != 0, "--maestro-channels");
  unused_if(options.baud != 0, "--baud");
  unused_if(options.typical_imu, "--typical-imu");
  if (!unused.empty()) {
    std::string names = unused[0];
    for (std::size_t i = 1; i < unused.size(); ++i) {
      names += ", " + unused[i];
    }
    return fail(names + (unused.size() == 1 ? " does" : " do") +
                    " not apply with --firmware (the firmware bridge on a simulated board)",
                2);
  }
  if (!(options.pace <= 100.0)) {
    return fail("--pace " + std::to_string(options.pace) +
                    ": the simulated board runs at most 100 times real time",
                2);
  }
#if SWINGSPIN_HAVE_FIRMWARE_SIM
  sim::FirmwareRigConfig config;
  config.mcu = options.mcu == "atmega2560" ? sim::AvrMcu::atmega2560 : sim::AvrMcu::atmega328p;
  config.elf_path = !options.elf_path.empty() ? options.elf_path
                    : config.mcu == sim::AvrMcu::atmega2560
                        ? std::string(SWINGSPIN_FIRMWARE_ELF_2560)
                        : std::string(SWINGSPIN_FIRMWARE_ELF_328P);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(config.elf_path, ec)) {
    return fail("no firmware image " + config.elf_path +
                    (options.elf_path.empty()
                         ? " (the build makes it when gcc-avr is installed: tools/setup; or "
                           "give --elf)"
                         : ""),
                1);
  }
  LinkDir dir;
  dir.path = options.link_dir.empty() ? "/tmp/swingspin-sim-" + std::to_string(::getpid())
                                      : options.link_dir;
  if (Status made = make_link_dir(dir); !made) {
    return fail(made.error().message, 1);
  }
  sim::FirmwarePtyOptions po;
  po.link_path = dir.path + "/bridge";
  po.pace = options.pace;
  if (options.pace != 1.0) {
    std::fprintf(stderr,
                 "swingspin sim: warning: --pace %g: the board runs %g times the wall clock, so "
                 "a driver's heartbeat and IMU time stamps (wall clock) will not match it\n",
                 options.pace, options.pace);
  }
  // --status 0: no status lines (a period longer than any run).
  po.report_period_s = options.status_period_s > 0.0 ? options.status_period_s : 1e9;
  install_signals();
  std::printf("swingspin sim: rig %s (%s)\n", rig.name.c_str(), rig_path.c_str());
  // The board runs on this thread: real-time scheduling keeps it answering
  // in time on a busy host, as a real board would (tried; a refusal is
  // reported and is no error).
  if (options.realtime_priority > 0) {
    std::printf("  scheduling: %s\n",
                drivers::try_realtime(options.realtime_priority).report.c_str());
  }
  std::fflush(stdout);
  // --duration: a watch that raises the same flag as Ctrl-C.
  std::atomic<bool> done{false};
  std::thread watch;
  if (options.duration_s > 0.0) {
    watch = std::thread([&]() {
      const auto end =
          std::chrono::steady_clock::now() + std::chrono::duration<double>(options.duration_s);
      while (!done.load() && std::chrono::steady_clock::now() < end) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      g_stop_flag.store(true);
    });
  }
  const int code = sim::run_firmware_sim(rig, config, po, g_stop_flag, std::cout, std::cerr);
  done.store(true);
  if (watch.joinable()) {
    watch.join();
  }
  return code;  // the server removed its link
#else
  (void)rig;
  (void)rig_path;
  (void)options;
  return fail("this build has no firmware simulator (it needs libsimavr-dev: tools/setup)", 2);
#endif
}

}  // namespace

CLI::App* add_sim_command(CLI::App& app, SimCmdOptions& options) {
  CLI::App* sim = app.add_subcommand(
      "sim",
      "Serve the rig's simulated devices (its servo controller, a BNO055 on the humerus) on "
      "pseudo-terminals, speaking their real wire protocols, for `swingspin drive --port ...` in "
      "another terminal. Runs until Ctrl-C.");
  sim->add_option("--rig", options.rig_path, "Rig file (TOML); default: the gimbal");
  sim->add_option("--servos", options.servos,
                  "Servo controller: maestro or dynamixel (default: by the rig's bus kind)")
      ->check(CLI::IsMember({"maestro", "dynamixel"}));
  sim->add_option("--sensor", options.sensor, "Limb sensor: bno055 or none (default: bno055)")
      ->check(CLI::IsMember({"bno055", "none"}));
  sim->add_option("--link-dir", options.link_dir,
                  "Folder of the stable device links (default: /tmp/swingspin-sim-PID)");
  sim->add_option("--pace", options.pace, "Simulated seconds per wall-clock second")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 1000.0));
  sim->add_option("--corrupt", options.corrupt_rate,
                  "Probability per byte of a flipped bit, both directions")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  sim->add_option("--drop", options.drop_rate, "Probability per byte of its loss, both directions")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  sim->add_option("--latency-ms", options.latency_ms, "Added delay of every reply")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 10000.0));
  sim->add_option("--jitter-ms", options.jitter_ms, "Uniform random extra delay per reply")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 10000.0));
  sim->add_option("--seed", options.seed, "Seed of the fault draws and the sensor's noise")
      ->capture_default_str();
  sim->add_flag(
      "--maestro-crc", options.maestro_crc,
      "The Maestro expects a CRC-7 byte after every packet (its 'Enable CRC'; also when the "
      "rig file's [devices.servos] says crc = true)");
  sim->add_option("--maestro-channels", options.maestro_channels,
                  "The Maestro model by its channels: 6 (Micro), 12, 18, 24 (Mini: Set Multiple "
                  "Targets); default: the smallest that has the rig's channels")
      ->check(CLI::IsMember({6, 12, 18, 24}));
  sim->add_option("--baud", options.baud,
                  "The servo line's baud for the modelled wire time (default: the rig file's "
                  "[devices.servos] baud, else Maestro 115200, Dynamixel 57600)")
      ->check(CLI::Range(300, 4500000));
  sim->add_flag("--typical-imu", options.typical_imu,
                "The sensor with typical errors: noise, latency, drift, a mounting error");
  sim->add_option("--rt-priority", options.realtime_priority,
                  "SCHED_FIFO priority of the device thread, so wire time holds on a busy host "
                  "(0: normal scheduling; tried, a refusal is reported)")
      ->capture_default_str()
      ->check(CLI::Range(0, 99));
  sim->add_option("--status", options.status_period_s,
                  "Print a status line every this many seconds (0: none)")
      ->check(CLI::Range(0.0, 3600.0));
  sim->add_option("--duration", options.duration_s, "Stop after this many seconds (0: at Ctrl-C)")
      ->check(CLI::Range(0.0, 1e6));
  sim->add_flag("--firmware", options.firmware,
                "Serve the firmware bridge instead: the real firmware image on a simulated AVR "
                "board with an MPU-6050 (a bridge_pwm rig, e.g. the default gimbal)");
  sim->add_option("--mcu", options.mcu, "The board's microcontroller, with --firmware")
      ->capture_default_str()
      ->check(CLI::IsMember({"atmega328p", "atmega2560"}));
  sim->add_option("--elf", options.elf_path,
                  "The firmware image, with --firmware (default: the one this build made)");
  return sim;
}

int run_sim(const SimCmdOptions& given) {
  SimCmdOptions options = given;  // filled from the rig file's [devices] below
  const std::string rig_path =
      options.rig_path.empty() ? rigfile::default_rig_path() : options.rig_path;
  Result<RigDescription> rig = rigfile::load_rig_file(rig_path);
  if (!rig) {
    return fail(rig.error().message, 1);
  }
  if (options.firmware) {
    return run_firmware(*rig, rig_path, options);
  }
  if (!options.elf_path.empty() || options.mcu != "atmega328p") {
    return fail("--mcu and --elf go with --firmware", 2);
  }
  Result<std::string> kind = servo_kind(*rig, options.servos);
  if (!kind) {
    return fail(kind.error().message, 2);
  }
  // The servo line as the rig file's [devices.servos] sets it up (its baud,
  // the Maestro's CRC), so that `drive --hardware` on the same file finds the
  // simulated controller configured as the real one; --baud and
  // --maestro-crc win.
  Result<rigfile::RigDevices> rig_devices = rigfile::load_rig_devices(rig_path);
  if (!rig_devices) {
    return fail(rig_devices.error().message, 1);
  }
  if (rig_devices->servos) {
    if (options.baud == 0) {
      options.baud = rig_devices->servos->baud;
    }
    options.maestro_crc = options.maestro_crc || rig_devices->servos->crc;
  }
  const std::string sensor =
      options.sensor.empty() ? (SWINGSPIN_SIM_HAS_BNO055 ? "bno055" : "none") : options.sensor;
  if (sensor == "bno055" && SWINGSPIN_SIM_HAS_BNO055 == 0) {
    return fail("this build has no simulated BNO055 (use --sensor none)", 2);
  }

  // Before the server: the folder goes after the links in it.
  LinkDir dir;
  dir.path = options.link_dir.empty() ? "/tmp/swingspin-sim-" + std::to_string(::getpid())
                                      : options.link_dir;
  if (Status made = make_link_dir(dir); !made) {
    return fail(made.error().message, 1);
  }

  sim::SimConfig sim_config;
  if (options.typical_imu) {
    sim_config.imu = sim::typical_imu_config(options.seed);
  } else {
    sim_config.imu.seed = options.seed;
  }
  Result<std::unique_ptr<sim::SimRig>> sim_rig = sim::SimRig::create(*rig, sim_config);
  if (!sim_rig) {
    return fail(sim_rig.error().message, 1);
  }
  sim::wire::WireServerConfig wire;
  wire.pace = options.pace;
  wire.seed = options.seed;
  if (options.realtime_priority > 0) {
    wire.realtime_priority = options.realtime_priority;
  }
  Result<std::unique_ptr<WireServer>> created = WireServer::create(std::move(*sim_rig), wire);
  if (!created) {
    return fail(created.error().message, 2);
  }
  WireServer& server = **created;

  std::vector<Served> devices;
  std::unique_ptr<sim::wire::WireDevice> servo_device;
  std::string servo_detail;
  if (*kind == "maestro") {
    sim::wire::MaestroDeviceConfig config = sim::wire::maestro_config_for(*rig);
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
      return fail(device.error().message, 2);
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
        return fail("--baud " + std::to_string(options.baud) +
                        " is no Dynamixel rate (9600, 57600, 115200, 1000000, 2000000, 3000000, "
                        "4000000, 4500000)",
                    2);
      }
      config.baud_index = *index;
    }
    auto device = sim::wire::DynamixelDevice::create(server.rig().bus(), config);
    if (!device) {
      return fail(device.error().message, 2);
    }
    std::string ids;
    for (const JointSpec& j : rig->joints) {
      ids += (ids.empty() ? "" : ", ") + std::to_string(j.servo.channel);
    }
    servo_detail = "Dynamixel Protocol 2.0, ids " + ids + ", " +
                   std::to_string(sim::wire::dynamixel_baud(config.baud_index).value_or(0)) +
                   " baud";
    servo_device = std::move(device).value();
  }
  const std::string servo_name(servo_device->name());
  auto servo_id = server.add_device(std::move(servo_device), dir.path + "/" + servo_name);
  if (!servo_id) {
    return fail(servo_id.error().message, 1);
  }
  devices.push_back(Served{*servo_id, servo_name, servo_detail});

  if (sensor == "bno055") {
#if SWINGSPIN_SIM_HAS_BNO055
    sim::wire::Bno055DeviceConfig config;
    config.seed = options.seed;
    if (Status ok = sim::wire::Bno055Device::check(config); !ok) {
      return fail(ok.error().message, 2);
    }
    auto device = std::make_unique<sim::wire::Bno055Device>(server.rig().imu(), config);
    auto id = server.add_device(std::move(device), dir.path + "/bno055");
    if (!id) {
      return fail(id.error().message, 1);
    }
    devices.push_back(
        Served{*id, "bno055", "Bosch BNO055 on its UART, 115200 baud, on the humerus"});
#endif
  }

  sim::wire::LinkFaults faults;
  faults.to_device = {options.corrupt_rate, options.drop_rate};
  faults.from_device = faults.to_device;
  faults.added_latency_s = options.latency_ms * 1e-3;
  faults.jitter_s = options.jitter_ms * 1e-3;
  for (const Served& d : devices) {
    if (Status ok = server.set_faults(d.id, faults); !ok) {
      return fail(ok.error().message, 2);
    }
  }

  g_stop = 0;
  install_signals();
  if (Status ok = server.start(); !ok) {
    return fail(ok.error().message, 1);
  }

  // The thread reports its scheduling once it runs.
  for (int i = 0; i < 100 && server.realtime_report().empty(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::printf("swingspin sim: rig %s (%s), pace %g, %s\n", rig->name.c_str(), rig_path.c_str(),
              options.pace, server.realtime_report().c_str());
  for (const Served& d : devices) {
    std::printf("  %-10s %s -> %s\n             %s\n", d.name.c_str(), server.path(d.id).c_str(),
                server.slave_path(d.id).c_str(), d.detail.c_str());
  }
  if (options.corrupt_rate > 0.0 || options.drop_rate > 0.0 || options.latency_ms > 0.0 ||
      options.jitter_ms > 0.0) {
    std::printf("  faults: corrupt %g, drop %g per byte; latency %g ms, jitter %g ms; seed %" PRIu64
                "\n",
                options.corrupt_rate, options.drop_rate, options.latency_ms, options.jitter_ms,
                options.seed);
  }
  std::printf("In another terminal:\n  swingspin drive --rig %s --port %s --isb 0 90 0\n",
              rig_path.c_str(), server.path(devices.front().id).c_str());
  if (std::any_of(rig->joints.begin(), rig->joints.end(),
                  [](const JointSpec& j) { return j.servo.bus == BusKind::bridge_pwm; })) {
    std::printf(
        "  (this rig's servos are on the firmware bridge, served here as Maestro channels: "
        "drive them with a copy of the rig file whose servos say bus = \"maestro\")\n");
  }
  std::printf("Ctrl-C stops.\n");
  std::fflush(stdout);

  using WallClock = std::chrono::steady_clock;
  const WallClock::time_point start = WallClock::now();
  WallClock::time_point next_status = start;
  int status = 0;
  while (g_stop == 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const WallClock::time_point now = WallClock::now();
    if (std::optional<Error> e = server.thread_error()) {
      std::fprintf(stderr, "swingspin sim: %s\n", e->message.c_str());
      status = 1;
      break;
    }
    if (options.status_period_s > 0.0 && now >= next_status) {
      print_status(server, devices);
      next_status = now + std::chrono::duration_cast<WallClock::duration>(
                              std::chrono::duration<double>(options.status_period_s));
    }
    if (options.duration_s > 0.0 &&
        std::chrono::duration<double>(now - start).count() >= options.duration_s) {
      break;
    }
  }
  server.stop();
  for (const Served& d : devices) {
    const sim::wire::FaultCounters c = server.fault_counters(d.id);
    const std::uint64_t corrupted = c.corrupted_to_device + c.corrupted_from_device;
    const std::uint64_t lost = c.dropped_to_device + c.dropped_from_device;
    std::printf("  %-10s %" PRIu64 " bytes in, %" PRIu64 " out; %" PRIu64 " corrupted, %" PRIu64
                " lost\n",
                d.name.c_str(), c.bytes_to_device, c.bytes_from_device, corrupted, lost);
  }
  std::printf("swingspin sim: stopped\n");
  return status;
}

}  // namespace swingspin::app
