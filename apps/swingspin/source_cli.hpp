// The sample-source options of `swingspin readout` and `calibrate` (and
// later `mirror`) on the command line: --hardware, --port, --bridge, --hid,
// --world-up, --baud, --bno055-mode, --bno055-placement, --bno055-profile,
// --save-bno055-profile and the simulated rig's --motion, --two-sensors,
// --raw, --typical-errors, --mount-error-deg, --mount-error-axis, --pace,
// --motion-speed-deg-s, --seed. The commands combine them with the rig
// file's [devices.sensor] (rig::resolve_source_options; the command line
// wins).
#pragma once

#include "swingspin/rig/source_options.hpp"

namespace CLI {
class App;
}

namespace swingspin::app {

/// Registers the options on `sub`, and a parse callback that fills
/// SourceOptions::hid, save_bno055_profile, sim.mount_error_axis and
/// sim_options_given. `calibrating`: without --motion (the calibration's
/// own movements replace it).
void add_source_options(CLI::App* sub, rig::SourceOptions& options, bool calibrating);

}  // namespace swingspin::app
