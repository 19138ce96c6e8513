// The readout loop's sink for a station (swingspin/rig/sample_loop.hpp):
// every sample to swingspin/<station>/sample (the one encoder,
// rig::sample_json, as `readout --json` writes it), and the source's
// changes of state as events: "stale", "fresh", "fault" (with the
// message), "fault_cleared".
//
// Threading: the loop's thread; never blocks (Station queues).
#pragma once

#include "swingspin/mqtt/station.hpp"
#include "swingspin/rig/readout.hpp"
#include "swingspin/rig/sample_loop.hpp"
#include "swingspin/rig/source.hpp"

namespace swingspin::mqtt {

class StationSink final : public rig::SampleSink {
 public:
  StationSink(Station& station, const rig::SampleSource& source)
      : station_(station), source_(source) {}
  Status on_sample(const rig::SourceSample& sample, const AnatomicalReadout& readout,
                   const rig::SourceStatus& status) override;
  bool on_iteration(const rig::LoopIteration& iteration) override;

 private:
  Station& station_;
  const rig::SampleSource& source_;
  bool stale_ = false;
  DeviceFault fault_ = DeviceFault::none;
};

}  // namespace swingspin::mqtt
