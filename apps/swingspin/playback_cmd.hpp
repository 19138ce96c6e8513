// `swingspin drive --recording FILE.csv [--speed X] [--check]`: a recorded
// movement played on the model (rig/playback.hpp), for drive_cmd.cpp.
#pragma once

#include "drive_cmd.hpp"

namespace swingspin::app {

/// Plans the playback of options.recording_path whole, prints what it
/// slows and clamps, and (without --check) runs it. The exit status: 0; 1
/// when the rig file, the recording, the backend or the playback fails; 2
/// for options that do not go with --recording.
int run_playback(const DriveOptions& options);

}  // namespace swingspin::app
