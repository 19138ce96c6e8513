// Mirror mode (issue 15): the latency from a student's sample to the servo
// command that uses it, at 100 Hz and 1 kHz ticks, and the tracking law's
// own delay.
//
// A sample that arrives between ticks waits for the next tick; that tick
// runs the tracking IK on it, one step of the law, the controller's checks
// and the servo write (Mirror::on_sample + Mirror::tick, here on the
// simulated hobby-servo gimbal). So the latency is the wait (up to one
// period: uniform in [0, period) for a sensor not locked to the loop, median
// half a period) plus the tick's own time, which the benchmarks
// `mirror_sample_to_command/RATE` time (CPU time per sample, the sim's servo
// physics of that tick included). Beside them, the obvious alternative:
// `plan_per_sample/RATE` plans a move (plan_motion) from the command to each
// new sample, as drive would.
//
// The law's own delay: `mirror_law_delay/RATE` runs the tracker alone (no
// servos, an ideal sample every 10 ms) on a circumduction of the arm at
// 90 deg/s and reports, as the counter law_delay_ms, the time shift that best
// lines the commanded pose up with the student's (searched in 0.1 ms steps),
// and the rms error after the first second (law_rms_deg). Its time is that
// of the whole 6 s run.
//
// Checks first: the samples are reachable; the sample-to-command benchmarks
// check the servos got a command every tick and that the mirror follows.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "swingspin/core/isb.hpp"
#include "swingspin/core/kinematics.hpp"
#include "swingspin/core/planner.hpp"
#include "swingspin/core/readout.hpp"
#include "swingspin/core/tracking.hpp"
#include "swingspin/rig/mirror.hpp"
#include "swingspin/rig/session.hpp"
#include "swingspin/rigfile/rigfile.hpp"

#ifndef SWINGSPIN_SOURCE_DIR
#error "SWINGSPIN_SOURCE_DIR must name the source tree (tests/bench/CMakeLists.txt sets it)"
#endif

namespace swingspin::bench {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

const RigDescription& hobby_gimbal() {
  static const RigDescription rig = [] {
    auto r =
        rigfile::load_rig_file(std::string(SWINGSPIN_SOURCE_DIR) + "/rigs/gimbal_yxy_maestro.toml");
    return r ? *r : RigDescription{};
  }();
  return rig;
}

/// The arm's long axis round a cone of half-angle 30 deg about the forward
/// axis at `speed_deg_s` along the circle, no axial rotation (as
/// tests/rig/mirror_test.cpp).
Rotation circumduction(double t_s, double speed_deg_s) {
  const double half = 30.0 * kDeg;
  const double phi = speed_deg_s * kDeg * t_s / std::sin(half);
  const Eigen::Vector3d d(std::cos(half), -std::sin(half) * std::cos(phi),
                          std::sin(half) * std::sin(phi));
  const Rotation swing = Rotation::between(-Eigen::Vector3d::UnitY(), d).value();
  const HumerothoracicAngles a = humerothoracic_angles(swing, 1e-9, std::nullopt);
  return rotation_from_isb(a.plane_rad, a.elevation_rad, 0.0);
}

/// 10 s of samples at the sensor's 100 Hz, repeated as the loop ticks.
std::vector<Rotation> samples_100hz() {
  std::vector<Rotation> s;
  for (int k = 0; k < 1000; ++k) {
    s.push_back(circumduction(1.0 + k * 0.01, 90.0));
  }
  return s;
}

void mirror_sample_to_command(benchmark::State& state) {
  const double rate = static_cast<double>(state.range(0));
  rig::SessionOptions so;
  so.rate_hz = rate;
  auto session = rig::RigSession::open_simulated(hobby_gimbal(), so);
  if (!session) {
    state.SkipWithError(session.error().message.c_str());
    return;
  }
  rig::RigSession& s = **session;
  rig::Mirror mirror(s, rig::MirrorOptions{});
  const std::vector<Rotation> samples = samples_100hz();
  for (std::size_t k = 0; k < 200; ++k) {  // settle onto the circle
    mirror.on_sample(samples[k % samples.size()], s.time_s(), false);
    for (int t = 0; t < static_cast<int>(rate / 100.0); ++t) {
      mirror.tick();
    }
  }
  const std::uint64_t writes0 = s.simulated_rig()->bus().accepted_writes();
  std::size_t k = 0;
  std::uint64_t ticks = 0;
  for (auto _ : state) {
    // A sample arrives; the next tick uses it.
    mirror.on_sample(samples[k % samples.size()], s.time_s(), false);
    mirror.tick();
    ++ticks;
    ++k;
    // At 1 kHz the other nine ticks of the sensor's period run untimed.
    state.PauseTiming();
    for (int t = 1; t < static_cast<int>(rate / 100.0); ++t) {
      mirror.tick();
      ++ticks;
    }
    state.ResumeTiming();
  }
  if (s.simulated_rig()->bus().accepted_writes() - writes0 != ticks ||
      mirror.state() != rig::MirrorState::following) {
    state.SkipWithError("the servos missed a command, or the mirror stopped following");
  }
  state.counters["period_us"] = 1e6 / rate;
  state.counters["wait_median_us"] = 0.5e6 / rate;  // uniform arrival in the period
}
BENCHMARK(mirror_sample_to_command)->Arg(100)->Arg(1000)->Unit(benchmark::kMicrosecond);

void plan_per_sample(benchmark::State& state) {
  const double rate = static_cast<double>(state.range(0));
  const RigDescription& rig = hobby_gimbal();
  const std::vector<Rotation> samples = samples_100hz();
  PlanOptions po;
  po.period_s = 1.0 / rate;
  auto first = solve_ik_within_limits(rig, samples[0], JointAngles{});
  if (!first) {
    state.SkipWithError(first.error().message.c_str());
    return;
  }
  JointAngles from = *first;
  std::size_t k = 1;
  for (auto _ : state) {
    auto plan = plan_motion(rig, from, samples[k % samples.size()], po);
    if (!plan) {
      state.SkipWithError(plan.error().message.c_str());
      return;
    }
    benchmark::DoNotOptimize(plan->ticks());
    from = plan->final_angles_rad();
    ++k;
  }
}
BENCHMARK(plan_per_sample)->Arg(100)->Arg(1000)->Unit(benchmark::kMicrosecond);

void mirror_law_delay(benchmark::State& state) {
  const double rate = static_cast<double>(state.range(0));
  const RigDescription& rig = hobby_gimbal();
  const Mechanism m = mechanism_of(rig);
  const int per_sample = static_cast<int>(rate / 100.0);
  const int n_samples = 600;
  std::vector<double> t_cmd;
  std::vector<Rotation> cmd;
  for (auto _ : state) {
    TrackingOptions to;
    to.period_s = 1.0 / rate;
    OrientationTracker tracker(rig, to);
    tracker.reset(*solve_ik_within_limits(rig, circumduction(0.0, 90.0), JointAngles{}));
    t_cmd.clear();
    cmd.clear();
    for (int k = 0; k < n_samples; ++k) {
      const double t = k * 0.01;
      tracker.set_target(circumduction(t, 90.0), 0.01);
      for (int j = 0; j < per_sample; ++j) {
        const JointAngles& c = tracker.step();
        // Step j's command is written at the tick of t + j / rate.
        t_cmd.push_back(t + j / rate);
        cmd.push_back(forward_kinematics(m, c));
      }
    }
    benchmark::DoNotOptimize(cmd.data());
  }
  auto rms_at = [&](double lag_s) {
    double sum = 0.0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < cmd.size(); ++i) {
      if (t_cmd[i] >= 1.0) {
        const double e = cmd[i].angular_distance_rad(circumduction(t_cmd[i] - lag_s, 90.0));
        sum += e * e;
        ++n;
      }
    }
    return std::sqrt(sum / static_cast<double>(n));
  };
  double best = 0.0;
  double best_rms = 1e9;
  for (int i = -200; i <= 1000; ++i) {
    const double r = rms_at(i * 1e-4);
    if (r < best_rms) {
      best_rms = r;
      best = i * 1e-4;
    }
  }
  state.counters["law_delay_ms"] = best * 1e3;
  state.counters["law_rms_deg"] = rms_at(0.0) / kDeg;
}
BENCHMARK(mirror_law_delay)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace swingspin::bench
