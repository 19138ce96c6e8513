// The sample loop: the engine of `swingspin readout` and `replay` (and of
// any program that watches a sensor): it polls a SampleSource, runs every
// sample through a ReadoutPipeline, and hands each sample with its readout
// to the sinks (a terminal view, JSON lines, a recording, the browser view,
// a network stream), until the duration of source time has passed, the
// source ends (a replay), a stop is asked for, or a sink gives up (the
// reader of its output went away).
//
// One iteration: poll the source; every new sample (oldest first, none past
// the duration) goes through the pipeline and to every sink's on_sample();
// then every sink's on_iteration() with the source's status. A paced source
// (a device, or the simulated rig at its pace) is then left alone for a
// quarter of its sample period (1..5 ms), or until the earliest wake-up a
// sink asks for (a terminal view's next frame); an unpaced one is polled
// again at once.
//
// Threading: single-threaded (the source's driver reads in its own thread).
// Not real-time: the sinks allocate and write files and terminals.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include "swingspin/core/readout.hpp"
#include "swingspin/core/result.hpp"
#include "swingspin/readout_io/recording.hpp"
#include "swingspin/rig/source.hpp"

namespace swingspin::rig {

/// Events (samples, frames) per second over the last second of a clock:
/// it falls to 0 when they stop coming.
class RateMeter {
 public:
  void add(double t_s);
  /// The rate at `now_s`: the events of the last second once a second has
  /// passed since the first, else from the span of those seen (none before
  /// two).
  [[nodiscard]] std::optional<double> rate_hz(double now_s);

 private:
  std::optional<double> first_s_;
  std::deque<double> times_;  ///< of the last second, oldest first
};

/// What every sink sees once an iteration, after the samples.
struct LoopIteration {
  SourceStatus status;
  /// The wall clock now (CLOCK_MONOTONIC seconds).
  double wall_s = 0.0;
  std::uint64_t samples = 0;  ///< so far
  /// Samples per second of source time over the last second.
  std::optional<double> rate_hz;
  /// The loop ends after this iteration: the source finished (a replay's
  /// last row) or the duration is reached.
  bool last = false;
};

class SampleSink {
 public:
  SampleSink() = default;
  SampleSink(const SampleSink&) = delete;
  SampleSink& operator=(const SampleSink&) = delete;
  SampleSink(SampleSink&&) = delete;
  SampleSink& operator=(SampleSink&&) = delete;
  virtual ~SampleSink() = default;

  /// Every sample with its readout, oldest first, with the status polled
  /// with it. An error ends the loop (run_sample_loop returns it).
  virtual Status on_sample(const SourceSample& sample, const AnatomicalReadout& readout,
                           const SourceStatus& status) = 0;
  /// After the iteration's samples. False ends the loop as interrupted
  /// (the reader of the sink's output went away: a closed pipe).
  virtual bool on_iteration(const LoopIteration& /*iteration*/) { return true; }
  /// The wall-clock time (as LoopIteration::wall_s) by which a paced loop
  /// should call on_iteration() again; infinity for no wish.
  [[nodiscard]] virtual double wake_by_wall_s() const {
    return std::numeric_limits<double>::infinity();
  }
};

struct LoopOptions {
  double duration_s = 0.0;  ///< of source time; 0: until the source ends or a stop
  /// Asked once an iteration; true ends the loop as interrupted (Ctrl-C:
  /// the command line's signal flag). Empty: never.
  std::function<bool()> stop_requested;
};

struct LoopResult {
  std::uint64_t samples = 0;
  double source_s = 0.0;  ///< from the first to the last sample
  double wall_s = 0.0;
  /// Readout against the simulated rig's ground truth (q_thorax_humerus
  /// angular distance), over the samples that carry one.
  std::uint64_t truth_samples = 0;
  double truth_rms_rad = 0.0;
  double truth_max_rad = 0.0;
  /// Replay: the largest difference between a recomputed and a recorded
  /// angle (rad), over the rows that carry angles.
  std::optional<double> recorded_max_diff_rad;
  bool interrupted = false;  ///< a stop was asked for, or a sink gave up
};

/// Runs the loop. Errors: the source's (poll), a sink's (on_sample).
Result<LoopResult> run_sample_loop(SampleSource& source, ReadoutPipeline& pipeline,
                                   const LoopOptions& options, std::span<SampleSink* const> sinks);

/// A sink that writes every sample to a recording (readout_io/recording.hpp)
/// with its angles as displayed; a write error ends the loop (io, naming
/// the file). The writer must outlive the sink.
class RecordingSink final : public SampleSink {
 public:
  explicit RecordingSink(readout_io::RecordingWriter& writer) : writer_(writer) {}
  Status on_sample(const SourceSample& sample, const AnatomicalReadout& readout,
                   const SourceStatus& status) override;

 private:
  readout_io::RecordingWriter& writer_;
};

}  // namespace swingspin::rig
