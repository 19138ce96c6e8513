#include "swingspin/rig/paired_source.hpp"

#include <string>
#include <utility>
#include <vector>

namespace swingspin::rig {
namespace {

class PairedSource final : public SampleSource {
 public:
  PairedSource(std::unique_ptr<SampleSource> humerus, std::unique_ptr<SampleSource> sternum)
      : humerus_(std::move(humerus)),
        sternum_(std::move(sternum)),
        description_(humerus_->description() + "; on the sternum: " + sternum_->description()) {}

  Status poll(std::vector<SourceSample>& out) override {
    sternum_batch_.clear();
    if (Status s = sternum_->poll(sternum_batch_); !s) {
      return Error{s.error().code, "sternum sensor: " + s.error().message};
    }
    if (!sternum_batch_.empty()) {
      newest_sternum_ = sternum_batch_.back();
    }
    humerus_batch_.clear();
    if (Status s = humerus_->poll(humerus_batch_); !s) {
      return s;
    }
    if (!newest_sternum_) {
      return {};
    }
    const bool sternum_stale = newest_sternum_->stale || sternum_->status().stale;
    for (SourceSample& h : humerus_batch_) {
      h.q_world_thorax_imu = newest_sternum_->q_world_imu;
      h.stale = h.stale || sternum_stale;
      out.push_back(std::move(h));
    }
    return {};
  }

  [[nodiscard]] SourceStatus status() const override {
    SourceStatus st = humerus_->status();
    const SourceStatus sternum = sternum_->status();
    st.stale = st.stale || sternum.stale || !newest_sternum_;
    if (st.fault == DeviceFault::none && sternum.fault != DeviceFault::none) {
      st.fault = sternum.fault;
      st.fault_message = "sternum sensor: " + sternum.fault_message;
    }
    if (!sternum.calibration_detail.empty()) {
      st.calibration_detail += (st.calibration_detail.empty() ? "" : "; ") +
                               std::string("sternum ") + sternum.calibration_detail;
    }
    return st;
  }
  [[nodiscard]] const std::string& description() const noexcept override { return description_; }
  [[nodiscard]] SourceKind kind() const noexcept override { return humerus_->kind(); }
  [[nodiscard]] double nominal_rate_hz() const noexcept override {
    return humerus_->nominal_rate_hz();
  }
  [[nodiscard]] bool paced() const noexcept override { return humerus_->paced(); }
  [[nodiscard]] Eigen::Vector3d up_world() const noexcept override { return humerus_->up_world(); }
  [[nodiscard]] bool has_thorax_sensor() const noexcept override { return true; }
  Status save_sensor_profile(const std::string& path) override {
    return humerus_->save_sensor_profile(path);
  }

 private:
  std::unique_ptr<SampleSource> humerus_;
  std::unique_ptr<SampleSource> sternum_;
  std::string description_;
  std::vector<SourceSample> humerus_batch_;
  std::vector<SourceSample> sternum_batch_;
  std::optional<SourceSample> newest_sternum_;
};

}  // namespace

Result<std::unique_ptr<SampleSource>> pair_with_sternum(std::unique_ptr<SampleSource> humerus,
                                                        std::unique_ptr<SampleSource> sternum) {
  if (humerus->has_thorax_sensor()) {
    return Error{ErrorCode::out_of_range, "the humerus source already has a sternum sensor"};
  }
  if (!humerus->up_world().isApprox(sternum->up_world(), 1e-9)) {
    return Error{ErrorCode::out_of_range,
                 "--sternum-port / --sternum-hid: the two sensors report in worlds with "
                 "different verticals (see --world-up)"};
  }
  return std::unique_ptr<SampleSource>(
      std::make_unique<PairedSource>(std::move(humerus), std::move(sternum)));
}

}  // namespace swingspin::rig
