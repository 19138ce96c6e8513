// `swingspin jog`: move one joint at a time from the keyboard, as a builder
// does when first assembling the model, and write each joint's zero offset
// and direction back into the rig file.
#pragma once

#include <string>

#include "swingspin/rig/backend.hpp"

namespace swingspin::app {

struct JogOptions {
  std::string rig_path;  ///< empty: the default rig
  rig::BackendOptions backend;
  double step_deg = 1.0;
  double big_step_deg = 10.0;
  /// A held key's speed (the rig's own limits for single steps).
  double jog_speed_deg_s = 30.0;
  double rate_hz = 100.0;
};

/// Reads keys from standard input (raw mode on a terminal; a pipe works
/// too, for scripts) until q or end of input; returns the exit status.
int run_jog(const JogOptions& options);

}  // namespace swingspin::app
