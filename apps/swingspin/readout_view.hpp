// What `swingspin readout` and `replay` show of a sample: the full-screen
// frame a terminal redraws in place (cursor home, every line cleared to its
// end, the rest of the screen cleared last: no scrolling, no flicker), and
// the one-line form written once a second when stdout is not a terminal.
// The frame lays itself out for the terminal's width: the wide layout from
// kWideColumns, a narrow one (80 x 24) below.
// docs/READOUT.md is the user's description.
//
// Threading: pure functions.
#pragma once

#include <cstddef>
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
  /// The terminal's size: below kWideColumns the narrow layout (80
  /// columns); every line is cut to columns - 1 and the frame to rows - 1
  /// lines, so it never wraps or scrolls. 0: not known (the wide layout,
  /// nothing cut).
  std::size_t columns = 0;
  std::size_t rows = 0;
};

/// The narrowest terminal the wide layout is made for.
inline constexpr std::size_t kWideColumns = 115;

struct TerminalSize {
  std::size_t columns = 80;
  std::size_t rows = 24;
};
/// The size of the terminal on `fd` (TIOCGWINSZ), else $COLUMNS and $LINES,
/// else 80 x 24.
TerminalSize terminal_size(int fd);

/// The full-screen frame: starts with cursor home, every line ends with
/// clear-to-end-of-line, ends with clear-to-end-of-screen.
std::string render_frame(const FrameView& view);
/// The one-line form (stdout not a terminal), with a newline.
std::string render_line(const FrameView& view);

}  // namespace swingspin::app
