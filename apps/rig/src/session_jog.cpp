// RigSession::start_joint_move: the jog's non-blocking joint move (kept
// apart from session.cpp's move execution).
#include <algorithm>
#include <cmath>

#include "swingspin/rig/session.hpp"

namespace swingspin::rig {

Status RigSession::start_joint_move(const JointAngles& target_rad, double max_speed_rad_s) {
  if (!(max_speed_rad_s > 0.0) || !std::isfinite(max_speed_rad_s)) {
    return Error{ErrorCode::out_of_range, "the jog speed must be a finite speed above 0"};
  }
  if (controller_->state() == ControllerState::moving) {
    return Error{ErrorCode::out_of_range, "still moving: the last move has not ended"};
  }
  // The planner keeps every joint within a fraction of its speed limit: a
  // copy of the rig whose limits make that fraction the asked speed (never
  // above the rig's own limits at that fraction).
  PlanOptions po;
  RigDescription slow = rig_;
  for (JointSpec& j : slow.joints) {
    j.max_speed_rad_s = std::min(j.max_speed_rad_s, max_speed_rad_s / po.limit_fraction);
  }
  po.period_s = 1.0 / options_.rate_hz;
  auto plan = plan_joint_move(slow, controller_->command_rad(), target_rad, po);
  if (!plan) {
    return plan.error();
  }
  return load(std::move(plan).value());
}

}  // namespace swingspin::rig
