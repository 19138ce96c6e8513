// Which sample source a command opens, and how: the command line and the
// rig file's [devices.sensor] together. --hardware opens the sensor the rig
// file names, --port / --hid / --bridge name one outright, and a BNO055
// takes its baud, mode, placement and calibration profile from the rig file
// unless the command line gives them (the command line wins). Without any
// of them: the simulated rig.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "swingspin/core/result.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/rig/simulated_source.hpp"
#include "swingspin/rig/source.hpp"

namespace swingspin::rig {

struct SourceOptions {
  std::string port;                ///< BNO055 port; empty: not a BNO055
  std::string bridge_port;         ///< the firmware bridge's port; empty: not the bridge
  std::optional<std::string> hid;  ///< HID sensor (empty string: the first found)
  /// A second real sensor on the sternum (paired_source.hpp): a BNO055 on
  /// this port, or a HID sensor (a path; empty string: the first found,
  /// so not with a humerus --hid given so too). Only with a humerus sensor on --port,
  /// --hid or --hardware; at most one of the two.
  std::string sternum_port;
  std::optional<std::string> sternum_hid;
  /// --hardware: the sensor the rig file's [devices.sensor] names (filled
  /// into port, hid or bridge_port by resolve_source_options).
  bool hardware = false;
  std::string world_up = "auto";
  int baud = 0;             ///< 0: the rig file's, else the driver's default
  std::string bno055_mode;  ///< "ndof" or "imu"; empty: the rig file's, else ndof
  /// "P0".."P7" or "x,-z,y"; empty: the rig file's placement, else none.
  std::string bno055_placement;
  /// Profile to restore; empty: the rig file's calibration_file, else none.
  std::string bno055_profile;
  /// --save-bno055-profile [FILE]: save the profile at the end (an empty
  /// string: to the rig file's calibration_file, filled in by
  /// resolve_source_options).
  std::optional<std::string> save_bno055_profile;
  SimSourceOptions sim;
  /// A simulated rig's option was given on the command line (refused with
  /// a device source).
  bool sim_options_given = false;
  /// Parse storage of the command line (copied into hid, save_bno055_profile
  /// and sim.mount_error_axis when given).
  std::string hid_arg;
  std::string sternum_hid_arg;
  std::string save_profile_arg;
  std::vector<double> mount_error_axis_arg;
};

/// The command line's sensor options with the rig file's [devices.sensor]
/// filled in.
struct ResolvedSourceOptions {
  SourceOptions options;
  /// For stderr: a calibration_file that does not exist yet (the chip then
  /// calibrates from scratch), settings of the rig file that do not apply
  /// to its driver.
  std::vector<std::string> warnings;
};

/// Reads the rig file at `rig_path`'s [devices] (only when a device is
/// named: --hardware, --port, --bridge, or --save-bno055-profile without a
/// file; the simulated rig never reads it) and combines it with the command
/// line:
///  - --hardware without --port / --hid / --bridge: the sensor of
///    [devices.sensor] by its driver: bno055 -> port, hid -> hid (its port,
///    or the first found), bridge -> bridge_port (its port, else
///    [devices.servos]'s: the bridge is one board);
///  - a BNO055 (either way) with a [devices.sensor] of driver bno055: baud,
///    mode, placement and calibration_file where the command line leaves
///    them empty; the bridge likewise takes the baud of a bridge entry;
///  - calibration_file relative to the rig file's folder; one that does not
///    exist is left out with a warning (the first run, before a profile has
///    been saved), but stays the default target of --save-bno055-profile.
/// Errors: the rig file's [devices] errors (file:line:key); not_found for
/// --hardware when the rig file has no [devices.sensor] (the message names
/// the file and the section) or its bridge entry names no port;
/// out_of_range starting with the option's name (usage: exit status 2) for
/// --bno055-* or --save-bno055-profile without a BNO055, and for
/// --save-bno055-profile without a file when the rig file names none.
Result<ResolvedSourceOptions> resolve_source_options(const SourceOptions& cli,
                                                     const std::string& rig_path);

/// The simulated rig unless --port, --hid or --bridge says otherwise, paired
/// with a sternum sensor when --sternum-port or --sternum-hid names one (run
/// resolve_source_options first for --hardware and the rig file's
/// settings). Errors: out_of_range for conflicting options (exit status 2 in
/// the commands), else the source's own.
Result<std::unique_ptr<SampleSource>> open_source(const RigDescription& rig,
                                                  const SourceOptions& options);

/// Options that cannot go together (both a port and a HID sensor, a
/// simulated option with a device or --hardware): the message, or empty
/// when fine.
std::string conflicting_source_options(const SourceOptions& options);

/// A usage error (exit status 2 in the commands): out_of_range with a
/// message that starts with an option's name ("--...").
bool is_usage_error(const Error& e);

}  // namespace swingspin::rig
