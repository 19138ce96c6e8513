// Errors of the core: input and device faults, carried in a Result.
//
// Three error channels are kept apart in swingspin: programmer errors are
// asserts, faults of input or devices are an ErrorCode (stable numbers: the
// same numbers go on the wire and into files) carried in a Result, and "no
// value yet" is std::optional.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace swingspin {

/// Stable error numbers. Never renumber; append new codes at the end.
/// out_of_range is for a value outside its allowed range only; a refusal
/// because of state, a caller's mistake, a device's own settings or a
/// missing capability has its own code (16..19).
enum class ErrorCode : std::uint8_t {
  parse = 1,           ///< not JSON, wrong shape, or an unparsable value
  non_finite = 2,      ///< NaN or infinity in input or in a computed result
  zero_length = 3,     ///< a zero vector or zero quaternion where a direction is needed
  coplanar_frame = 4,  ///< the three frame vectors are (nearly) coplanar
  reflection = 5,      ///< two frames differ in handedness: no rotation maps one onto the other
  unknown_axis = 6,    ///< a frame axis name other than F1, F2, F3
  not_unit = 7,        ///< a rotation quaternion that is not unit within tolerance
  duplicate_name = 8,  ///< a name or id given twice where it must be unique (boxes, servo channels)
  not_found = 9,       ///< a name that does not exist
  not_rotation = 10,   ///< a matrix that is not a proper rotation
  out_of_range = 11,   ///< a value outside its allowed range (limits, config)
  unreachable = 12,    ///< a target the mechanism cannot reach within its limits
  io = 13,             ///< an operating-system call on a device failed (open, read, write)
  timeout = 14,        ///< a device did not answer in time
  device = 15,         ///< a device answered with an error, or with bytes that make no sense
  /// The operation is not allowed in the current state of the device or
  /// session: reconnect() or reboot() while Active, clear_fault() on a lost
  /// link, activation while the e-stop is pressed. Another call first
  /// (deactivate, reconnect, release the e-stop) makes it possible.
  invalid_state = 16,
  /// The caller broke the API's contract, not the user's input: no stream
  /// and no opener, a rig whose joints are on another bus kind than the
  /// driver drives. A program error reported as an Error because it
  /// crosses a library boundary.
  usage = 17,
  /// The device works but is set up otherwise than the rig needs (a
  /// Dynamixel not in position control, position limits narrower than the
  /// rig's range, firmware of another protocol version, too few channels):
  /// change the device's settings (or the rig file), not the line.
  device_config = 18,
  /// A valid request this implementation or device cannot carry out (a
  /// baud rate the backend has no constant for, a report layout beyond what
  /// the parser decodes).
  unsupported = 19,
};

/// The contract's name of a code (e.g. "coplanar_frame").
std::string_view to_string(ErrorCode code) noexcept;

/// An error: what went wrong (code) and where (message, for a person).
struct Error {
  ErrorCode code;
  std::string message;
};

}  // namespace swingspin
