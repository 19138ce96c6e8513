#include "swingspin/rig/playback.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <Eigen/Geometry>

#include "swingspin/core/angles.hpp"
#include "swingspin/core/kinematics.hpp"
#include "swingspin/core/tracking.hpp"
#include "swingspin/readout_io/recording_export.hpp"
#include "swingspin/rig/readout.hpp"
#include "swingspin/rig/text.hpp"

namespace swingspin::rig {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxRetimes = 16;
/// Slowed spans closer than this (recorded time) are reported as one.
constexpr double kMergeGap_s = 0.1;
/// Rows further apart than this in a joint get points between them.
constexpr double kMaxJointStepRad = 0.5 * 3.14159265358979323846 / 180.0;

/// The squared rate at every row and each row's time on the playback's
/// clock.
struct Law {
  std::vector<double> x;
  std::vector<double> t;
};

struct Path {
  std::vector<double> s;         ///< recorded time from the first row
  std::vector<JointAngles> p;    ///< joints at each row
  std::vector<JointAngles> d;    ///< dq/ds on each segment
  std::vector<double> base_cap;  ///< the cap on x at each row (speed, turn, pace)
  std::vector<double> accel;     ///< the bound on |d2s/dt2| on each segment
};

Path make_path(const RigDescription& rig, const std::vector<double>& s, std::vector<JointAngles> p,
               const PlaybackOptions& o) {
  Path path;
  const std::size_t n = s.size();
  path.s = s;
  path.p = std::move(p);
  path.d.resize(n - 1);
  path.accel.assign(n - 1, kInf);
  const double f = o.limit_fraction;
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const double h = s[k + 1] - s[k];
    for (std::size_t i = 0; i < 3; ++i) {
      path.d[k][i] = (path.p[k + 1][i] - path.p[k][i]) / h;
      const double di = std::abs(path.d[k][i]);
      if (di > 1e-12) {
        path.accel[k] = std::min(path.accel[k], 0.5 * f * rig.joints[i].max_accel_rad_s2 / di);
      }
    }
  }
  path.base_cap.assign(n, o.speed * o.speed);
  for (std::size_t k = 0; k < n; ++k) {
    double& cap = path.base_cap[k];
    for (const std::size_t seg : {k == 0 ? 0 : k - 1, std::min(k, n - 2)}) {
      for (std::size_t i = 0; i < 3; ++i) {
        const double di = std::abs(path.d[seg][i]);
        if (di > 1e-12) {
          const double v = f * rig.joints[i].max_speed_rad_s / di;
          cap = std::min(cap, v * v);
        }
      }
    }
    if (k == 0 || k + 1 == n) {
      continue;
    }
    const double span = 0.5 * (s[k + 1] - s[k - 1]);
    for (std::size_t i = 0; i < 3; ++i) {
      const double turn = std::abs(path.d[k][i] - path.d[k - 1][i]);
      if (turn > 1e-12) {
        // turn * max(x / span, sqrt(x) / period) <= half the budget.
        const double a = 0.5 * f * rig.joints[i].max_accel_rad_s2;
        const double by_period = a * o.period_s / turn;
        cap = std::min({cap, a * span / turn, by_period * by_period});
      }
    }
  }
  return path;
}

/// Forward and backward passes from rest to rest, under `cap`.
Law time_path(const Path& path, const std::vector<double>& cap) {
  const std::size_t n = path.s.size();
  Law law;
  law.x.assign(n, 0.0);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const double h = path.s[k + 1] - path.s[k];
    law.x[k + 1] = std::min(cap[k + 1], law.x[k] + 2.0 * h * path.accel[k]);
  }
  law.x[n - 1] = 0.0;
  for (std::size_t k = n - 1; k-- > 0;) {
    const double h = path.s[k + 1] - path.s[k];
    law.x[k] = std::min(law.x[k], law.x[k + 1] + 2.0 * h * path.accel[k]);
  }
  law.t.assign(n, 0.0);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const double h = path.s[k + 1] - path.s[k];
    const double v = std::sqrt(law.x[k]) + std::sqrt(law.x[k + 1]);
    // v > 0: a row's cap is never 0 (the pace, the speed and turn bounds
    // are positive), and each pass reaches a positive rate a segment away.
    law.t[k + 1] = law.t[k] + 2.0 * h / v;
  }
  return law;
}

/// The samples along the law, one per period, and the recorded time of
/// each.
void sample(const Path& path, const Law& law, double dt, std::vector<PlanSample>& out,
            std::vector<double>& sigma) {
  const std::size_t n = path.s.size();
  const double duration = law.t.back();
  const auto ticks = static_cast<std::size_t>(std::ceil(duration / dt));
  out.clear();
  sigma.clear();
  out.reserve(ticks + 1);
  sigma.reserve(ticks + 1);
  std::size_t seg = 0;
  for (std::size_t m = 0; m <= ticks; ++m) {
    const double t = std::min(static_cast<double>(m) * dt, duration);
    while (seg + 2 < n && law.t[seg + 1] <= t) {
      ++seg;
    }
    const double h = path.s[seg + 1] - path.s[seg];
    const double tau = t - law.t[seg];
    const double u = (law.x[seg + 1] - law.x[seg]) / (2.0 * h);
    const double along = std::clamp(std::sqrt(law.x[seg]) * tau + 0.5 * u * tau * tau, 0.0, h);
    const double fr = m == ticks ? 1.0 : along / h;
    PlanSample ps;
    ps.t_s = static_cast<double>(m) * dt;
    ps.phase = PlanPhase::joint;
    for (std::size_t i = 0; i < 3; ++i) {
      ps.angles_rad[i] = path.p[seg][i] + fr * (path.p[seg + 1][i] - path.p[seg][i]);
    }
    if (m == ticks) {
      seg = n - 2;
      ps.angles_rad = path.p.back();
    }
    out.push_back(ps);
    sigma.push_back(path.s[seg] + fr * h);
  }
}

/// The largest ratio of a joint's speed or acceleration to its full limit
/// at sample m (at rest before the first and after the last).
double excess_ratio(const RigDescription& rig, const std::vector<PlanSample>& s, std::size_t m,
                    double dt) {
  const std::size_t n = s.size();
  const JointAngles& a = s[m].angles_rad;
  const JointAngles& prev = s[m == 0 ? 0 : m - 1].angles_rad;
  const JointAngles& next = s[m + 1 < n ? m + 1 : n - 1].angles_rad;
  double worst = 0.0;
  for (std::size_t i = 0; i < 3; ++i) {
    const double v = std::abs(a[i] - prev[i]) / dt;
    const double acc = std::abs(next[i] - 2.0 * a[i] + prev[i]) / (dt * dt);
    worst =
        std::max({worst, v / rig.joints[i].max_speed_rad_s, acc / rig.joints[i].max_accel_rad_s2});
  }
  return worst;
}

/// How far joint angle 2 puts the moved third axis from the first:
/// |w1 x R(w2, t2) w3| (0 at a singular pose).
double singular_measure(const Mechanism& m, double theta2_rad) {
  const Eigen::Vector3d moved = Eigen::AngleAxisd(theta2_rad, m.axes_thorax[1]) * m.axes_thorax[2];
  return m.axes_thorax[0].cross(moved).norm();
}

/// Offline, the rows near a singular pose (the moved third axis within
/// kNearSingularSin of the first) need not be the damped step's
/// compromise (track_ik is causal: it cannot know where the arm will leave
/// the singular pose, and lags behind in orientation until the closed form
/// takes over, then turns the aligned joints at once). Each run of damped
/// rows is solved exactly instead: forwards from the row before it (each
/// row's solution nearest the one before), backwards from the row after it,
/// switching from the one to the other at the row nearest the singular
/// pose, where the aligned joints' turn changes the arm's orientation
/// least (a reconfiguration, which the timing slows down for). A run at
/// the start switches at its first row nearest the singular pose (the
/// approach move then does the turn); a run at the end keeps the forward
/// solutions. A run whose rows the closed form cannot solve within the
/// limits keeps track_ik's.
void refine_singular_runs(const RigDescription& rig, const Mechanism& mech,
                          const std::vector<PlaybackPose>& poses, const JointAngles& start_rad,
                          std::vector<JointAngles>& p, std::vector<bool>& damped) {
  const std::size_t n = poses.size();
  // Rows near the singular pose that the closed form solved (a first row
  // far from where the model stands) belong to the runs too.
  for (std::size_t k = 0; k < n; ++k) {
    if (singular_measure(mech, p[k][1]) < kNearSingularSin) {
      damped[k] = true;
    }
  }
  std::size_t a = 0;
  while (a < n) {
    if (!damped[a]) {
      ++a;
      continue;
    }
    std::size_t b = a;
    while (b + 1 < n && damped[b + 1]) {
      ++b;
    }
    std::vector<JointAngles> fwd(b - a + 1);
    std::vector<JointAngles> bwd(b - a + 1);
    bool ok = true;
    JointAngles ref = a == 0 ? start_rad : p[a - 1];
    for (std::size_t k = a; k <= b && ok; ++k) {
      auto j = solve_ik_within_limits(rig, poses[k].q_thorax_humerus, ref);
      ok = j.has_value();
      if (ok) {
        fwd[k - a] = *j;
        ref = *j;
      }
    }
    std::size_t sw = b + 1;  // the first row of the backward solutions
    if (ok && b + 1 < n) {
      ref = p[b + 1];
      for (std::size_t k = b + 1; k-- > a && ok;) {
        auto j = solve_ik_within_limits(rig, poses[k].q_thorax_humerus, ref);
        ok = j.has_value();
        if (ok) {
          bwd[k - a] = *j;
          ref = *j;
        }
      }
      double best = kInf;
      for (std::size_t k = a; k <= b; ++k) {
        const double m = singular_measure(mech, fwd[k - a][1]);
        if (m < best - 1e-12) {
          best = m;
          sw = k;
        }
      }
    }
    if (ok) {
      for (std::size_t k = a; k <= b; ++k) {
        p[k] = k < sw ? fwd[k - a] : bwd[k - a];
        damped[k] = false;
      }
    }
    a = b + 1;
  }
}

Status check_options(const PlaybackOptions& o) {
  if (!(o.speed > 0.0 && o.speed <= 100.0)) {
    return Error{ErrorCode::out_of_range,
                 format("--speed %g: give a factor of the recorded pace in (0, 100]", o.speed)};
  }
  if (!(o.period_s >= kMinPeriod_s && o.period_s <= kMaxPeriod_s)) {
    return Error{ErrorCode::out_of_range, format("the period %g s is out of range", o.period_s)};
  }
  if (!(o.limit_fraction > 0.0 && o.limit_fraction <= 1.0) ||
      !(o.report_below > 0.0 && o.report_below <= 1.0) || !(o.max_duration_s > 0.0)) {
    return Error{ErrorCode::out_of_range, "bad playback options"};
  }
  return {};
}

}  // namespace

Result<PlaybackPlan> plan_playback(const RigDescription& rig, const JointAngles& start_rad,
                                   const std::vector<PlaybackPose>& poses,
                                   const PlaybackOptions& options, const std::string& name) {
  if (Status s = check_options(options); !s) {
    return s.error();
  }
  if (poses.size() < 2) {
    return Error{ErrorCode::out_of_range, name + ": a playback needs at least two rows (it has " +
                                              std::to_string(poses.size()) + ")"};
  }
  for (std::size_t k = 1; k < poses.size(); ++k) {
    if (!(poses[k].t_s > poses[k - 1].t_s)) {
      return Error{ErrorCode::out_of_range,
                   format("%s:%zu: t_s %.6f s is not after the row before's (%.6f s): the "
                          "recording cannot be played at its pace",
                          name.c_str(), poses[k].line, poses[k].t_s, poses[k - 1].t_s)};
    }
  }
  // 1. The joints, continuous from where the model stands.
  const Mechanism mech = mechanism_of(rig);
  const std::size_t n = poses.size();
  std::vector<JointAngles> p(n);
  std::vector<double> s(n);
  std::vector<ClampedSpan> clamped;
  std::vector<bool> damped(n, false);
  std::size_t damped_rows = 0;
  double max_damped = 0.0;
  JointAngles prev = start_rad;
  bool in_clamp = false;
  for (std::size_t k = 0; k < n; ++k) {
    const TrackIk ik = track_ik(rig, mech, poses[k].q_thorax_humerus, prev);
    p[k] = ik.angles_rad;
    prev = ik.angles_rad;
    s[k] = poses[k].t_s - poses.front().t_s;
    if (!ik.reachable) {
      if (!in_clamp) {
        clamped.push_back(ClampedSpan{s[k], s[k], 0.0, poses[k].line});
        in_clamp = true;
      }
      clamped.back().to_s = s[k];
      clamped.back().max_distance_rad = std::max(clamped.back().max_distance_rad, ik.distance_rad);
    } else {
      in_clamp = false;
      if (ik.damped) {
        damped[k] = true;
        ++damped_rows;
        max_damped = std::max(max_damped, ik.distance_rad);
      }
    }
  }
  refine_singular_runs(rig, mech, poses, start_rad, p, damped);
  damped_rows = 0;
  max_damped = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double d = forward_kinematics(mech, p[k]).angular_distance_rad(poses[k].q_thorax_humerus);
    if (damped[k] && d > kReachTolerance) {
      ++damped_rows;
      max_damped = std::max(max_damped, d);
    }
  }
  PlanOptions po;
  po.period_s = options.period_s;
  po.limit_fraction = options.limit_fraction;
  auto approach = plan_joint_move(rig, start_rad, p.front(), po);
  if (!approach) {
    return Error{approach.error().code,
                 name + ": the move to the first row: " + approach.error().message};
  }
  // 2. The pace, 3. the samples, retimed where a sample breaks a limit.
  // Rows far apart in joint space (a reconfiguration near a singular
  // pose turns the aligned joints far for a small turn of the arm) get
  // points between them, so that the pace can rise and fall again within
  // them: the timing has one rate per point.
  std::vector<double> dense_s;
  std::vector<JointAngles> dense_p;
  dense_s.reserve(n);
  dense_p.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    if (k > 0) {
      double move = 0.0;
      for (std::size_t i = 0; i < 3; ++i) {
        move = std::max(move, std::abs(p[k][i] - p[k - 1][i]));
      }
      // Two rows alone get a point between them all the same: the pace
      // rises from rest and falls to rest again within them.
      const auto pieces = std::max<std::size_t>(
          n == 2 ? 2 : 1, static_cast<std::size_t>(std::ceil(move / kMaxJointStepRad)));
      for (std::size_t q = 1; q < pieces; ++q) {
        const double fr = static_cast<double>(q) / static_cast<double>(pieces);
        JointAngles a{};
        for (std::size_t i = 0; i < 3; ++i) {
          a[i] = p[k - 1][i] + fr * (p[k][i] - p[k - 1][i]);
        }
        dense_s.push_back(s[k - 1] + fr * (s[k] - s[k - 1]));
        dense_p.push_back(a);
      }
    }
    dense_s.push_back(s[k]);
    dense_p.push_back(p[k]);
  }
  const Path path = make_path(rig, dense_s, std::move(dense_p), options);
  std::vector<double> cap = path.base_cap;
  std::vector<PlanSample> samples;
  std::vector<double> sigma;
  Law law;
  const double dt = options.period_s;
  for (int attempt = 0; attempt < kMaxRetimes; ++attempt) {
    law = time_path(path, cap);
    if (!(law.t.back() <= options.max_duration_s)) {
      return Error{ErrorCode::out_of_range,
                   format("%s: the playback would take %.1f s within the joints' limits, more "
                          "than %.0f s",
                          name.c_str(), law.t.back(), options.max_duration_s)};
    }
    sample(path, law, dt, samples, sigma);
    bool over = false;
    for (std::size_t m = 0; m < samples.size(); ++m) {
      const double r = excess_ratio(rig, samples, m, dt);
      if (r <= 1.0) {
        continue;
      }
      over = true;
      const double lo = sigma[m == 0 ? 0 : m - 1];
      const double hi = sigma[std::min(m + 1, sigma.size() - 1)];
      auto first = std::lower_bound(path.s.begin(), path.s.end(), lo);
      if (first != path.s.begin()) {
        --first;
      }
      auto last = std::upper_bound(path.s.begin(), path.s.end(), hi);
      if (last != path.s.end()) {
        ++last;
      }
      const double scale = options.limit_fraction / r;
      for (auto it = first; it != last; ++it) {
        const auto v = static_cast<std::size_t>(it - path.s.begin());
        cap[v] = std::min(cap[v], law.x[v] * scale * scale);
      }
    }
    if (!over) {
      break;
    }
  }
  auto plan = plan_from_samples(rig, std::move(samples), dt, PlanMode::joint);
  if (!plan) {
    return Error{plan.error().code,
                 name + ": the playback cannot keep the joints' limits: " + plan.error().message};
  }
  // The slowed spans, from the rate at each point between the first and
  // the last (both at rest by design); spans closer than kMergeGap_s are
  // reported as one.
  std::vector<SlowedSpan> slowed;
  const std::size_t nd = path.s.size();
  for (std::size_t k = 1; k + 1 < nd; ++k) {
    const double pace = std::sqrt(law.x[k]);
    if (!(pace < options.report_below * options.speed)) {
      continue;
    }
    if (slowed.empty() || path.s[k] - slowed.back().to_s > kMergeGap_s) {
      slowed.push_back(SlowedSpan{path.s[k], path.s[k], pace, k == 1, false});
    }
    slowed.back().to_s = path.s[k];
    slowed.back().pace = std::min(slowed.back().pace, pace);
    slowed.back().to_rest = k + 2 == nd;
  }
  PlaybackPlan out{std::move(approach).value(),
                   std::move(plan).value(),
                   std::move(slowed),
                   std::move(clamped),
                   s.back(),
                   damped_rows,
                   max_damped,
                   std::move(p)};
  return out;
}

std::vector<PlaybackPose> recording_poses(const readout_io::Recording& recording,
                                          const RigDescription& rig) {
  const bool thorax =
      !recording.rows.empty() && recording.rows.front().q_world_thorax_imu.has_value();
  ReadoutSetup setup = replay_setup(recording.header, thorax, &rig);
  const std::vector<AnatomicalReadout> readouts =
      readout_io::replay_readouts(recording, setup.pipeline);
  std::vector<PlaybackPose> poses;
  poses.reserve(readouts.size());
  for (std::size_t k = 0; k < readouts.size(); ++k) {
    poses.push_back(
        PlaybackPose{recording.rows[k].t_s, readouts[k].q_thorax_humerus, recording.rows[k].line});
  }
  return poses;
}

std::string slowed_text(const SlowedSpan& span) {
  std::string t =
      format("slowed to %.2fx between %.2f s and %.2f s", span.pace, span.from_s, span.to_s);
  if (span.from_rest) {
    t += " (the start from rest)";
  }
  if (span.to_rest) {
    t += " (the stop at rest)";
  }
  return t;
}

std::string clamped_text(const ClampedSpan& span) {
  return format(
      "out of reach between %.2f s and %.2f s: clamped to the nearest reachable pose, at most "
      "%.1f deg from the recorded one",
      span.from_s, span.to_s, rad_to_deg(span.max_distance_rad));
}

}  // namespace swingspin::rig
