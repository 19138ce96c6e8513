// The mirror's loop, for `swingspin mirror` and any other front end: between
// control ticks it polls the student's sample source, runs each sample
// through the readout pipeline (the segment calibration) and hands the
// student's q_thorax_humerus to the Mirror (mirror.hpp); then it ticks.
// Every 1/report_hz of rig time it calls the report callback (display,
// JSON, recording) with the status and both arms' readouts; every
// 1/view_hz, the view callback (the browser view) with the same report.
//
// Ends at the duration (rig time), when the report callback returns false,
// at Ctrl-C (the session's stop signals: the controller stops within a tick,
// as in `drive`), at a latched stop or fault (the reason in the summary),
// or when the source fails or a replay ends.
//
// Threading: the caller's thread. The source's poll and the pipeline run
// between ticks (display-time: a device source only picks up what its
// reader thread published); the tick itself is the Mirror's, real-time
// safe.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "swingspin/core/readout.hpp"
#include "swingspin/core/result.hpp"
#include "swingspin/rig/mirror.hpp"
#include "swingspin/rig/session.hpp"
#include "swingspin/rig/source.hpp"

namespace swingspin::rig {

struct MirrorReport {
  MirrorStatus status;
  /// The newest sample's readout (the student), when there is one.
  const AnatomicalReadout* student = nullptr;
  const SourceSample* sample = nullptr;  ///< the newest sample
  AnatomicalReadout model;               ///< of the model's measured pose
  SourceStatus source;
};

struct MirrorLoopConfig {
  double duration_s = 0.0;  ///< rig time; 0: until stopped
  double report_hz = 10.0;
  /// Polled at each report: true when the person pressed the key (resume
  /// after a long gap). Empty: never.
  std::function<bool()> key_pressed;
  /// Called with every sample and its readout (e.g. to record it); an
  /// error ends the loop with it. Empty: none.
  std::function<Status(const SourceSample&, const AnatomicalReadout&)> on_sample;
  /// Called every 1/view_hz of rig time, between ticks as the report is
  /// (and at the last tick), with a report of its own: for a view that
  /// wants more than the terminal's lines (the browser view). Empty: none.
  std::function<void(const MirrorReport&)> on_view;
  double view_hz = 30.0;
};

struct MirrorSummary {
  std::size_t ticks = 0;
  std::size_t samples = 0;
  double duration_s = 0.0;  ///< rig time
  /// Over the reports while following: the rms and the largest error.
  double rms_error_rad = 0.0;
  double max_error_rad = 0.0;
  std::size_t clamped_reports = 0;
  std::size_t holds = 0;  ///< times the mirror entered a hold
  MirrorState final_state = MirrorState::waiting_for_sample;
  std::string
      end_reason;  ///< "duration", "stopped", "fault", "ctrl-c", "end of the recording", "report"
};

Result<MirrorSummary> run_mirror_loop(RigSession& session, Mirror& mirror, SampleSource& source,
                                      ReadoutPipeline& pipeline, const MirrorLoopConfig& config,
                                      const std::function<bool(const MirrorReport&)>& report);

/// The report as one JSON object: {"event": "mirror", t_s, state,
/// hold_reason, clamped, clamp_distance_deg, error_deg, lag_s, age_s,
/// student: {q_thorax_humerus, isb, swing_spin} (null before a sample),
/// model: {q_thorax_humerus, isb, swing_spin, joints_deg}} with the field
/// names of the readout's sample JSON (docs/JSON.md).
nlohmann::json mirror_json(const MirrorReport& report);

}  // namespace swingspin::rig
