// Choosing the device backend of a session from the command line and the
// rig file: the in-process simulated rig unless hardware is asked for
// (--port, or --hardware to use the rig file's [devices]); on hardware,
// the servo driver follows the joints' bus kind (Maestro, Dynamixel, the
// firmware bridge), with the e-stop and power-enable lines when the rig
// file names them. The simulated devices of `swingspin sim` on
// pseudo-terminals are opened exactly like hardware.
//
// The order on hardware: the e-stop input and the power-enable line first
// (a rig file that requires an e-stop refuses the session when it cannot
// be opened, before any byte goes to the servos); nothing is powered while
// the e-stop is pressed; then the power on, and the servo driver opened and
// probed; a driver that fails switches the power off again. Hobby servos
// cannot be read back: unless the driver reads back the pulse it last sent,
// or BackendOptions::assumed_start_rad says where they stand, they are
// taken to stand at the zero pose (the description says so).
//
// Threading: setup-time (opens devices, allocates, blocks for replies).
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "swingspin/core/result.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/rig/session.hpp"

namespace swingspin::rig {

struct BackendOptions {
  std::string port;       ///< servo controller port (overrides the rig file); implies hardware
  bool hardware = false;  ///< use the rig file's [devices]
  int baud = 0;           ///< 0: the rig file's, else the driver's default
  /// Hobby servos cannot be read back: where the servos are assumed to
  /// stand at start-up (default: the zero pose, the arm hanging).
  std::optional<JointAngles> assumed_start_rad;
};

[[nodiscard]] inline bool wants_hardware(const BackendOptions& b) {
  return b.hardware || !b.port.empty();
}

/// Opens the session on the backend the options choose. Errors say which
/// device failed and how (port, driver, reply).
Result<std::unique_ptr<RigSession>> open_session(const RigDescription& rig,
                                                 const std::string& rig_path,
                                                 const BackendOptions& backend,
                                                 const SessionOptions& options);

}  // namespace swingspin::rig
