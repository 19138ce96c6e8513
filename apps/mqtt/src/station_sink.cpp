#include "swingspin/mqtt/station_sink.hpp"

#include <string>

namespace swingspin::mqtt {

Status StationSink::on_sample(const rig::SourceSample& sample, const AnatomicalReadout& readout,
                              const rig::SourceStatus& status) {
  station_.publish_sample(
      rig::sample_json(sample, readout, status, source_.kind(), source_.description()), sample.t_s);
  return {};
}

bool StationSink::on_iteration(const rig::LoopIteration& it) {
  if (it.status.stale != stale_) {
    stale_ = it.status.stale;
    station_.publish_event({{"event", stale_ ? "stale" : "fresh"}, {"t_s", it.status.now_s}});
  }
  if (it.status.fault != fault_) {
    const bool cleared = it.status.fault == DeviceFault::none;
    nlohmann::json e = {{"event", cleared ? "fault_cleared" : "fault"}, {"t_s", it.status.now_s}};
    if (!cleared) {
      e["message"] = it.status.fault_message;
    }
    station_.publish_event(std::move(e));
    fault_ = it.status.fault;
  }
  return true;
}

}  // namespace swingspin::mqtt
