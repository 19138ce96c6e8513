// `swingspin readout` and `swingspin replay`: the live anatomical readout of a
// sensor on the humerus (core/readout.hpp), in the terminal, as JSON lines,
// and recorded to CSV (readout_io/recording.hpp); docs/READOUT.md is the
// user's description (sign conventions, singular poses, tolerances, file
// formats, the flush policy).
//
// The display loop (run_display_loop) is shared by both commands: it polls
// a SampleSource (sensor_source.hpp), runs every sample through a
// ReadoutPipeline, and
//  - on a terminal, redraws a fixed frame in place at --rate-hz (20..100):
//    cursor home, each line followed by clear-to-end-of-line, the rest of
//    the screen cleared, one write() per frame, the cursor hidden while it
//    runs and shown again on every way out (Ctrl-C included: SIGINT and
//    SIGTERM only set a flag the loop checks);
//  - with --json, writes one JSON object per sample, flushed at once
//    (schema: docs/READOUT.md, sample_json());
//  - otherwise (stdout not a terminal), one text line per second of sensor
//    time;
//  - with --record, writes every sample to the recording (flushed per row).
//
// Threading: single-threaded (the sources' drivers read in their own
// threads). Not real-time: display and file I/O.
#pragma once

#include <cstdint>
#include <cstdio>
#include <functional>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "sensor_source.hpp"
#include "swingspin/core/readout.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/readout_io/recording.hpp"
#include "web_options.hpp"

namespace CLI {
class App;
}

namespace swingspin::app {

struct ReadoutOptions {
  std::string rig_path;  ///< empty: the default rig
  SourceOptions source;
  std::string calibration_path;  ///< empty: uncalibrated (the rig's nominal mounting)
  bool json = false;
  std::string record_path;  ///< empty: no recording
  double rate_hz = 30.0;    ///< terminal refresh, 20..100
  double duration_s = 0.0;  ///< of sensor time; 0: until Ctrl-C
  WebOptions web;           ///< --web: the browser view
};

struct ReplayOptions {
  std::string path;
  std::string rig_path;  ///< for a recording without a mounting in its header
  bool json = false;
  double speed = 1.0;  ///< times the recorded pace; 0: as fast as it goes
  double rate_hz = 30.0;
  WebOptions web;  ///< --web: the browser view
};

/// Registers `readout` on `app` (filling `options` when parsed); the caller
/// checks ->parsed() and calls run_readout.
CLI::App* add_readout_command(CLI::App& app, ReadoutOptions& options);
/// Exit status: 0 after a clean stop (duration, Ctrl-C, a closed pipe), 1
/// when the rig file (--hardware without [devices.sensor] included), the
/// calibration file, the sensor, the recording or --save-bno055-profile
/// fails (the message says which and where), 2 for options that conflict.
int run_readout(const ReadoutOptions& options);

CLI::App* add_replay_command(CLI::App& app, ReplayOptions& options);
/// Exit status: 0 at the end of the recording (a cut-short last row is
/// skipped with a warning on stderr), 1 for a file that cannot be read or
/// parsed, 2 for bad options.
int run_replay(const ReplayOptions& options);

/// Registers the sample-source options (--hardware, --port, --bridge, --hid,
/// --world-up, --baud, --bno055-mode, --bno055-placement, --bno055-profile,
/// --save-bno055-profile and the simulated rig's --motion, --two-sensors,
/// --raw, --typical-errors, --mount-error-deg, --mount-error-axis, --pace,
/// --motion-speed-deg-s, --seed) on `sub`, and a parse callback that fills
/// SourceOptions::hid, save_bno055_profile and sim_options_given. Shared
/// with `calibrate`. The commands then combine them with the rig file's
/// [devices.sensor] (resolve_source_options; the command line wins).
void add_source_options(CLI::App* sub, SourceOptions& options, bool calibrating);

// --- pieces of the readout, public for the tests ----------------------------------

/// The mounting used uncalibrated: the rig's q_humerus_imu, the world's
/// vertical as the thorax's (nominal_world_thorax), and with a sternum
/// sensor the simulated one's nominal mounting (identity).
SensorMounting nominal_mounting(const RigDescription& rig, const Eigen::Vector3d& up_world,
                                bool thorax_sensor);

/// The angles as displayed and recorded.
readout_io::RecordedAngles displayed_angles(const AnatomicalReadout& r);

/// One sample's JSON object (docs/READOUT.md, "JSON lines").
nlohmann::json sample_json(const SourceSample& sample, const AnatomicalReadout& r,
                           const SourceStatus& status, SourceKind kind);

/// What one frame (or one text line) shows.
struct FrameView {
  std::string command = "readout";  ///< "readout" or "replay"
  std::string source;               ///< the source's description
  std::string calibration;          ///< "calibrated from ..." / "UNCALIBRATED: ..."
  bool calibrated = false;
  std::optional<SourceSample> sample;        ///< the newest
  std::optional<AnatomicalReadout> readout;  ///< of the newest
  SourceStatus status;
  std::optional<double> rate_hz;  ///< measured over the last second of samples
  double nominal_rate_hz = 0.0;
  std::optional<double> display_hz;  ///< measured frames per wall second
  std::uint64_t samples = 0;
  std::string recording;  ///< "out.csv: 120 rows"; empty when not recording
  std::string web_url;    ///< the browser view's address; empty without --web
};

/// The full-screen frame: starts with cursor home, every line ends with
/// clear-to-end-of-line, ends with clear-to-end-of-screen.
std::string render_frame(const FrameView& view);
/// The one-line form (stdout not a terminal), with a newline.
std::string render_line(const FrameView& view);

struct LoopConfig {
  bool json = false;
  bool tty = false;  ///< redraw frames (else text lines, unless json)
  double rate_hz = 30.0;
  double duration_s = 0.0;  ///< of source time; 0: until the source ends or Ctrl-C
  std::string command = "readout";
  std::string calibration_text;
  readout_io::RecordingWriter* recorder = nullptr;
  /// Called with every sample and its readout (the browser view); empty:
  /// none.
  std::function<void(const SourceSample&, const AnatomicalReadout&, const SourceStatus&)> on_sample;
  /// Called once a loop iteration, after the samples, with the source's
  /// status (the browser view marks a stale sensor); empty: none.
  std::function<void(const SourceStatus&)> on_status;
  std::string web_url;  ///< shown in the terminal frame
};

struct LoopResult {
  std::uint64_t samples = 0;
  std::uint64_t frames = 0;
  double source_s = 0.0;  ///< from the first to the last sample
  double wall_s = 0.0;
  /// Readout against the simulated rig's ground truth (q_thorax_humerus
  /// angular distance), over the samples that carry one.
  std::uint64_t truth_samples = 0;
  double truth_rms_rad = 0.0;
  double truth_max_rad = 0.0;
  /// Replay: the largest difference between a recomputed and a recorded
  /// angle (rad), over the rows that carry angles.
  std::optional<double> recorded_max_diff_rad;
  bool interrupted = false;  ///< Ctrl-C / SIGTERM / a closed pipe
};

/// Runs the loop on `out` (stdout in the commands). Errors: the source's
/// (poll), io from the recorder.
Result<LoopResult> run_display_loop(SampleSource& source, ReadoutPipeline& pipeline,
                                    const LoopConfig& config, std::FILE* out);

/// SIGINT/SIGTERM set the stop flag the loops check; SIGPIPE is ignored
/// (a closed pipe ends the loop through its write error).
void install_readout_signals();
/// The flag (for the calibrate command's loops).
bool readout_stop_requested() noexcept;

}  // namespace swingspin::app
