// Shared pieces of the control tests: the shipped rigs, a ServoBus wrapper
// that records every write the controller makes, an e-stop input that is a
// flag, a driver that runs Controller + SimRig tick by tick, targets and
// plans from ISB angles, and matrix references for reading orientations
// (tests/support: independent of core's quaternion code, only Eigen
// matrices and the definitions).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "support/kinematics_reference.hpp"
#include "support/rotation_reference.hpp"
#include "swingspin/core/controller.hpp"
#include "swingspin/core/kinematics.hpp"
#include "swingspin/core/planner.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/core/rotation.hpp"
#include "swingspin/core/seams.hpp"
#include "swingspin/rigfile/rigfile.hpp"
#include "swingspin/sim/sim_rig.hpp"

namespace swingspin::control_test {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kDeg = kPi / 180.0;

inline std::string source_path(const std::string& relative) {
  return std::string(SWINGSPIN_SOURCE_DIR) + "/" + relative;
}

inline const char* const kGimbalRig = "rigs/gimbal_yxy.toml";
inline const char* const kZxyRig = "rigs/flexion_abduction_zxy.toml";

/// A shipped rig file, loaded; fails the calling test when it does not load.
inline RigDescription load_rig(const std::string& relative) {
  auto rig = rigfile::load_rig_file(source_path(relative));
  if (!rig) {
    ADD_FAILURE() << relative << ": " << rig.error().message;
    return RigDescription{};
  }
  return *rig;
}

/// Forwards to a real bus and records every write the controller attempts
/// (whether the bus accepts it or not). The record has a fixed capacity,
/// reserved up front, so recording never allocates on the tick path.
class RecordingBus final : public ServoBus {
 public:
  explicit RecordingBus(ServoBus& inner, std::size_t capacity = 20000) : inner_(inner) {
    writes_.reserve(capacity);
  }
  bool activate(const Units& hold_units) noexcept override {
    ++activations_;
    return inner_.activate(hold_units);
  }
  void deactivate() noexcept override { inner_.deactivate(); }
  bool write_targets(const Units& units) noexcept override {
    ++attempts_;
    if (writes_.size() < writes_.capacity()) {
      writes_.push_back(units);
    }
    return inner_.write_targets(units);
  }
  [[nodiscard]] std::optional<Units> read_positions() noexcept override {
    return inner_.read_positions();
  }
  [[nodiscard]] bool has_position_feedback() const noexcept override {
    return inner_.has_position_feedback();
  }
  [[nodiscard]] DeviceState state() const noexcept override { return inner_.state(); }
  [[nodiscard]] DeviceFault fault() const noexcept override { return inner_.fault(); }
  Status reconnect() override { return inner_.reconnect(); }
  Status clear_fault() override { return inner_.clear_fault(); }
  [[nodiscard]] DeviceStatus status() const override { return inner_.status(); }

  [[nodiscard]] std::uint64_t attempts() const noexcept { return attempts_; }
  [[nodiscard]] std::uint64_t activations() const noexcept { return activations_; }
  [[nodiscard]] const std::vector<Units>& writes() const noexcept { return writes_; }

 private:
  ServoBus& inner_;
  std::vector<Units> writes_;
  std::uint64_t attempts_ = 0;
  std::uint64_t activations_ = 0;
};

/// An e-stop button: asserted while `pressed`.
class FlagInput final : public DigitalInput {
 public:
  [[nodiscard]] bool asserted() noexcept override { return pressed; }
  bool pressed = false;
};

/// Servo units -> joint angles by the mapping's definition (written out
/// here rather than through ServoMapping::to_angle_rad).
inline JointAngles angles_of_units(const RigDescription& rig, const ServoBus::Units& units) {
  JointAngles a{};
  for (std::size_t i = 0; i < 3; ++i) {
    const ServoMapping& s = rig.joints[i].servo;
    a[i] = (units[i] - s.zero_units) / (s.direction * s.units_per_rad);
  }
  return a;
}

inline double max_abs_diff(const JointAngles& a, const JointAngles& b) {
  double m = 0.0;
  for (std::size_t i = 0; i < 3; ++i) {
    m = std::max(m, std::abs(a[i] - b[i]));
  }
  return m;
}

// --- matrix references (tests/support) --------------------------------------

using ref::angle_between;
using ref::fk_matrix;
using ref::signed_angle_about;

/// A rotation matrix about any non-zero axis.
inline Eigen::Matrix3d rot(const Eigen::Vector3d& axis, double angle_rad) {
  return ref::rodrigues(axis.normalized(), angle_rad);
}

/// ISB humerothoracic angles as a matrix: Ry(plane) Rx(-elevation) Ry(axial).
inline Eigen::Matrix3d isb_matrix(double plane_deg, double elevation_deg, double axial_deg) {
  return ref::rot_y(plane_deg * kDeg) * ref::rot_x(-elevation_deg * kDeg) *
         ref::rot_y(axial_deg * kDeg);
}

/// The rotation angle of a rotation matrix, radians in [0, pi].
inline double rotation_angle(const Eigen::Matrix3d& r) {
  return ref::angle_of(r);
}

/// The spin of rotation `r` relative to the unit vector `a`: r = spin *
/// swing, with swing the smallest rotation taking a to r a (Rodrigues about
/// a x ra), and spin about r a; the signed spin angle in (-pi, pi].
inline double spin_relative_to(const Eigen::Matrix3d& r, const Eigen::Vector3d& a) {
  const Eigen::Vector3d b = r * a;
  const Eigen::Vector3d c = a.cross(b);
  Eigen::Matrix3d swing = Eigen::Matrix3d::Identity();
  if (c.norm() > 1e-12) {
    swing = rot(c, angle_between(a, b));
  }
  return signed_angle_about(r * swing.transpose(), b);
}

/// A target from ISB angles (degrees); fails the calling test on a refusal.
inline Rotation isb_target(double plane_deg, double elevation_deg, double axial_deg) {
  auto r = Rotation::from_matrix(isb_matrix(plane_deg, elevation_deg, axial_deg));
  EXPECT_TRUE(r.has_value());
  return r ? *r : Rotation::identity();
}

/// A plan from `from` to `target` at `period_s`; fails the calling test (and
/// gives nullopt) when the planner refuses.
inline std::optional<Plan> make_plan(const RigDescription& rig, const JointAngles& from,
                                     const Rotation& target, double period_s,
                                     PlanMode mode = PlanMode::swing_then_spin) {
  PlanOptions po;
  po.period_s = period_s;
  po.mode = mode;
  auto plan = plan_motion(rig, from, target, po);
  if (!plan) {
    ADD_FAILURE() << "plan_motion: " << plan.error().message;
    return std::nullopt;
  }
  return std::move(plan).value();
}

// --- a tick-by-tick driver of Controller + SimRig ---------------------------

/// Runs Controller ticks on a simulated rig the way RtLoop over the sim's
/// clock does (tick, then time moves on one period), and samples the sim's
/// own joint angles after every period.
class SimDriver {
 public:
  SimDriver(const RigDescription& rig, double period_s, const sim::SimConfig& config = {})
      : rig_(rig), period_s_(period_s) {
    auto sim = sim::SimRig::create(rig_, config);
    if (!sim) {
      ADD_FAILURE() << "SimRig::create: " << sim.error().message;
      return;
    }
    sim_ = std::move(sim).value();
    recorder_ = std::make_unique<RecordingBus>(sim_->bus(), 200000);
    controller_ = std::make_unique<Controller>(rig_, *recorder_, &estop_);
    if (Status st = controller_->start(sim_->model().joint_angles_rad()); !st) {
      ADD_FAILURE() << "Controller::start: " << st.error().message;
    }
    last_angles_ = sim_->model().joint_angles_rad();
  }

  [[nodiscard]] bool ok() const noexcept { return controller_ != nullptr; }

  /// One period: a tick, then the sim moves on; returns the tick's report.
  TickReport tick() {
    const TickReport r = controller_->tick();
    // The per-tick command change, checked against the joint speed limits.
    if (have_command_) {
      for (std::size_t i = 0; i < 3; ++i) {
        peak_command_speed_[i] = std::max(
            peak_command_speed_[i], std::abs(r.command_rad[i] - last_command_[i]) / period_s_);
      }
    }
    last_command_ = r.command_rad;
    have_command_ = true;
    sim_->advance(period_s_);
    const JointAngles now = sim_->model().joint_angles_rad();
    for (std::size_t i = 0; i < 3; ++i) {
      peak_measured_speed_[i] =
          std::max(peak_measured_speed_[i], std::abs(now[i] - last_angles_[i]) / period_s_);
    }
    last_angles_ = now;
    return r;
  }

  /// Plans from the command to `target` and runs the plan to its end, then
  /// `settle_ticks` more. The plan (or the planner's error) is returned.
  Result<Plan> move_to(const Rotation& target, PlanMode mode, std::size_t settle_ticks = 50) {
    PlanOptions po;
    po.mode = mode;
    po.period_s = period_s_;
    auto plan = plan_motion(rig_, controller_->command_rad(), target, po);
    if (!plan) {
      return plan;
    }
    if (!controller_->load_plan(&*plan)) {
      return Error{ErrorCode::out_of_range, "load_plan refused"};
    }
    while (!controller_->plan_done() && controller_->state() == ControllerState::moving) {
      tick();
    }
    for (std::size_t k = 0; k < settle_ticks; ++k) {
      tick();
    }
    return plan;
  }

  void hold(double seconds) {
    const auto n = static_cast<std::size_t>(std::llround(seconds / period_s_));
    for (std::size_t k = 0; k < n; ++k) {
      tick();
    }
  }

  [[nodiscard]] const RigDescription& rig() const noexcept { return rig_; }
  [[nodiscard]] sim::SimRig& sim() noexcept { return *sim_; }
  [[nodiscard]] const sim::ShoulderModel& model() const noexcept { return sim_->model(); }
  [[nodiscard]] Controller& controller() noexcept { return *controller_; }
  [[nodiscard]] RecordingBus& recorder() noexcept { return *recorder_; }
  [[nodiscard]] FlagInput& estop() noexcept { return estop_; }
  [[nodiscard]] double period_s() const noexcept { return period_s_; }
  [[nodiscard]] Eigen::Matrix3d measured_matrix() const {
    return sim_->model().q_thorax_humerus().matrix();
  }
  [[nodiscard]] const JointAngles& peak_measured_speed() const noexcept {
    return peak_measured_speed_;
  }
  [[nodiscard]] const JointAngles& peak_command_speed() const noexcept {
    return peak_command_speed_;
  }

 private:
  RigDescription rig_;
  double period_s_;
  std::unique_ptr<sim::SimRig> sim_;
  std::unique_ptr<RecordingBus> recorder_;
  FlagInput estop_;
  std::unique_ptr<Controller> controller_;
  JointAngles last_angles_{};
  JointAngles last_command_{};
  bool have_command_ = false;
  JointAngles peak_measured_speed_{};
  JointAngles peak_command_speed_{};
};

}  // namespace swingspin::control_test
