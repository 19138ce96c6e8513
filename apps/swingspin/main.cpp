// swingspin: the command line of the rig.
#include <array>
#include <cmath>
#include <fstream>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "calibrate_cmd.hpp"
#include "demo_cmd.hpp"
#include "devices_cmd.hpp"
#include "drive_cmd.hpp"
#include "frames_cmd.hpp"
#include "jog_cmd.hpp"
#include "mirror_cmd.hpp"
#include "mqtt_options.hpp"
#include "readout_cmd.hpp"
#include "sim_cmd.hpp"
#include "swingspin/core/angles.hpp"
#include "view_cmd.hpp"

namespace {

constexpr const char* kFramesFooter = R"(
Each subcommand reads one JSON object per line (standard input, or FILE) and
writes one JSON object per line, flushed at once, so it can be driven through a
pipe. Quaternions are [w, x, y, z] (w first), vectors [x, y, z], angles in
degrees. A rotation is {"quaternion": [w,x,y,z]} or {"axis": [x,y,z],
"angle_deg": a}; a frame is {"F1": v, "F2": v, "F3": v}. A bad line answers
{"error": {"code": ..., "message": ..., "line": n}} and the rest go on.
Exit status: 0 all lines ok, 1 some line failed, 2 usage error.

Examples (the essay's worked examples):
  echo '{"beta": [0,1,0], "alpha": [1,0,0]}' | swingspin frames ratio
      -> the quaternion k: [0,0,0,1], angle 90
  echo '{"rotation": {"axis": [1,1,0], "angle_deg": 180},
         "framed_vector": {"E": [2,0,0], "F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}}' \
    | tr -d '\n' | swingspin frames rotate
  echo '{"from": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]},
         "to":   {"F1": [0,1,0], "F2": [0,0,1], "F3": [1,0,0]}}' \
    | tr -d '\n' | swingspin frames solve
      -> rotation (1 + i + j + k)/2, 120 degrees about (i + j + k)/sqrt 3
)";

/// Where a command moving the rig finds it: the simulated rig, unless a
/// port (or the rig file's [devices], with --hardware) says otherwise.
void add_backend_options(CLI::App* sub, swingspin::rig::BackendOptions& b) {
  sub->add_option("--port", b.port,
                  "Drive the servo controller on this serial port (a path, a `swingspin sim` "
                  "link, or usb:VID:PID[:SERIAL]) instead of the simulated rig");
  sub->add_flag("--hardware", b.hardware,
                "Drive the hardware the rig file's [devices] names (servos, e-stop, power)");
  sub->add_option("--baud", b.baud, "Serial baud rate (default: the rig file's, or the driver's)")
      ->check(CLI::Range(1200, 4500000));
}

struct FramesSub {
  swingspin::cli::FramesOp op;
  const char* name;
  const char* help;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "swingspin: quaternion analysis of anatomical movement, and a rig that drives a "
      "servo-actuated teaching model of the shoulder."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("swingspin 0.1.0"));

  CLI::App* frames = app.add_subcommand(
      "frames", "The quaternion core on JSON lines: rotate, ratio, decompose, solve.");
  frames->require_subcommand(1);
  frames->footer(kFramesFooter);
  double kind_tolerance_deg = swingspin::rad_to_deg(swingspin::kKindToleranceRad);
  frames
      ->add_option("--kind-tolerance-deg", kind_tolerance_deg,
                   "Swing or spin angles at or below this count as zero when naming the "
                   "kind of rotation")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);

  const std::array<FramesSub, 4> subs{{
      {swingspin::cli::FramesOp::rotate, "rotate",
       "Turn a framed vector by Euler's formula S' = R S R^-1, about the origin or the axis "
       R"(through "center". In: {"rotation": R, "framed_vector": {"L","E","F1",)"
       R"("F2","F3"}, "center": v?})"},
      {swingspin::cli::FramesOp::ratio, "ratio",
       "The ratio of two vectors q = beta * alpha^-1: tensor, angle and axis. In: "
       R"({"beta": v, "alpha": v})"},
      {swingspin::cli::FramesOp::decompose, "decompose",
       "Split a rotation, relative to an axis, into a swing of the axis followed by a spin "
       R"(about its image (rotation = spin * swing). In: {"rotation": R, "axis": v})"},
      {swingspin::cli::FramesOp::solve, "solve",
       "The rotation carrying one frame onto another, derived as a swing of one frame axis "
       "then a spin about its image; a least-squares best fit for frames that are not "
       R"(congruent. In: {"from": FRAME, "to": FRAME, "axis": "F1"|"F2"|"F3"?})"},
  }};
  std::string input_path = "-";
  swingspin::cli::FramesOp chosen = swingspin::cli::FramesOp::rotate;
  for (const FramesSub& s : subs) {
    CLI::App* sub = frames->add_subcommand(s.name, s.help);
    sub->add_option("FILE", input_path, "Read requests from FILE instead of standard input")
        ->capture_default_str();
    sub->footer(kFramesFooter);
    sub->callback([&chosen, op = s.op] { chosen = op; });
  }

  swingspin::app::DemoOptions demo_options;
  CLI::App* demo = app.add_subcommand(
      "demo",
      "The main job: the shoulder model runs through Codman's paradox (on the simulated rig, "
      "or on the model's servos with --port or --hardware): three swings that add up to a 90 deg "
      "spin, then it reaches the same end pose directly by "
      "the swing-then-spin derivation of the essay.");
  demo->add_option("--rig", demo_options.rig_path,
                   "Rig file (TOML) of the model; default: rigs/gimbal_yxy.toml");
  demo->add_flag("--json", demo_options.json, "One JSON object per line instead of tables");
  demo->add_flag("--realtime", demo_options.realtime,
                 "Pace the simulated rig to the wall clock (default: as fast as it goes)");
  demo->add_option("--rate-hz", demo_options.rate_hz, "Control loop rate")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1000.0));
  add_backend_options(demo, demo_options.backend);
  swingspin::app::add_web_options(demo, demo_options.web);
  swingspin::app::add_mqtt_options(demo, demo_options.mqtt);
  demo->add_flag("--check", demo_options.check,
                 "Plan and check the whole demo, print what each move would do and move nothing; "
                 "exit 0 only when all of it would run");
  demo->add_flag("--web-start-now", demo_options.web_start_now,
                 "With --web, start moving at once (default: when a page is open)");

  swingspin::app::DriveOptions drive_options;
  CLI::App* drive = app.add_subcommand(
      "drive",
      "Move the rig (simulated, or the model's servos with --port or --hardware) to a target, "
      "or run a sequence file, with a progress "
      "display and a summary. The rig starts with the arm hanging (the zero pose).");
  drive->add_option("--rig", drive_options.rig_path, "Rig file (TOML); default: the gimbal");
  drive
      ->add_option("--isb", drive_options.isb_deg,
                   "Target as ISB humerothoracic angles: PLANE ELEVATION AXIAL (deg; plane 0 = "
                   "abduction, 90 = flexion; elevation positive raised; axial positive internal)")
      ->expected(3);
  drive
      ->add_option("--quaternion", drive_options.quaternion,
                   "Target q_thorax_humerus as W X Y Z (w first; normalised)")
      ->expected(4);
  drive
      ->add_option("--axis-angle", drive_options.axis_angle,
                   "Target as a rotation from the zero pose: X Y Z ANGLE_DEG (thorax axes)")
      ->expected(4);
  drive
      ->add_option("--frame", drive_options.frame,
                   "Target humerus frame F1 F2 F3 in thorax coordinates (9 numbers)")
      ->expected(9);
  drive->add_option("--sequence", drive_options.sequence_path,
                    "Run a sequence file (see sequences/README.md); - reads standard input");
  drive->add_option("--recording", drive_options.recording_path,
                    "Play a recorded movement (a `readout --record` file, calibrated as "
                    "recorded): slowed where the joints' limits demand it, clamped where out "
                    "of reach, both reported (docs/PLAYBACK.md)");
  drive->add_option("--speed", drive_options.speed, "With --recording: times the recorded pace")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 100.0));
  drive->add_flag("--check", drive_options.check,
                  "Plan and check every move (limits, speeds), print what each would do "
                  "and move nothing; exit 0 only when all of them would run");
  drive->add_flag("--resume", drive_options.resume,
                  "After a stop: acknowledge a fault the servos latched, measure the pose, go on");
  drive->add_option("--mode", drive_options.mode, "swing_then_spin, direct or joint")
      ->capture_default_str();
  drive->add_flag("--json", drive_options.json, "One JSON object per move and a summary");
  drive->add_flag("--realtime", drive_options.realtime, "Pace the simulated rig to the wall clock");
  drive->add_option("--rate-hz", drive_options.rate_hz, "Control loop rate")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1000.0));
  add_backend_options(drive, drive_options.backend);
  swingspin::app::add_mqtt_options(drive, drive_options.mqtt);

  swingspin::app::JogOptions jog_options;
  CLI::App* jog = app.add_subcommand(
      "jog",
      "Move one joint at a time from the keyboard (1 2 3 select, + - step, ] [ big step, g go to, "
      "z set "
      "zero, r reverse, w write to the rig file, q quit), as when first assembling a model.");
  jog->add_option("--rig", jog_options.rig_path, "Rig file (TOML); default: the gimbal");
  jog->add_option("--step-deg", jog_options.step_deg, "Small step")->capture_default_str();
  jog->add_option("--big-step-deg", jog_options.big_step_deg, "Big step")->capture_default_str();
  jog->add_option("--jog-speed-deg-s", jog_options.jog_speed_deg_s, "Speed while a key is held")
      ->capture_default_str();
  add_backend_options(jog, jog_options.backend);

  swingspin::app::SimCmdOptions sim_options;
  CLI::App* sim = swingspin::app::add_sim_command(app, sim_options);

  swingspin::app::ReadoutOptions readout_options;
  CLI::App* readout = swingspin::app::add_readout_command(app, readout_options);
  swingspin::app::MirrorCmdOptions mirror_options;
  CLI::App* mirror = swingspin::app::add_mirror_command(app, mirror_options);
  swingspin::app::ReplayOptions replay_options;
  CLI::App* replay = swingspin::app::add_replay_command(app, replay_options);
  swingspin::app::CalibrateOptions calibrate_options;
  CLI::App* calibrate = swingspin::app::add_calibrate_command(app, calibrate_options);

  swingspin::app::ViewCmdOptions view_options;
  CLI::App* view = swingspin::app::add_view_command(app, view_options);

  swingspin::app::DevicesOptions devices_options;
  CLI::App* devices = app.add_subcommand(
      "devices", "List the serial ports (with USB identity) and HID orientation sensors seen.");
  devices->add_flag("--json", devices_options.json, "One JSON object");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  if (demo->parsed()) {
    return swingspin::app::run_demo(demo_options);
  }
  if (drive->parsed()) {
    return swingspin::app::run_drive(drive_options);
  }
  if (jog->parsed()) {
    return swingspin::app::run_jog(jog_options);
  }
  if (sim->parsed()) {
    return swingspin::app::run_sim(sim_options);
  }
  if (devices->parsed()) {
    return swingspin::app::run_devices(devices_options);
  }
  if (readout->parsed()) {
    return swingspin::app::run_readout(readout_options);
  }
  if (mirror->parsed()) {
    return swingspin::app::run_mirror(mirror_options);
  }
  if (replay->parsed()) {
    return swingspin::app::run_replay(replay_options);
  }
  if (view->parsed()) {
    return swingspin::app::run_view(view_options);
  }
  if (calibrate->parsed()) {
    return swingspin::app::run_calibrate(calibrate_options);
  }

  swingspin::cli::FramesOptions options;
  options.kind_tolerance_rad = swingspin::deg_to_rad(kind_tolerance_deg);
  std::ios::sync_with_stdio(false);
  if (input_path == "-") {
    return swingspin::cli::run_frames(chosen, std::cin, std::cout, options);
  }
  std::ifstream file(input_path);
  if (!file) {
    std::cerr << "swingspin frames: cannot open " << input_path << "\n";
    return 2;
  }
  return swingspin::cli::run_frames(chosen, file, std::cout, options);
}
