// The readout's display loop on a terminal or a pipe (`swingspin readout`,
// `replay`): the rig layer's sample loop (swingspin/rig/sample_loop.hpp)
// with the command line's sinks:
//  - on a terminal, the frame (readout_view.hpp) redrawn in place at
//    --rate-hz (20..100), one write() per frame, the cursor hidden while it
//    runs and shown again on every way out (Ctrl-C included: SIGINT and
//    SIGTERM only set a flag the loop checks);
//  - with --json, one sample object per line, flushed at once (schema 2,
//    docs/JSON.md);
//  - otherwise (stdout not a terminal), one text line per second of sensor
//    time, so a sensor that has gone stale still gets its line saying so;
//  - with --record, every sample to the recording (flushed per row);
//  - with --web, the browser view (paced by web::WebPublisher).
// A closed pipe ends the loop quietly (interrupted).
//
// Threading: single-threaded. Not real-time: display and file I/O.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "swingspin/core/readout.hpp"
#include "swingspin/readout_io/recording.hpp"
#include "swingspin/rig/sample_loop.hpp"
#include "swingspin/rig/source.hpp"
#include "swingspin/web/publisher.hpp"

namespace swingspin::app {

struct LoopConfig {
  bool json = false;
  bool tty = false;  ///< redraw frames (else text lines, unless json)
  double rate_hz = 30.0;
  double duration_s = 0.0;  ///< of source time; 0: until the source ends or Ctrl-C
  std::string command = "readout";
  std::string calibration_text;
  readout_io::RecordingWriter* recorder = nullptr;
  /// The browser view's publisher (null: none); its samples are those of
  /// the JSON lines.
  web::WebPublisher* web = nullptr;
  std::string web_url;  ///< shown in the terminal frame
  /// More sinks after the command line's own (an MQTT station).
  std::vector<rig::SampleSink*> extra_sinks;
};

struct DisplayResult : rig::LoopResult {
  std::uint64_t frames = 0;  ///< terminal frames drawn
};

/// Runs the loop on `out` (stdout in the commands). Errors: the source's
/// (poll), io from the recorder.
Result<DisplayResult> run_display_loop(rig::SampleSource& source, ReadoutPipeline& pipeline,
                                       const LoopConfig& config, std::FILE* out);

/// The run's summary line (samples, rate, display rate, "stopped"), the
/// readout against the simulated rig's truth, the recomputed against the
/// recorded angles, and the recording's rows, on `to`.
void print_summary(const char* command, const DisplayResult& result, std::FILE* to,
                   const readout_io::RecordingWriter* recorder);

/// SIGINT/SIGTERM set the stop flag the loops check; SIGPIPE is ignored
/// (a closed pipe ends the loop through its write error).
void install_readout_signals();

/// SIGINT and SIGTERM call `on_stop` (which should only set a flag);
/// SIGPIPE is ignored (a closed pipe is a write error, not a death).
void install_stop_signals(void (*on_stop)(int));
/// The flag (for the calibrate command's loops).
bool readout_stop_requested() noexcept;

}  // namespace swingspin::app
