// The simulated rig as a sample source: a rig session on the in-process
// simulated backend (RigSession::open_simulated: its controller, planner and
// loop) with the rig's sensors read after every tick. A scripted motion
// moves the arm, repeated: a sequence (apps/sequence) run move by move; the
// built-in names are the shipped sequences (motions.hpp). For `swingspin
// calibrate` the rig performs the reference pose and the flexion itself
// (SampleSource::perform).
//
// The loop runs at 200 Hz of rig time (a tick every 5 ms): the fused
// sensor (100 Hz) is seen at every sample, and the raw sensor's FIFO
// (200 Hz) is drained well within the ~20 ms of servo history the rig keeps
// for it. Paced, poll() moves the rig on by the wall time that passed
// (times the pace); unpaced, by 50 ms of rig time per call.
//
// Threading and context: see source.hpp.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <Eigen/Core>

#include "swingspin/core/result.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/rig/motions.hpp"
#include "swingspin/rig/source.hpp"

namespace swingspin::rig {

struct SimSourceOptions {
  /// The scripted motion, repeated: a built-in name (motions.hpp:
  /// kBuiltInMotions) or a sequence file's path.
  std::string motion = "codman";
  bool two_sensors = false;     ///< a second sensor on the sternum
  bool raw = false;             ///< raw accel/gyro/mag sensors through the core AHRS
  bool typical_errors = false;  ///< typical_imu_config / typical_raw_imu_config
  /// A deliberate mis-mounting of the humerus sensor: angle_deg about
  /// mount_error_axis (sensor axes; any non-zero length), applied on top of
  /// the rig's nominal q_humerus_imu (and of the typical error, when on).
  double mount_error_deg = 0.0;
  Eigen::Vector3d mount_error_axis = Eigen::Vector3d(1.0, 2.0, 1.0);
  /// Rig seconds per wall-clock second; 0: as fast as poll() is called.
  double pace = 1.0;
  /// The wall clock the pace counts against; nullptr: the system's steady
  /// clock. (Tests pass a clock they move by hand.) Must outlive the source.
  const Clock* wall = nullptr;
  /// The joints' speed limit for the scripted motion (deg/s, also the
  /// simulated servos' rated speed), so the motion can be followed by eye;
  /// at most the rig's own limit.
  double motion_speed_deg_s = 90.0;
  std::uint64_t seed = 1;
};

/// The rig's fused (100 Hz) or raw (200 Hz) sensor. Errors: out_of_range
/// or not_found for a bad option (naming it), the sequence file's errors,
/// the simulator's.
Result<std::unique_ptr<SampleSource>> open_simulated_source(const RigDescription& rig,
                                                            const SimSourceOptions& options);

}  // namespace swingspin::rig
