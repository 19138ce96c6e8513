#include "sim_cmd.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "swingspin/core/angles.hpp"
#include "swingspin/core/kinematics.hpp"
#include "swingspin/core/readout.hpp"
#include "swingspin/drivers/rt_loop.hpp"
#include "swingspin/json/core_json.hpp"
#include "swingspin/json/report_json.hpp"
#include "swingspin/rig/backend.hpp"
#include "swingspin/rig/motions.hpp"
#include "swingspin/rig/session.hpp"
#include "swingspin/rig/sim_devices.hpp"
#include "swingspin/rigfile/rigfile.hpp"
#include "track_report.hpp"

namespace swingspin::app {
namespace {

volatile std::sig_atomic_t g_stop = 0;  // NOLINT: set by the signal handler
std::atomic<bool> g_stop_flag{false};   // NOLINT: the same, for the firmware board
static_assert(std::atomic<bool>::is_always_lock_free);

volatile std::sig_atomic_t g_track_report = 0;  // NOLINT: set by SIGUSR1

extern "C" void on_sim_report(int /*signal*/) {
  g_track_report = 1;
}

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

std::string default_link_dir(const std::string& given) {
  return given.empty() ? "/tmp/swingspin-sim-" + std::to_string(::getpid()) : given;
}

void print_status(rig::SimDevices& devices) {
  const auto [t_s, angles] = devices.rig_state();
  // + 0.0 would keep a -0.0; show a plain 0.
  auto deg = [](double rad) {
    const double d = std::round(rad_to_deg(rad) * 10.0) / 10.0;
    return d == 0.0 ? 0.0 : d;
  };
  std::printf("t %8.2f s  joints %7.1f %7.1f %7.1f deg", t_s, deg(angles[0]), deg(angles[1]),
              deg(angles[2]));
  for (const rig::ServedDevice& d : devices.devices()) {
    const sim::wire::FaultCounters c = devices.fault_counters(d.id);
    std::printf("  | %s %s in %" PRIu64 " out %" PRIu64, d.name.c_str(),
                devices.connected(d.id) ? "" : "(unplugged)", c.bytes_to_device,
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
  unused_if(!options.devices.servos.empty(), "--servos");
  unused_if(!options.devices.sensor.empty(), "--sensor");
  unused_if(options.devices.corrupt_rate != 0.0, "--corrupt");
  unused_if(options.devices.drop_rate != 0.0, "--drop");
  unused_if(options.devices.latency_ms != 0.0, "--latency-ms");
  unused_if(options.devices.jitter_ms != 0.0, "--jitter-ms");
  unused_if(options.devices.maestro_crc, "--maestro-crc");
  unused_if(options.devices.maestro_channels != 0, "--maestro-channels");
  unused_if(options.devices.baud != 0, "--baud");
  unused_if(options.devices.typical_imu, "--typical-imu");
  unused_if(options.devices.sternum_sensor, "--sternum-sensor");
  unused_if(options.devices.trunk_lean_deg != 0.0 || options.devices.trunk_turn_deg != 0.0,
            "--trunk-lean-deg/--trunk-turn-deg");
  if (!unused.empty()) {
    std::string names = unused[0];
    for (std::size_t i = 1; i < unused.size(); ++i) {
      names += ", " + unused[i];
    }
    return fail(names + (unused.size() == 1 ? " does" : " do") +
                    " not apply with --firmware (the firmware bridge on a simulated board)",
                2);
  }
  if (!rig::firmware_board_available()) {
    return fail("this build has no firmware simulator (it needs libsimavr-dev: tools/setup)", 2);
  }
  rig::FirmwareBoardOptions board;
  board.mcu = options.mcu;
  board.elf_path = options.elf_path;
  board.link_dir = default_link_dir(options.devices.link_dir);
  board.pace = options.devices.pace;
  board.status_period_s = options.status_period_s;
  board.duration_s = options.duration_s;
  install_signals();
  std::printf("swingspin sim: rig %s (%s)\n", rig.name.c_str(), rig_path.c_str());
  // The board runs on this thread: real-time scheduling keeps it answering
  // in time on a busy host, as a real board would (tried; a refusal is
  // reported and is no error).
  if (options.devices.realtime_priority > 0) {
    std::printf("  scheduling: %s\n",
                drivers::try_realtime(options.devices.realtime_priority).report.c_str());
  }
  std::fflush(stdout);
  return rig::serve_firmware(rig, board, g_stop_flag, std::cout, std::cerr);
}

void add_sternum_options(CLI::App& sim, SimCmdOptions& options) {
  sim.add_flag("--sternum-sensor", options.devices.sternum_sensor,
               "A second BNO055, on the sternum (link LINK_DIR/sternum_bno055), for "
               "`readout --port ... --sternum-port ...`");
  sim.add_option("--trunk-lean-deg", options.devices.trunk_lean_deg,
                 "The trunk leans forward by this much (both sensors see it; the "
                 "humerothoracic angles do not change)")
      ->check(CLI::Range(-90.0, 90.0));
  sim.add_option("--trunk-turn-deg", options.devices.trunk_turn_deg,
                 "The trunk is turned about the vertical by this much (after the lean)")
      ->check(CLI::Range(-180.0, 180.0));
}

/// With --sternum-sensor: the readout line for the two BNO055s.
void print_two_sensor_readout(const std::string& rig_path, rig::SimDevices& devices) {
  std::string humerus;
  std::string sternum;
  for (const rig::ServedDevice& d : devices.devices()) {
    if (d.name == "bno055") {
      humerus = devices.path(d.id);
    } else if (d.name == "bno055_sternum") {
      sternum = devices.path(d.id);
    }
  }
  if (!humerus.empty() && !sternum.empty()) {
    std::printf("  swingspin readout --rig %s --port %s --sternum-port %s\n", rig_path.c_str(),
                humerus.c_str(), sternum.c_str());
  }
}

void add_track_report_option(CLI::App& sim, SimCmdOptions& options) {
  sim.add_option("--track-report", options.track_report_path,
                 "With --student-arm: how well the model follows the student, from both arms' "
                 "true poses (rms error and lag over the time its servos are driven, after the "
                 "first second), written to this file as JSON on SIGUSR1 and at the end");
}

/// --track-report: samples both arms' true poses from here on (nullptr
/// without the option); SIGUSR1 asks for the file.
std::unique_ptr<TrackRecorder> start_track_report(const SimCmdOptions& options,
                                                  const RigDescription& rig, rig::SimDevices& model,
                                                  rig::SimDevices& student) {
  if (options.track_report_path.empty()) {
    return nullptr;
  }
  g_track_report = 0;
  struct sigaction action {};
  action.sa_handler = on_sim_report;
  sigemptyset(&action.sa_mask);
  sigaction(SIGUSR1, &action, nullptr);
  std::printf("The tracking figures (SIGUSR1, and at the end): %s\n",
              options.track_report_path.c_str());
  return std::make_unique<TrackRecorder>(mechanism_of(rig), model, student);
}

/// Writes the report when SIGUSR1 asked for it, or `always` (the end).
void write_track_report(const SimCmdOptions& options, const TrackRecorder* recorder, bool always) {
  if (recorder == nullptr || (!always && g_track_report == 0)) {
    return;
  }
  g_track_report = 0;
  const std::vector<TrackPoseSample> samples = recorder->samples();
  const std::string error = write_report_file(
      options.track_report_path, track_report_json(track_figures(samples), samples.size()));
  if (!error.empty()) {
    std::fprintf(stderr, "swingspin sim: --track-report: %s\n", error.c_str());
  }
}

}  // namespace

CLI::App* add_sim_command(CLI::App& app, SimCmdOptions& options) {
  CLI::App* sim = app.add_subcommand(
      "sim",
      "Serve the rig's simulated devices (its servo controller, a BNO055 on the humerus) on "
      "pseudo-terminals, speaking their real wire protocols, for `swingspin drive --port ...` in "
      "another terminal. Runs until Ctrl-C.");
  sim->add_option("--rig", options.rig_path, "Rig file (TOML); default: the gimbal");
  sim->add_option("--servos", options.devices.servos,
                  "Servo controller: maestro or dynamixel (default: by the rig's bus kind)")
      ->check(CLI::IsMember({"maestro", "dynamixel"}));
  sim->add_option("--sensor", options.devices.sensor,
                  "Limb sensor: bno055 or none (default: bno055)")
      ->check(CLI::IsMember({"bno055", "none"}));
  sim->add_option("--link-dir", options.devices.link_dir,
                  "Folder of the stable device links (default: /tmp/swingspin-sim-PID)");
  sim->add_option("--pace", options.devices.pace, "Simulated seconds per wall-clock second")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 1000.0));
  sim->add_option("--corrupt", options.devices.corrupt_rate,
                  "Probability per byte of a flipped bit, both directions")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  sim->add_option("--drop", options.devices.drop_rate,
                  "Probability per byte of its loss, both directions")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  sim->add_option("--latency-ms", options.devices.latency_ms, "Added delay of every reply")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 10000.0));
  sim->add_option("--jitter-ms", options.devices.jitter_ms, "Uniform random extra delay per reply")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 10000.0));
  sim->add_option("--seed", options.devices.seed, "Seed of the fault draws and the sensor's noise")
      ->capture_default_str();
  sim->add_flag(
      "--maestro-crc", options.devices.maestro_crc,
      "The Maestro expects a CRC-7 byte after every packet (its 'Enable CRC'; also when the "
      "rig file's [devices.servos] says crc = true)");
  sim->add_option("--maestro-channels", options.devices.maestro_channels,
                  "The Maestro model by its channels: 6 (Micro), 12, 18, 24 (Mini: Set Multiple "
                  "Targets); default: the smallest that has the rig's channels")
      ->check(CLI::IsMember({6, 12, 18, 24}));
  sim->add_option("--baud", options.devices.baud,
                  "The servo line's baud for the modelled wire time (default: the rig file's "
                  "[devices.servos] baud, else Maestro 115200, Dynamixel 57600)")
      ->check(CLI::Range(300, 4500000));
  sim->add_flag("--typical-imu", options.devices.typical_imu,
                "The sensor with typical errors: noise, latency, drift, a mounting error");
  sim->add_option("--rt-priority", options.devices.realtime_priority,
                  "SCHED_FIFO priority of the device thread, so wire time holds on a busy host "
                  "(0: normal scheduling; tried, a refusal is reported)")
      ->capture_default_str()
      ->check(CLI::Range(0, 99));
  sim->add_option("--status", options.status_period_s,
                  "Print a status line every this many seconds (0: none)")
      ->check(CLI::Range(0.0, 3600.0));
  sim->add_option("--duration", options.duration_s, "Stop after this many seconds (0: at Ctrl-C)")
      ->check(CLI::Range(0.0, 1e6));
  sim->add_option("--student-arm", options.student_arm,
                  "Also a student's arm (the same rig) with its own servo controller and BNO055 "
                  "on their own pseudo-terminals (LINK_DIR/student), moving by itself through "
                  "this motion (" +
                      std::string(rig::kBuiltInMotions) +
                      ", or a sequence file), repeated; prints the `mirror` command to run");
  sim->add_option("--student-speed-deg-s", options.student_speed_deg_s,
                  "The student arm's joint speed limit")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1000.0));
  add_mqtt_options(sim, options.mqtt);
  add_track_report_option(*sim, options);
  add_sternum_options(*sim, options);
  sim->add_flag("--firmware", options.firmware,
                "Serve the firmware bridge instead: the real firmware image on a simulated AVR "
                "board with an MPU-6050 (a bridge_pwm rig, e.g. the default gimbal)");
  sim->add_option("--mcu", options.mcu, "The board's microcontroller, with --firmware")
      ->capture_default_str()
      ->check(CLI::IsMember({"atmega328p", "atmega2560"}));
  sim->add_option(
      "--elf", options.elf_path,
      "The firmware image, with --firmware (default: the installed one beside the program, "
      "else the one this build made)");
  return sim;
}

namespace {

/// The student's arm: a session on its own simulated Maestro (through the
/// real driver, over its pty), moving through the motion until `stop`.
/// Runs on its own thread; an error is reported on stderr and ends it.
void run_student_arm(const RigDescription& rig, const std::string& maestro_path,
                     const std::string& motion, double speed_deg_s, const std::atomic<bool>& stop) {
  RigDescription slow = rig;
  for (JointSpec& j : slow.joints) {
    j.max_speed_rad_s = std::min(j.max_speed_rad_s, deg_to_rad(speed_deg_s));
  }
  rig::BackendOptions backend;
  backend.port = maestro_path;
  rig::SessionOptions so;
  so.rate_hz = 100.0;
  auto session = rig::open_session(slow, "", backend, so);
  if (!session) {
    std::fprintf(stderr, "swingspin sim: the student arm: %s\n", session.error().message.c_str());
    return;
  }
  rig::RigSession& s = **session;
  while (!stop.load()) {
    auto seq = rig::load_motion(motion, s.commanded_orientation());
    if (!seq) {
      std::fprintf(stderr, "swingspin sim: the student arm: %s\n", seq.error().message.c_str());
      return;
    }
    for (const sequence::Step& st : seq->steps) {
      if (stop.load()) {
        return;
      }
      if (st.kind == sequence::StepKind::wait) {
        const auto n = static_cast<std::size_t>(std::lround(st.wait_s * so.rate_hz));
        for (std::size_t k = 0; k < n && !stop.load(); ++k) {
          s.tick(1);
        }
        continue;
      }
      if (Status started = s.start_move(st.target, st.mode); !started) {
        std::fprintf(stderr, "swingspin sim: the student arm: line %zu: %s\n", st.line,
                     started.error().message.c_str());
        return;
      }
      while (!s.move_done() && !stop.load()) {
        s.tick(1);
      }
    }
  }
}

/// A simulated arm's true pose: {"t_s", "q_thorax_humerus", "isb",
/// "swing_spin", "joints_deg"}, by the rig's forward kinematics from the
/// device model's joint angles.
nlohmann::json true_pose_json(const Mechanism& m, rig::SimDevices& devices) {
  const auto [t_s, angles] = devices.rig_state();
  const Rotation q_thorax_humerus = forward_kinematics(m, angles);
  const AnatomicalReadout a = anatomical_readout(q_thorax_humerus);
  return {{"t_s", json::clean(t_s)},
          {"q_thorax_humerus", json::rotation_json(q_thorax_humerus)},
          {"isb", json::isb_json(a.isb)},
          {"swing_spin", json::swing_spin_json(a.swing_spin)},
          {"joints_deg",
           {json::clean(rad_to_deg(angles[0])), json::clean(rad_to_deg(angles[1])),
            json::clean(rad_to_deg(angles[2]))}}};
}

/// --mqtt: one sample of what is simulated, {"schema", "event": "sim",
/// "t_s", "model": true pose, "student": true pose (with --student-arm)}.
/// From the main loop (its 20 ms wakes: about 50 a second, or --mqtt-rate),
/// never from the device thread.
void publish_truth(CommandStation& station, const Mechanism& m, rig::SimDevices& model,
                   rig::SimDevices* student) {
  if (!station.active()) {
    return;
  }
  nlohmann::json j = json::event_json("sim");
  nlohmann::json pose = true_pose_json(m, model);
  const double t_s = pose["t_s"].get<double>();
  j["t_s"] = t_s;
  j["model"] = std::move(pose);
  if (student != nullptr) {
    j["student"] = true_pose_json(m, *student);
  }
  station.sample(std::move(j), t_s);
}

/// The station's status says what is simulated.
Status start_sim_station(CommandStation& station, const SimCmdOptions& o,
                         const std::string& rig_path, const rig::SimDevicesOptions& used) {
  return station.start(
      o.mqtt, {{"rig", rig_path},
               {"pace", used.pace},
               {"student_arm",
                o.student_arm.empty() ? nlohmann::json(nullptr) : nlohmann::json(o.student_arm)}});
}

}  // namespace

int run_sim(const SimCmdOptions& options) {
  const std::string rig_path =
      options.rig_path.empty() ? rigfile::default_rig_path() : options.rig_path;
  Result<RigDescription> rig = rigfile::load_rig_file(rig_path);
  if (!rig) {
    return fail(rig.error().message, 1);
  }
  if (Status st = check_mqtt_options(options.mqtt); !st) {
    return fail(st.error().message, rig::is_usage_error(st.error()) ? 2 : 1);
  }
  if (options.firmware && !options.mqtt.url.empty()) {
    return fail("--mqtt goes without --firmware (the firmware bridge publishes nothing)", 2);
  }
  if (options.firmware && !options.student_arm.empty()) {
    return fail("--student-arm goes without --firmware (the student's arm has a Maestro)", 2);
  }
  if (!options.track_report_path.empty() && options.student_arm.empty()) {
    return fail("--track-report goes with --student-arm (it compares the two arms)", 2);
  }
  if (options.firmware) {
    return run_firmware(*rig, rig_path, options);
  }
  if (!options.elf_path.empty() || options.mcu != "atmega328p") {
    return fail("--mcu and --elf go with --firmware", 2);
  }
  rig::SimDevicesOptions so = options.devices;
  so.link_dir = default_link_dir(so.link_dir);
  g_stop = 0;
  install_signals();
  std::optional<rig::SimDevicesError> error;
  std::unique_ptr<rig::SimDevices> devices = rig::SimDevices::start(*rig, rig_path, so, error);
  if (!devices) {
    return fail(error->error.message, error->usage ? 2 : 1);
  }
  const rig::SimDevicesOptions& used = devices->options();
  std::printf("swingspin sim: rig %s (%s), pace %g, %s\n", rig->name.c_str(), rig_path.c_str(),
              used.pace, devices->realtime_report().c_str());
  for (const rig::ServedDevice& d : devices->devices()) {
    std::printf("  %-10s %s -> %s\n             %s\n", d.name.c_str(), devices->path(d.id).c_str(),
                devices->slave_path(d.id).c_str(), d.detail.c_str());
  }
  if (used.corrupt_rate > 0.0 || used.drop_rate > 0.0 || used.latency_ms > 0.0 ||
      used.jitter_ms > 0.0) {
    std::printf("  faults: corrupt %g, drop %g per byte; latency %g ms, jitter %g ms; seed %" PRIu64
                "\n",
                used.corrupt_rate, used.drop_rate, used.latency_ms, used.jitter_ms, used.seed);
  }
  std::printf("In another terminal:\n  swingspin drive --rig %s --port %s --isb 0 90 0\n",
              rig_path.c_str(), devices->path(devices->devices().front().id).c_str());
  print_two_sensor_readout(rig_path, *devices);
  if (std::any_of(rig->joints.begin(), rig->joints.end(),
                  [](const JointSpec& j) { return j.servo.bus == BusKind::bridge_pwm; })) {
    std::printf(
        "  (this rig's servos are on the firmware bridge, served here as Maestro channels: "
        "drive them with a copy of the rig file whose servos say bus = \"maestro\")\n");
  }
  // The station starts before the student arm's thread, so that its failure
  // returns with no thread to join.
  CommandStation station("sim");
  if (Status st = start_sim_station(station, options, rig_path, used); !st) {
    return fail(st.error().message, rig::is_usage_error(st.error()) ? 2 : 1);
  }
  // The student's arm, beside the model: its own devices, moving by itself.
  std::unique_ptr<rig::SimDevices> student;
  std::atomic<bool> student_stop{false};
  std::thread student_thread;
  std::unique_ptr<TrackRecorder> track_recorder;
  if (!options.student_arm.empty()) {
    rig::SimDevicesOptions sso = used;
    sso.link_dir = used.link_dir + "/student";
    sso.sensor = "bno055";
    sso.sternum_sensor = false;  // the student's own trunk stands (one sensor)
    sso.trunk_lean_deg = 0.0;
    sso.trunk_turn_deg = 0.0;
    sso.seed = used.seed + 1;
    std::optional<rig::SimDevicesError> student_error;
    student = rig::SimDevices::start(*rig, rig_path, sso, student_error);
    if (!student) {
      return fail("the student arm: " + student_error->error.message, student_error->usage ? 2 : 1);
    }
    // The motion is checked before the arm moves (a bad name or file fails
    // here, with the sequence's own message).
    if (auto seq = rig::load_motion(options.student_arm, Rotation::identity()); !seq) {
      return fail("--student-arm: " + seq.error().message, 2);
    }
    std::string bno;
    std::string maestro;
    for (const rig::ServedDevice& d : student->devices()) {
      (d.name == "bno055" ? bno : maestro) = student->path(d.id);
    }
    std::printf("The student's arm (%s, at most %g deg/s): its BNO055 on %s\n",
                options.student_arm.c_str(), options.student_speed_deg_s, bno.c_str());
    std::printf("Mirror it on the model:\n  swingspin mirror --rig %s --port %s --servo-port %s\n",
                rig_path.c_str(), bno.c_str(),
                devices->path(devices->devices().front().id).c_str());
    student_thread = std::thread(run_student_arm, std::cref(*rig), maestro, options.student_arm,
                                 options.student_speed_deg_s, std::cref(student_stop));
    track_recorder = start_track_report(options, *rig, *devices, *student);
  }
  const Mechanism mechanism = mechanism_of(*rig);
  std::printf("Ctrl-C stops.\n");
  std::fflush(stdout);

  using WallClock = std::chrono::steady_clock;
  const WallClock::time_point start = WallClock::now();
  WallClock::time_point next_status = start;
  int status = 0;
  while (g_stop == 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const WallClock::time_point now = WallClock::now();
    publish_truth(station, mechanism, *devices, student.get());
    if (std::optional<Error> e = devices->thread_error()) {
      station.event("fault", devices->rig_state().first, {{"message", e->message}});
      std::fprintf(stderr, "swingspin sim: %s\n", e->message.c_str());
      status = 1;
      break;
    }
    write_track_report(options, track_recorder.get(), false);
    if (options.status_period_s > 0.0 && now >= next_status) {
      print_status(*devices);
      next_status = now + std::chrono::duration_cast<WallClock::duration>(
                              std::chrono::duration<double>(options.status_period_s));
    }
    if (options.duration_s > 0.0 &&
        std::chrono::duration<double>(now - start).count() >= options.duration_s) {
      break;
    }
  }
  if (track_recorder) {
    track_recorder->stop();
    write_track_report(options, track_recorder.get(), true);
  }
  student_stop.store(true);
  if (student_thread.joinable()) {
    student_thread.join();
  }
  if (student) {
    student->stop();
  }
  devices->stop();
  for (const rig::ServedDevice& d : devices->devices()) {
    const sim::wire::FaultCounters c = devices->fault_counters(d.id);
    const std::uint64_t corrupted = c.corrupted_to_device + c.corrupted_from_device;
    const std::uint64_t lost = c.dropped_to_device + c.dropped_from_device;
    std::printf("  %-10s %" PRIu64 " bytes in, %" PRIu64 " out; %" PRIu64 " corrupted, %" PRIu64
                " lost\n",
                d.name.c_str(), c.bytes_to_device, c.bytes_from_device, corrupted, lost);
  }
  station.finish();
  std::printf("swingspin sim: stopped\n");
  return status;
}

}  // namespace swingspin::app
