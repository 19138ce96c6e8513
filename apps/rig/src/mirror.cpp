#include "swingspin/rig/mirror.hpp"

#include <algorithm>
#include <cmath>

namespace swingspin::rig {
namespace {

/// The window of samples the lag estimate searches, and the least motion
/// of the student over it for the estimate to mean anything.
constexpr double kLagWindow_s = 1.0;
constexpr double kLagMinMotion_rad = 0.035;  // 2 deg

TrackingOptions with_period(TrackingOptions t, double rate_hz) noexcept {
  t.period_s = 1.0 / rate_hz;
  return t;
}

}  // namespace

std::string_view to_string(MirrorState state) noexcept {
  switch (state) {
    case MirrorState::waiting_for_sample:
      return "waiting_for_sample";
    case MirrorState::following:
      return "following";
    case MirrorState::holding:
      return "holding";
    case MirrorState::waiting_for_key:
      return "waiting_for_key";
    case MirrorState::stopped:
      return "stopped";
    case MirrorState::fault:
      return "fault";
  }
  return "unknown";
}

std::string_view to_string(HoldReason reason) noexcept {
  switch (reason) {
    case HoldReason::none:
      return "none";
    case HoldReason::stale_sensor:
      return "stale_sensor";
    case HoldReason::no_samples:
      return "no_samples";
    case HoldReason::link_lost:
      return "link_lost";
  }
  return "unknown";
}

Mirror::Mirror(RigSession& session, const MirrorOptions& options)
    : session_(session),
      options_(options),
      tracker_(session.rig(), with_period(options.tracking, session.options().rate_hz)),
      history_(std::max<std::size_t>(options.history, 2)) {
  options_.tracking = tracker_.options();
  tracker_.reset(session_.controller().command_rad());
}

void Mirror::on_sample(const Rotation& q_thorax_humerus, double source_t_s, bool stale,
                       double age_s) noexcept {
  // Taken when it was measured (as far as the source knows), on the rig's clock.
  const double now = session_.time_s() - (age_s > 0.0 ? age_s : 0.0);
  if (have_sample_) {
    previous_arrival_s_ = newest_arrival_s_;
    previous_source_t_s_ = newest_source_t_s_;
  }
  newest_ = q_thorax_humerus;
  newest_arrival_s_ = now;
  newest_source_t_s_ = source_t_s;
  newest_stale_ = stale;
  pending_ = true;
  if (!stale) {
    history_[history_next_] = {now, q_thorax_humerus};
    history_next_ = (history_next_ + 1) % history_.size();
    history_count_ = std::min(history_count_ + 1, history_.size());
  }
  have_sample_ = true;
}

void Mirror::enter_hold(HoldReason why) noexcept {
  if (state_ != MirrorState::holding) {
    tracker_.hold();
    hold_started_s_ = session_.time_s();
    state_ = MirrorState::holding;
  }
  hold_reason_ = why;
}

void Mirror::tick() noexcept {
  const ControllerState cs = session_.controller().state();
  if (cs == ControllerState::stopped) {
    state_ = MirrorState::stopped;
  } else if (cs == ControllerState::fault || cs == ControllerState::inactive) {
    state_ = MirrorState::fault;
  }
  if (state_ == MirrorState::stopped || state_ == MirrorState::fault) {
    session_.tick(1);  // the controller holds (or writes nothing)
    return;
  }
  const double now = session_.time_s();
  const bool fresh = have_sample_ && !link_lost_ && !newest_stale_ &&
                     now - newest_arrival_s_ <= options_.stale_after_s;
  if (pending_ && fresh) {
    pending_ = false;
    if (state_ == MirrorState::holding) {
      // How long the model held: the gap in the samples, or the time the
      // sensor was stale or its link lost while samples still came.
      const double gap = std::max(newest_arrival_s_ - previous_arrival_s_, now - hold_started_s_);
      last_gap_s_ = gap;
      state_ = gap > options_.long_gap_s ? MirrorState::waiting_for_key : MirrorState::following;
    } else if (state_ == MirrorState::waiting_for_sample) {
      state_ = MirrorState::following;
    }
    if (state_ == MirrorState::following) {
      hold_reason_ = HoldReason::none;
      tracker_.set_target(newest_, newest_source_t_s_ - previous_source_t_s_);
    }
  } else if (have_sample_ && state_ != MirrorState::waiting_for_key) {
    if (link_lost_) {
      enter_hold(HoldReason::link_lost);
    } else if (newest_stale_) {
      enter_hold(HoldReason::stale_sensor);
    } else if (!fresh) {
      enter_hold(HoldReason::no_samples);
    }
  }
  const JointAngles& command = tracker_.step();
  session_.controller().stream_command(command);
  session_.tick(1);
}

bool Mirror::resume() noexcept {
  if (state_ != MirrorState::waiting_for_key) {
    return false;
  }
  // Follow from the newest sample (pending: given to the tracker on the
  // next tick when it is fresh; else the hold continues until one is).
  state_ = MirrorState::holding;
  hold_started_s_ = session_.time_s();
  previous_arrival_s_ = newest_arrival_s_;
  pending_ = have_sample_;
  return true;
}

void Mirror::restart() noexcept {
  tracker_.reset(session_.controller().command_rad());
  state_ = MirrorState::holding;
  hold_started_s_ = session_.time_s();
  previous_arrival_s_ = newest_arrival_s_;
  pending_ = have_sample_;
}

MirrorStatus Mirror::status() const {
  MirrorStatus s;
  s.state = state_;
  s.hold_reason = hold_reason_;
  s.t_s = session_.time_s();
  s.last_gap_s = last_gap_s_;
  s.controller = session_.controller().state();
  s.command_rad = tracker_.position_rad();
  s.speed_rad_s = tracker_.speed_rad_s();
  const TrackIk& ik = tracker_.ik();
  s.clamped = tracker_.has_target() && !ik.reachable;
  s.clamp_distance_rad = s.clamped ? ik.distance_rad : 0.0;
  s.damped = tracker_.has_target() && ik.damped;
  s.model = session_.measured_orientation();
  if (have_sample_) {
    s.age_s = s.t_s - newest_arrival_s_;
    s.student = newest_;
    s.error_rad = newest_.angular_distance_rad(s.model);
  }
  // The lag: the recent sample nearest the model's pose.
  if (history_count_ >= 2) {
    const std::size_t n = history_.size();
    const Kept& newest = history_[(history_next_ + n - 1) % n];
    double best = 1e9;
    double best_arrival = newest.arrival_s;
    double motion = 0.0;
    for (std::size_t k = 0; k < history_count_; ++k) {
      const Kept& e = history_[(history_next_ + n - 1 - k) % n];
      if (newest.arrival_s - e.arrival_s > kLagWindow_s) {
        break;
      }
      motion = std::max(motion, e.q.angular_distance_rad(newest.q));
      const double d = e.q.angular_distance_rad(s.model);
      if (d < best) {
        best = d;
        best_arrival = e.arrival_s;
      }
    }
    if (motion >= kLagMinMotion_rad && state_ == MirrorState::following) {
      s.lag_s = s.t_s - best_arrival;
    }
  }
  return s;
}

}  // namespace swingspin::rig
