#include "swingspin/rig/sample_loop.hpp"

#include <algorithm>
#include <cmath>

#include "swingspin/drivers/rt_loop.hpp"
#include "swingspin/rig/readout.hpp"

namespace swingspin::rig {

void RateMeter::add(double t_s) {
  if (!first_s_) {
    first_s_ = t_s;
  }
  times_.push_back(t_s);
}

std::optional<double> RateMeter::rate_hz(double now_s) {
  while (!times_.empty() && times_.front() <= now_s - 1.0) {
    times_.pop_front();
  }
  if (!first_s_) {
    return std::nullopt;
  }
  if (now_s - *first_s_ >= 1.0) {
    return static_cast<double>(times_.size());  // per the last second
  }
  if (times_.size() < 2 || times_.back() <= times_.front()) {
    return std::nullopt;  // too early to tell
  }
  return static_cast<double>(times_.size() - 1) / (times_.back() - times_.front());
}

Result<LoopResult> run_sample_loop(SampleSource& source, ReadoutPipeline& pipeline,
                                   const LoopOptions& options, std::span<SampleSink* const> sinks) {
  LoopResult result;
  drivers::SystemClock wall;
  const double wall0 = wall.now_s();
  const double poll_period =
      std::clamp(0.25 / std::max(source.nominal_rate_hz(), 1.0), 0.001, 0.005);
  RateMeter sample_rate;
  double truth_sum_sq = 0.0;
  std::optional<double> first_t;
  const double start_s = source.status().now_s;
  std::vector<SourceSample> batch;

  for (;;) {
    if (options.stop_requested && options.stop_requested()) {
      result.interrupted = true;
      break;
    }
    batch.clear();
    if (Status st = source.poll(batch); !st) {
      return st.error();
    }
    const SourceStatus status = source.status();
    for (const SourceSample& s : batch) {
      if (options.duration_s > 0.0 && s.t_s > start_s + options.duration_s) {
        break;  // past the end: a fast source delivers in chunks
      }
      const AnatomicalReadout r = pipeline.update({s.t_s, s.q_world_imu, s.q_world_thorax_imu});
      ++result.samples;
      sample_rate.add(s.t_s);
      if (!first_t) {
        first_t = s.t_s;
      }
      result.source_s = s.t_s - *first_t;
      if (s.truth_q_thorax_humerus) {
        const double e = r.q_thorax_humerus.angular_distance_rad(*s.truth_q_thorax_humerus);
        ++result.truth_samples;
        truth_sum_sq += e * e;
        result.truth_max_rad = std::max(result.truth_max_rad, e);
      }
      if (s.recorded_angles) {
        const readout_io::RecordedAngles& a = *s.recorded_angles;
        const readout_io::RecordedAngles b = displayed_angles(r);
        const double d = std::max(
            {std::abs(a.plane_rad - b.plane_rad), std::abs(a.elevation_rad - b.elevation_rad),
             std::abs(a.axial_rad - b.axial_rad), std::abs(a.swing_rad - b.swing_rad),
             std::abs(a.spin_rad - b.spin_rad)});
        result.recorded_max_diff_rad = std::max(result.recorded_max_diff_rad.value_or(0.0), d);
      }
      for (SampleSink* sink : sinks) {
        if (Status st = sink->on_sample(s, r, status); !st) {
          return st.error();
        }
      }
    }

    LoopIteration it;
    it.status = status;
    it.wall_s = wall.now_s();
    it.samples = result.samples;
    it.rate_hz = sample_rate.rate_hz(status.now_s);
    const bool out_of_time =
        options.duration_s > 0.0 && status.now_s - start_s >= options.duration_s;
    it.last = status.finished || out_of_time;
    bool go_on = true;
    for (SampleSink* sink : sinks) {
      go_on = sink->on_iteration(it) && go_on;
    }
    if (!go_on) {
      result.interrupted = true;  // a sink's reader went away (a closed pipe)
      break;
    }
    if (it.last) {
      break;
    }
    if (source.paced()) {
      double until = wall.now_s() + poll_period;
      for (const SampleSink* sink : sinks) {
        until = std::min(until, sink->wake_by_wall_s());
      }
      wall.sleep_until(until);
    }
  }
  result.wall_s = wall.now_s() - wall0;
  if (result.truth_samples > 0) {
    result.truth_rms_rad = std::sqrt(truth_sum_sq / static_cast<double>(result.truth_samples));
  }
  return result;
}

Status RecordingSink::on_sample(const SourceSample& s, const AnatomicalReadout& r,
                                const SourceStatus& /*status*/) {
  readout_io::RecordingRow row;
  row.t_s = s.t_s;
  row.q_world_imu = s.q_world_imu;
  row.q_world_thorax_imu = s.q_world_thorax_imu;
  row.raw = s.raw;
  row.angles = displayed_angles(r);
  return writer_.write(row);
}

}  // namespace swingspin::rig
