// What `swingspin readout` and `replay` show of a sample: the full-screen
// frame a terminal redraws in place (cursor home, every line cleared to its
// end, the rest of the screen cleared last: no scrolling, no flicker), and
// the one-line form written once a second when stdout is not a terminal.
// docs/READOUT.md is the user's description.
//
// Threading: pure functions.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "swingspin/core/readout.hpp"
#include "swingspin/rig/source.hpp"

namespace swingspin::app {

/// What one frame (or one text line) shows.
struct FrameView {
  std::string command = "readout";  ///< "readout" or "replay"
  std::string source;               ///< the source's description
  std::string calibration;          ///< "calibrated from ..." / "UNCALIBRATED: ..."
  bool calibrated = false;
  std::optional<rig::SourceSample> sample;   ///< the newest
  std::optional<AnatomicalReadout> readout;  ///< of the newest
  rig::SourceStatus status;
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

}  // namespace swingspin::app
