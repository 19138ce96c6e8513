#include "swingspin/rig/replay_source.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

#include "swingspin/drivers/rt_loop.hpp"
#include "swingspin/rig/text.hpp"

namespace swingspin::rig {
namespace {

class ReplaySource final : public SampleSource {
 public:
  /// Precondition: the recording has rows (open_replay_source checks).
  ReplaySource(readout_io::Recording recording, double speed, const std::string& name,
               const Clock* wall)
      : recording_(std::move(recording)),
        speed_(speed),
        t0_s_(recording_.rows.front().t_s),
        now_s_(t0_s_),
        wall_(wall != nullptr ? *wall : system_clock_) {
    const auto& rows = recording_.rows;
    const double span = rows.back().t_s - rows.front().t_s;
    rate_hz_ = rows.size() > 1 && span > 0.0 ? static_cast<double>(rows.size() - 1) / span : 0.0;
    if (recording_.header.mounting) {
      up_ = recording_.header.mounting->q_world_thorax * Eigen::Vector3d::UnitY();
    }
    description_ = "recording " + name +
                   (recording_.header.source.empty() ? "" : " (" + recording_.header.source + ")") +
                   (speed > 0.0 ? format(", speed %g", speed) : ", as fast as it goes");
    wall0_s_ = wall_.now_s();
  }

  Status poll(std::vector<SourceSample>& out) override {
    const auto& rows = recording_.rows;
    double until = std::numeric_limits<double>::infinity();
    std::size_t budget = rows.size();
    if (speed_ > 0.0) {
      until = t0_s_ + speed_ * (wall_.now_s() - wall0_s_);
    } else {
      budget = 50;
    }
    while (next_ < rows.size() && budget > 0 && rows[next_].t_s <= until) {
      const readout_io::RecordingRow& r = rows[next_++];
      --budget;
      SourceSample s;
      s.t_s = r.t_s;
      s.q_world_imu = r.q_world_imu;
      s.q_world_thorax_imu = r.q_world_thorax_imu;
      s.raw = r.raw;
      s.recorded_angles = r.angles;
      newest_t_s_ = r.t_s;
      out.push_back(s);
    }
    now_s_ = speed_ > 0.0 ? std::min(until, rows.back().t_s) : newest_t_s_.value_or(t0_s_);
    return {};
  }

  [[nodiscard]] SourceStatus status() const override {
    SourceStatus st;
    st.now_s = now_s_;
    if (newest_t_s_) {
      st.age_s = std::max(0.0, now_s_ - *newest_t_s_);
    }
    st.finished = next_ == recording_.rows.size();
    st.calibration_detail = "recorded";
    return st;
  }
  [[nodiscard]] const std::string& description() const noexcept override { return description_; }
  [[nodiscard]] SourceKind kind() const noexcept override { return SourceKind::replay; }
  [[nodiscard]] double nominal_rate_hz() const noexcept override { return rate_hz_; }
  [[nodiscard]] bool paced() const noexcept override { return speed_ > 0.0; }
  [[nodiscard]] Eigen::Vector3d up_world() const noexcept override { return up_; }
  [[nodiscard]] bool has_thorax_sensor() const noexcept override {
    return recording_.rows.front().q_world_thorax_imu.has_value();
  }

 private:
  readout_io::Recording recording_;
  double speed_;
  double t0_s_ = 0.0;
  double now_s_ = 0.0;
  double rate_hz_ = 0.0;
  std::size_t next_ = 0;
  std::optional<double> newest_t_s_;
  Eigen::Vector3d up_ = Eigen::Vector3d::UnitY();
  drivers::SystemClock system_clock_;
  const Clock& wall_;
  double wall0_s_ = 0.0;
  std::string description_;
};

}  // namespace

Result<std::unique_ptr<SampleSource>> open_replay_source(readout_io::Recording recording,
                                                         double speed, const std::string& name,
                                                         const Clock* wall) {
  if (!(std::isfinite(speed) && speed >= 0.0)) {
    return Error{ErrorCode::out_of_range, "--speed must be 0 (as fast as it goes) or positive"};
  }
  if (recording.rows.empty()) {
    return Error{ErrorCode::out_of_range, name + ": the recording has no samples"};
  }
  return std::unique_ptr<SampleSource>(
      std::make_unique<ReplaySource>(std::move(recording), speed, name, wall));
}

}  // namespace swingspin::rig
