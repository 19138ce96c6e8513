// A session on a rig: the controller, the fixed-rate loop and the device
// backend, with moves planned and executed one after another. Today the
// backend is the in-process simulated rig; the drivers issue adds hardware
// behind the same seams.
//
// Threading: single-threaded (the loop ticks on the caller's thread).
// Setup and planning allocate; the tick lambda inside move_to() calls only
// real-time-safe code (Controller::tick, the sim's bus); progress is
// reported between bursts of ticks, outside the tick.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "swingspin/core/controller.hpp"
#include "swingspin/core/planner.hpp"
#include "swingspin/drivers/rt_loop.hpp"
#include "swingspin/sim/sim_rig.hpp"

namespace swingspin::app {

struct SessionOptions {
  double rate_hz = 100.0;  ///< loop rate (hobby servos: 100 Hz; up to 1000)
  bool realtime = false;   ///< pace the simulated rig to the wall clock
  double settle_timeout_s = 1.0;
  sim::SimConfig sim;
};

struct MoveProgress {
  double fraction = 0.0;  ///< of the plan's duration
  PlanPhase phase = PlanPhase::hold;
  Rotation q_thorax_humerus = Rotation::identity();  ///< where the rig is
};

struct MoveResult {
  Rotation target = Rotation::identity();
  Rotation reached = Rotation::identity();  ///< measured on the rig after settling
  double error_rad = 0.0;
  double plan_duration_s = 0.0;
  double time_taken_s = 0.0;       ///< rig time from start to settled
  SwingSpin swing_spin;            ///< of the planned rotation, relative to the long axis
  JointAngles peak_speed_rad_s{};  ///< measured on the rig
  JointAngles final_angles_rad{};
};

class RigSession {
 public:
  static Result<std::unique_ptr<RigSession>> open_simulated(const RigDescription& rig,
                                                            const SessionOptions& options);

  /// Plans from where the rig is commanded and runs the plan to the end,
  /// then waits for the servos to settle. The plan is checked completely
  /// before anything moves: on error nothing has moved.
  Result<MoveResult> move_to(const Rotation& target, PlanMode mode,
                             const std::function<void(const MoveProgress&)>& progress = {});
  /// Holds the pose for `seconds` of rig time.
  void hold(double seconds);

  [[nodiscard]] Rotation measured_orientation() const noexcept;
  [[nodiscard]] JointAngles measured_angles_rad() const noexcept;
  [[nodiscard]] double time_s() const noexcept;
  [[nodiscard]] const RigDescription& rig() const noexcept { return rig_; }
  [[nodiscard]] drivers::LoopStats loop_stats() const { return loop_->stats(); }
  [[nodiscard]] const SessionOptions& options() const noexcept { return options_; }
  /// Wall-clock seconds spent in moves, planning included (for the
  /// speed-up over real time).
  [[nodiscard]] double wall_s() const noexcept { return wall_s_; }
  [[nodiscard]] Controller& controller() noexcept { return *controller_; }
  /// What the real-time set-up did (only tried when pacing to the wall
  /// clock; a simulated clock needs no priority).
  [[nodiscard]] const std::string& realtime_report() const noexcept { return realtime_.report; }

  /// The host's e-stop: Ctrl-C (SIGINT) or SIGTERM latch the controller's
  /// stop at the next tick (the handler only stores to an atomic flag).
  static void install_stop_signals();

 private:
  RigSession(const RigDescription& rig, const SessionOptions& options)
      : rig_(rig), options_(options) {}
  bool settled() noexcept;
  Result<MoveResult> move_to_timed(const Rotation& target, PlanMode mode,
                                   const std::function<void(const MoveProgress&)>& progress);
  void run_ticks(std::size_t n);

  RigDescription rig_;
  SessionOptions options_;
  std::unique_ptr<sim::SimRig> sim_;
  std::unique_ptr<Clock> pacing_;
  std::unique_ptr<Controller> controller_;
  std::unique_ptr<drivers::RtLoop> loop_;
  double wall_s_ = 0.0;
  drivers::RealtimeSetup realtime_;
};

}  // namespace swingspin::app
