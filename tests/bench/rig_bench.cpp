// The shoulder model (issue 3): inverse kinematics, one control tick, a
// full plan, and the whole simulated rig running Codman's paradox. The
// closed-form IK is timed next to the obvious alternative, a numerical IK
// (damped least squares on the orientation error, Jacobian from Eigen)
// written here; the tick, the plans and the simulated run have no
// alternative in the same sense and are timed against the goals.
// docs/PERFORMANCE.md says what each benchmark computes and holds the
// measured table.
//
// As in core_bench.cpp, every benchmark first checks its inputs: every IK
// side reaches every target (to 1e-9 rad, on an independent Eigen forward
// kinematics), and the solution within the limits nearest the start is the
// one the target was made from; every plan reaches its target, starts
// where it should and keeps every joint within its limits of angle, speed
// and acceleration at every sample (finite differences computed here); a
// tick writes the plan's own samples, converted to servo units here, and
// nothing is refused; Codman's sequence ends with the arm hanging turned
// 90 deg about its long axis, measured on the simulated rig. A failed check
// skips the benchmark with an error.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <ctime>
#include <memory>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "bench_harness.hpp"
#include "bench_inputs.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/core/controller.hpp"
#include "swingspin/core/kinematics.hpp"
#include "swingspin/core/planner.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/core/rotation.hpp"
#include "swingspin/rigfile/rigfile.hpp"
#include "swingspin/sequence/sequence.hpp"
#include "swingspin/sim/sim_rig.hpp"

#ifndef SWINGSPIN_SOURCE_DIR
#error "SWINGSPIN_SOURCE_DIR must name the source tree (tests/bench/CMakeLists.txt sets it)"
#endif

namespace swingspin::bench {
namespace {

// ---------------------------------------------------------------------------
// The rigs, loaded once from the source tree.

const Result<RigDescription>& gimbal_rig() {
  static const Result<RigDescription> rig =
      rigfile::load_rig_file(SWINGSPIN_SOURCE_DIR "/rigs/gimbal_yxy.toml");
  return rig;
}

const Result<RigDescription>& zxy_rig() {
  static const Result<RigDescription> rig =
      rigfile::load_rig_file(SWINGSPIN_SOURCE_DIR "/rigs/flexion_abduction_zxy.toml");
  return rig;
}

/// Forward kinematics written with Eigen only (not swingspin's): the
/// product of exponentials R(w1, t1) R(w2, t2) R(w3, t3) q_zero, each
/// factor an Eigen::AngleAxisd about the rig's joint axis.
Eigen::Quaterniond fk_reference(const RigDescription& rig, const JointAngles& a) {
  Eigen::Quaterniond q = rig.q_thorax_humerus_zero.eigen();
  for (std::size_t i = 3; i-- > 0;) {
    q = Eigen::Quaterniond(Eigen::AngleAxisd(a[i], rig.joints[i].axis_thorax.normalized())) * q;
  }
  return q.normalized();
}

Rotation to_rotation(const Eigen::Quaterniond& q) {
  return Rotation::from_wxyz(q.w(), q.x(), q.y(), q.z()).value();
}

/// |R2 w3 x w1|: the sine of the angle between the first axis and the moved
/// third axis; zero at a singular pose.
double singularity_sine(const RigDescription& rig, double theta2_rad) {
  const Eigen::Vector3d w1 = rig.joints[0].axis_thorax.normalized();
  const Eigen::Vector3d w2 = rig.joints[1].axis_thorax.normalized();
  const Eigen::Vector3d w3 = rig.joints[2].axis_thorax.normalized();
  return (Eigen::AngleAxisd(theta2_rad, w2) * w3).cross(w1).norm();
}

/// Joint angles uniform within the limits, `margin_rad` inside each.
JointAngles random_angles(const RigDescription& rig, std::mt19937_64& rng, double margin_rad) {
  JointAngles a{};
  for (std::size_t i = 0; i < 3; ++i) {
    std::uniform_real_distribution<double> u(rig.joints[i].min_rad + margin_rad,
                                             rig.joints[i].max_rad - margin_rad);
    a[i] = u(rng);
  }
  return a;
}

/// `a` moved by up to +-step_rad per joint, kept within the limits.
JointAngles perturbed(const RigDescription& rig, const JointAngles& a, std::mt19937_64& rng,
                      double step_rad) {
  std::uniform_real_distribution<double> u(-step_rad, step_rad);
  JointAngles p{};
  for (std::size_t i = 0; i < 3; ++i) {
    p[i] = std::clamp(a[i] + u(rng), rig.joints[i].min_rad, rig.joints[i].max_rad);
  }
  return p;
}

double max_joint_difference(const JointAngles& a, const JointAngles& b) {
  double m = 0.0;
  for (std::size_t i = 0; i < 3; ++i) {
    m = std::max(m, std::abs(a[i] - b[i]));
  }
  return m;
}

/// The same angles up to whole turns.
bool same_angles_mod_2pi(const JointAngles& a, const JointAngles& b, double tol_rad) {
  for (std::size_t i = 0; i < 3; ++i) {
    if (std::abs(wrap_angle_rad(a[i] - b[i])) > tol_rad) {
      return false;
    }
  }
  return true;
}

// ---------------------------------------------------------------------------
// 5. Inverse kinematics: the closed form (Paden-Kahan) and the nearest
//    solution within the limits, next to a numerical IK.

/// Start of the numerical IK "near": one planner waypoint away
/// (planner.cpp splits joint moves above 0.01 rad), as when IK tracks a
/// path; "far": up to 0.2 rad (11 deg) per joint away.
constexpr double kNearStartRad = 0.01;
constexpr double kFarStartRad = 0.2;
/// Targets at least this far (sine of the angle between the first and the
/// moved third axis) from a singular pose, where the Jacobian is singular
/// and the closed form returns a family.
constexpr double kMinSingularitySine = 0.1;  // about 5.7 deg

struct IkCase {
  Rotation target;
  Eigen::Quaterniond q;  // the same orientation
  JointAngles truth{};   // the angles it was made from
  JointAngles near{};    // truth moved by up to kNearStartRad per joint
  JointAngles far{};     // truth moved by up to kFarStartRad per joint
};

std::vector<IkCase> make_ik_cases(const RigDescription& rig, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<IkCase> out;
  out.reserve(kInputCount);
  while (out.size() < kInputCount) {
    const JointAngles truth = random_angles(rig, rng, 0.0);
    if (singularity_sine(rig, truth[1]) < kMinSingularitySine) {
      continue;
    }
    const Eigen::Quaterniond q = fk_reference(rig, truth);
    out.push_back({to_rotation(q), q, truth, perturbed(rig, truth, rng, kNearStartRad),
                   perturbed(rig, truth, rng, kFarStartRad)});
  }
  return out;
}

/// The obvious numerical IK: damped least squares (Levenberg-Marquardt
/// step with a fixed damping) on the orientation error.
///   e = log(q_target q(t)^-1), a rotation vector in thorax coordinates;
///   J = [w1, R1 w2, R1 R2 w3], the spatial Jacobian (the joint axes as
///       they stand), so that dq q^-1 = J dt to first order;
///   dt = J^T (J J^T + lambda^2 I)^-1 e,
/// from the start pose until |e| <= 1e-10 rad (at most 100 steps).
struct NumericalIk {
  JointAngles angles{};
  int iterations = 0;
  double error_rad = 0.0;
};

constexpr double kDlsDamping = 1e-3;
constexpr double kDlsToleranceRad = 1e-10;
constexpr int kDlsMaxIterations = 100;

struct EigenMechanism {
  std::array<Eigen::Vector3d, 3> w;
  Eigen::Quaterniond q_zero;
};

EigenMechanism eigen_mechanism(const RigDescription& rig) {
  return {{rig.joints[0].axis_thorax.normalized(), rig.joints[1].axis_thorax.normalized(),
           rig.joints[2].axis_thorax.normalized()},
          rig.q_thorax_humerus_zero.eigen()};
}

NumericalIk numerical_ik(const EigenMechanism& m, const Eigen::Quaterniond& q_target,
                         const JointAngles& start) {
  NumericalIk r{start, 0, 0.0};
  Eigen::Vector3d t(start[0], start[1], start[2]);
  for (;;) {
    const Eigen::Quaterniond r1(Eigen::AngleAxisd(t(0), m.w[0]));
    const Eigen::Quaterniond r12 = r1 * Eigen::Quaterniond(Eigen::AngleAxisd(t(1), m.w[1]));
    const Eigen::Quaterniond q =
        r12 * Eigen::Quaterniond(Eigen::AngleAxisd(t(2), m.w[2])) * m.q_zero;
    const Eigen::AngleAxisd err(q_target * q.conjugate());
    r.error_rad = err.angle();
    if (r.error_rad <= kDlsToleranceRad || r.iterations == kDlsMaxIterations) {
      break;
    }
    Eigen::Matrix3d j;
    j.col(0) = m.w[0];
    j.col(1) = r1 * m.w[1];
    j.col(2) = r12 * m.w[2];
    const Eigen::Vector3d e = err.angle() * err.axis();
    const Eigen::Matrix3d jjt =
        j * j.transpose() + kDlsDamping * kDlsDamping * Eigen::Matrix3d::Identity();
    t += j.transpose() * jjt.llt().solve(e);
    ++r.iterations;
  }
  r.angles = {t(0), t(1), t(2)};
  return r;
}

struct IkSet {
  const RigDescription* rig = nullptr;
  Mechanism mechanism;
  EigenMechanism eigen;
  std::vector<IkCase> cases;
  bool agree = false;
  double mean_iterations_near = 0.0;
  double mean_iterations_far = 0.0;
  /// Fraction of the cases where the numerical IK ends on the generating
  /// angles (the solution nearest the start), not on another solution.
  double same_solution_near = 0.0;
  double same_solution_far = 0.0;
};

/// Every side reaches every target within 1e-9 rad on fk_reference: the
/// closed form's solutions all reproduce it (one of them the generating
/// angles); solve_ik_within_limits gives the generating angles (within
/// 1e-8 rad: the solution within the limits nearest the start); both
/// numerical starts converge (1e-10 rad), on the generating angles or on
/// another solution (counted: from far, a start across a singular pose can
/// end on the other branch, which a numerical IK does not know about).
IkSet make_ik_set(const Result<RigDescription>& rig, std::uint64_t seed) {
  IkSet set;
  if (!rig) {
    return set;
  }
  set.rig = &*rig;
  set.mechanism = mechanism_of(*rig);
  set.eigen = eigen_mechanism(*rig);
  set.cases = make_ik_cases(*rig, seed);
  const auto reaches = [&](const JointAngles& a, const IkCase& c) {
    return angle_between_rad(fk_reference(*rig, a), c.q) <= 1e-9;
  };
  long total_near = 0;
  long total_far = 0;
  long same_near = 0;
  long same_far = 0;
  for (const IkCase& c : set.cases) {
    const IkSolutions ik = inverse_kinematics(set.mechanism, c.target);
    if (ik.singular || ik.count == 0) {
      return set;
    }
    bool has_truth = false;
    for (std::size_t k = 0; k < ik.count; ++k) {
      if (!reaches(ik.solutions[k], c)) {
        return set;
      }
      has_truth = has_truth || same_angles_mod_2pi(ik.solutions[k], c.truth, 1e-8);
    }
    const auto within = solve_ik_within_limits(*rig, c.target, c.far);
    const NumericalIk near = numerical_ik(set.eigen, c.q, c.near);
    const NumericalIk far = numerical_ik(set.eigen, c.q, c.far);
    if (!has_truth || !within || !reaches(*within, c) || !within_limits(*rig, *within) ||
        max_joint_difference(*within, c.truth) > 1e-8 || near.error_rad > kDlsToleranceRad ||
        far.error_rad > kDlsToleranceRad || !reaches(near.angles, c) || !reaches(far.angles, c)) {
      return set;
    }
    total_near += near.iterations;
    total_far += far.iterations;
    same_near += max_joint_difference(near.angles, c.truth) <= 1e-8 ? 1 : 0;
    same_far += max_joint_difference(far.angles, c.truth) <= 1e-8 ? 1 : 0;
  }
  set.mean_iterations_near = static_cast<double>(total_near) / static_cast<double>(kInputCount);
  set.mean_iterations_far = static_cast<double>(total_far) / static_cast<double>(kInputCount);
  set.same_solution_near = static_cast<double>(same_near) / static_cast<double>(kInputCount);
  set.same_solution_far = static_cast<double>(same_far) / static_cast<double>(kInputCount);
  set.agree = true;
  return set;
}

const IkSet& gimbal_ik() {
  static const IkSet set = make_ik_set(gimbal_rig(), kSeed + 10);
  return set;
}

const IkSet& zxy_ik() {
  static const IkSet set = make_ik_set(zxy_rig(), kSeed + 11);
  return set;
}

template <const IkSet& (*Set)()>
void bm_ik_closed_form(benchmark::State& state) {
  const IkSet& s = Set();
  time_over_cases(state, s.cases, s.agree,
                  [&](const IkCase& c) { return inverse_kinematics(s.mechanism, c.target); });
}

template <const IkSet& (*Set)()>
void bm_ik_within_limits(benchmark::State& state) {
  const IkSet& s = Set();
  time_over_cases(state, s.cases, s.agree,
                  [&](const IkCase& c) { return solve_ik_within_limits(*s.rig, c.target, c.far); });
}

template <const IkSet& (*Set)()>
void bm_ik_numerical_near(benchmark::State& state) {
  const IkSet& s = Set();
  time_over_cases(state, s.cases, s.agree,
                  [&](const IkCase& c) { return numerical_ik(s.eigen, c.q, c.near); });
  state.counters["dls_steps"] = s.mean_iterations_near;
  state.counters["same_solution"] = s.same_solution_near;
}

template <const IkSet& (*Set)()>
void bm_ik_numerical_far(benchmark::State& state) {
  const IkSet& s = Set();
  time_over_cases(state, s.cases, s.agree,
                  [&](const IkCase& c) { return numerical_ik(s.eigen, c.q, c.far); });
  state.counters["dls_steps"] = s.mean_iterations_far;
  state.counters["same_solution"] = s.same_solution_far;
}

BENCHMARK(bm_ik_closed_form<gimbal_ik>)
    ->Name("ik_gimbal_yxy/swingspin_inverse_kinematics")
    ->Apply(apply_bench_options);
BENCHMARK(bm_ik_within_limits<gimbal_ik>)
    ->Name("ik_gimbal_yxy/swingspin_solve_ik_within_limits")
    ->Apply(apply_bench_options);
BENCHMARK(bm_ik_numerical_near<gimbal_ik>)
    ->Name("ik_gimbal_yxy/numerical_dls_near")
    ->Apply(apply_bench_options);
BENCHMARK(bm_ik_numerical_far<gimbal_ik>)
    ->Name("ik_gimbal_yxy/numerical_dls_far")
    ->Apply(apply_bench_options);
BENCHMARK(bm_ik_closed_form<zxy_ik>)
    ->Name("ik_flexion_abduction_zxy/swingspin_inverse_kinematics")
    ->Apply(apply_bench_options);
BENCHMARK(bm_ik_within_limits<zxy_ik>)
    ->Name("ik_flexion_abduction_zxy/swingspin_solve_ik_within_limits")
    ->Apply(apply_bench_options);
BENCHMARK(bm_ik_numerical_near<zxy_ik>)
    ->Name("ik_flexion_abduction_zxy/numerical_dls_near")
    ->Apply(apply_bench_options);
BENCHMARK(bm_ik_numerical_far<zxy_ik>)
    ->Name("ik_flexion_abduction_zxy/numerical_dls_far")
    ->Apply(apply_bench_options);

// ---------------------------------------------------------------------------
// Plans: the checks shared by the tick, plan and simulated-run benchmarks.

/// Every sample within the joint limits, the speeds (backward differences)
/// and accelerations (central differences) within the rig's limits, the
/// samples one period apart, the first at `start`, the last reaching
/// `target` within kReachTolerance on fk_reference.
bool plan_is_sound(const RigDescription& rig, const Plan& plan, const JointAngles& start,
                   const Eigen::Quaterniond& target, double period_s) {
  const std::vector<PlanSample>& s = plan.samples();
  if (s.empty() || max_joint_difference(s.front().angles_rad, start) > 1e-9 ||
      angle_between_rad(fk_reference(rig, s.back().angles_rad), target) > kReachTolerance) {
    return false;
  }
  for (std::size_t k = 0; k < s.size(); ++k) {
    if (!within_limits(rig, s[k].angles_rad) ||
        std::abs(s[k].t_s - static_cast<double>(k) * period_s) > 1e-9) {
      return false;
    }
    const JointAngles& prev = s[k == 0 ? 0 : k - 1].angles_rad;
    const JointAngles& next = s[std::min(k + 1, s.size() - 1)].angles_rad;
    for (std::size_t i = 0; i < 3; ++i) {
      const double speed = std::abs(s[k].angles_rad[i] - prev[i]) / period_s;
      const double accel =
          std::abs(next[i] - 2.0 * s[k].angles_rad[i] + prev[i]) / (period_s * period_s);
      if (speed > rig.joints[i].max_speed_rad_s * (1.0 + 1e-6) ||
          accel > rig.joints[i].max_accel_rad_s2 * (1.0 + 1e-6)) {
        return false;
      }
    }
  }
  return true;
}

PlanOptions plan_options(PlanMode mode, double period_s) {
  PlanOptions o;
  o.mode = mode;
  o.period_s = period_s;
  return o;
}

/// Servo units of a joint angle, from the rig's mapping written out here:
/// zero + direction * units_per_rad * angle.
ServoBus::Units units_reference(const RigDescription& rig, const JointAngles& a) {
  ServoBus::Units u{};
  for (std::size_t i = 0; i < 3; ++i) {
    const ServoMapping& m = rig.joints[i].servo;
    u[i] = m.zero_units + static_cast<double>(m.direction) * m.units_per_rad * a[i];
  }
  return u;
}

/// The servos within their deadband of the command (the move has ended).
bool settled(sim::SimRig& sim, const Controller& controller) {
  const JointAngles actual = sim.model().joint_angles_rad();
  for (std::size_t i = 0; i < 3; ++i) {
    const double deadband_rad =
        sim.bus().config().servos[i].deadband_units / sim.rig().joints[i].servo.units_per_rad;
    if (std::abs(actual[i] - controller.command_rad()[i]) > deadband_rad + 1e-9) {
      return false;
    }
  }
  return true;
}

// ---------------------------------------------------------------------------
// 6. One tick of the control loop on the simulated rig, 100 Hz.
//
// Two plans on the gimbal, A from kTickStart to kTickEnd and B back, run
// one after the other (each starts where the other ends), one sample per
// tick. Each iteration moves the simulated time on by one period; when a
// plan has ended, the other is loaded before the timed part.

constexpr double kTickPeriodS = 0.01;
/// Arm 20 deg forward (plane of elevation 90, elevation 20, axial 0) to arm
/// out to the side at shoulder height, turned 30 deg internally.
constexpr JointAngles kTickStart{deg_to_rad(90.0), deg_to_rad(-20.0), 0.0};
constexpr JointAngles kTickEnd{0.0, deg_to_rad(-90.0), deg_to_rad(30.0)};

struct TickPlans {
  std::optional<Plan> a;
  std::optional<Plan> b;
  bool ok = false;
};

/// Plans A and B; sound, and B ends where A starts (so they alternate), and
/// a check run on a fresh simulated rig: every tick writes the plan's own
/// sample converted to servo units, the bus refuses nothing, and the rig
/// settles at A's target.
const TickPlans& tick_plans() {
  static const TickPlans plans = [] {
    TickPlans p;
    const Result<RigDescription>& rig = gimbal_rig();
    if (!rig) {
      return p;
    }
    const Eigen::Quaterniond q_end = fk_reference(*rig, kTickEnd);
    const Eigen::Quaterniond q_start = fk_reference(*rig, kTickStart);
    auto a = plan_motion(*rig, kTickStart, to_rotation(q_end),
                         plan_options(PlanMode::swing_then_spin, kTickPeriodS));
    if (!a || !plan_is_sound(*rig, *a, kTickStart, q_end, kTickPeriodS)) {
      return p;
    }
    auto b = plan_motion(*rig, a->final_angles_rad(), to_rotation(q_start),
                         plan_options(PlanMode::swing_then_spin, kTickPeriodS));
    if (!b || !plan_is_sound(*rig, *b, a->final_angles_rad(), q_start, kTickPeriodS) ||
        max_joint_difference(b->final_angles_rad(), kTickStart) > 1e-6) {
      return p;
    }
    sim::SimConfig config;
    config.initial_angles_rad = kTickStart;
    auto sim = sim::SimRig::create(*rig, config);
    if (!sim) {
      return p;
    }
    Controller controller(*rig, (*sim)->bus());
    if (!controller.start(kTickStart) || !controller.load_plan(&*a)) {
      return p;
    }
    for (std::size_t k = 1; k < a->ticks(); ++k) {
      (*sim)->advance(kTickPeriodS);
      const TickReport r = controller.tick();
      const ServoBus::Units expected = units_reference(*rig, a->at_tick(k).angles_rad);
      for (std::size_t i = 0; i < 3; ++i) {
        if (!r.wrote || std::abs(r.command_units[i] - expected[i]) > 1e-9) {
          return p;
        }
      }
    }
    for (int k = 0; k < 100 && !settled(**sim, controller); ++k) {
      (*sim)->advance(kTickPeriodS);
      (void)controller.tick();
    }
    if (!controller.plan_done() || controller.state() != ControllerState::idle ||
        (*sim)->bus().rejected_writes() != 0 || !settled(**sim, controller) ||
        angle_between_rad((*sim)->model().q_thorax_humerus().eigen(), q_end) > deg_to_rad(2.0)) {
      return p;
    }
    p.a = std::move(a).value();
    p.b = std::move(b).value();
    p.ok = true;
    return p;
  }();
  return plans;
}

/// A simulated rig at kTickStart with the controller running plan A.
struct TickRig {
  std::unique_ptr<sim::SimRig> sim;
  std::unique_ptr<Controller> controller;
  const Plan* next = nullptr;

  /// Loads the other plan when the current one has ended. Not timed.
  void reload() noexcept {
    if (controller->plan_done()) {
      const TickPlans& p = tick_plans();
      (void)controller->load_plan(next);
      next = next == &*p.a ? &*p.b : &*p.a;
    }
  }
};

std::optional<TickRig> make_tick_rig(benchmark::State& state) {
  const TickPlans& p = tick_plans();
  if (!p.ok) {
    state.SkipWithError("the tick plans failed their check");
    return std::nullopt;
  }
  sim::SimConfig config;
  config.initial_angles_rad = kTickStart;
  auto sim = sim::SimRig::create(*gimbal_rig(), config);
  if (!sim) {
    state.SkipWithError("cannot make the simulated rig");
    return std::nullopt;
  }
  TickRig t{std::move(sim).value(), nullptr, &*p.a};
  t.controller = std::make_unique<Controller>(*gimbal_rig(), t.sim->bus());
  if (!t.controller->start(kTickStart)) {
    state.SkipWithError("the controller did not start");
    return std::nullopt;
  }
  t.reload();
  if (t.controller->state() != ControllerState::moving) {
    state.SkipWithError("the controller refused plan A");
    return std::nullopt;
  }
  return t;
}

using TimerClock = std::chrono::steady_clock;

double seconds_between(TimerClock::time_point a, TimerClock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

/// Controller::tick() alone: the servo physics of the period is brought up
/// to date before the timer starts (SimRig::advance syncs the bus), so the
/// tick's write finds nothing left to integrate. Manual time: a clock read
/// on either side of the tick.
void bm_tick_alone(benchmark::State& state) {
  std::optional<TickRig> t = make_tick_rig(state);
  if (!t) {
    return;
  }
  for ([[maybe_unused]] auto _ : state) {
    t->sim->advance(kTickPeriodS);
    t->reload();
    const auto t0 = TimerClock::now();
    auto r = counted([&]() noexcept { return t->controller->tick(); });
    const auto t1 = TimerClock::now();
    benchmark::DoNotOptimize(r);
    state.SetIterationTime(seconds_between(t0, t1));
  }
  if (t->controller->state() != ControllerState::moving &&
      t->controller->state() != ControllerState::idle) {
    state.SkipWithError("the controller left its plan (fault or stop)");
  }
  const TickPlans& p = tick_plans();
  state.counters["plan_ticks"] = 0.5 * static_cast<double>(p.a->ticks() + p.b->ticks());
}

/// SimRig::advance (one period of servo physics: 20 substeps of 0.5 ms)
/// and then Controller::tick(), timed together the same way.
void bm_tick_with_physics(benchmark::State& state) {
  std::optional<TickRig> t = make_tick_rig(state);
  if (!t) {
    return;
  }
  for ([[maybe_unused]] auto _ : state) {
    t->reload();
    const auto t0 = TimerClock::now();
    auto r = counted([&]() noexcept {
      t->sim->advance(kTickPeriodS);
      return t->controller->tick();
    });
    const auto t1 = TimerClock::now();
    benchmark::DoNotOptimize(r);
    state.SetIterationTime(seconds_between(t0, t1));
  }
  if (t->controller->state() != ControllerState::moving &&
      t->controller->state() != ControllerState::idle) {
    state.SkipWithError("the controller left its plan (fault or stop)");
  }
  const TickPlans& p = tick_plans();
  state.counters["plan_ticks"] = 0.5 * static_cast<double>(p.a->ticks() + p.b->ticks());
}

/// The floor of the two above: the clock reads and the call with no work.
void bm_tick_timer_floor(benchmark::State& state) {
  int x = 0;
  for ([[maybe_unused]] auto _ : state) {
    const auto t0 = TimerClock::now();
    auto r = counted([&]() noexcept { return x; });
    const auto t1 = TimerClock::now();
    benchmark::DoNotOptimize(r);
    state.SetIterationTime(seconds_between(t0, t1));
  }
}

BENCHMARK(bm_tick_alone)->Name("tick/controller_tick")->UseManualTime()->Apply(apply_bench_options);
BENCHMARK(bm_tick_with_physics)
    ->Name("tick/controller_tick_with_physics")
    ->UseManualTime()
    ->Apply(apply_bench_options);
BENCHMARK(bm_tick_timer_floor)
    ->Name("tick/timer_floor")
    ->UseManualTime()
    ->Apply(apply_bench_options);

// ---------------------------------------------------------------------------
// 7. A full plan on the gimbal at 100 Hz: Codman's first move, and random
//    reachable targets from random starts, in each mode.

constexpr double kPlanPeriodS = 0.01;
constexpr std::size_t kPlanCases = 64;

struct PlanCase {
  JointAngles start{};
  Rotation target;
  Eigen::Quaterniond q;  // the same orientation
};

struct PlanSet {
  std::vector<PlanCase> cases;
  bool ok = false;
  double mean_duration_s = 0.0;
  double mean_samples = 0.0;
  double drawn = 0.0;  ///< random cases: pairs drawn to find them (0: not random)
};

/// Plans every case in `mode` and checks each (plan_is_sound).
PlanSet check_plans(std::vector<PlanCase> cases, PlanMode mode) {
  PlanSet set;
  set.cases = std::move(cases);
  const Result<RigDescription>& rig = gimbal_rig();
  if (!rig || set.cases.empty()) {
    return set;
  }
  double duration = 0.0;
  double samples = 0.0;
  for (const PlanCase& c : set.cases) {
    auto plan = plan_motion(*rig, c.start, c.target, plan_options(mode, kPlanPeriodS));
    if (!plan || !plan_is_sound(*rig, *plan, c.start, c.q, kPlanPeriodS)) {
      return set;
    }
    duration += plan->duration_s();
    samples += static_cast<double>(plan->ticks());
  }
  const auto n = static_cast<double>(set.cases.size());
  set.mean_duration_s = duration / n;
  set.mean_samples = samples / n;
  set.ok = true;
  return set;
}

/// From the arm hanging (the zero pose, singular: the plan first turns the
/// plane of elevation and the axial rotation together), 90 deg of forward
/// flexion: the swing about thorax +Z that carries the arm (-Y) to forward
/// (+X), as sequences/codman.seq writes it.
std::vector<PlanCase> codman_first_move() {
  const Eigen::Quaterniond q(Eigen::AngleAxisd(std::numbers::pi / 2.0, Eigen::Vector3d::UnitZ()));
  return {PlanCase{{0.0, 0.0, 0.0}, to_rotation(q), q}};
}

struct RandomPlanCases {
  std::vector<PlanCase> cases;
  std::size_t drawn = 0;  ///< pairs drawn to find them
};

/// Random starts and targets, both uniform within the limits (10 deg in),
/// kept when all three modes can plan the move (a path in orientation
/// space may leave the limits or meet a singular pose it cannot turn
/// through; the planner refuses those, and the comparison needs the same
/// cases in every mode).
RandomPlanCases random_plan_cases() {
  RandomPlanCases out;
  const Result<RigDescription>& rig = gimbal_rig();
  if (!rig) {
    return out;
  }
  std::mt19937_64 rng(kSeed + 12);
  while (out.cases.size() < kPlanCases) {
    ++out.drawn;
    const JointAngles start = random_angles(*rig, rng, deg_to_rad(10.0));
    const JointAngles goal = random_angles(*rig, rng, deg_to_rad(10.0));
    const Eigen::Quaterniond q = fk_reference(*rig, goal);
    const PlanCase c{start, to_rotation(q), q};
    bool all = true;
    for (const PlanMode mode : {PlanMode::swing_then_spin, PlanMode::direct, PlanMode::joint}) {
      all = all && plan_motion(*rig, c.start, c.target, plan_options(mode, kPlanPeriodS));
    }
    if (all) {
      out.cases.push_back(c);
    }
  }
  return out;
}

const RandomPlanCases& random_cases() {
  static const RandomPlanCases cases = random_plan_cases();
  return cases;
}

template <PlanMode Mode>
const PlanSet& codman_plans() {
  static const PlanSet set = check_plans(codman_first_move(), Mode);
  return set;
}

template <PlanMode Mode>
const PlanSet& random_plans() {
  static const PlanSet set = [] {
    PlanSet s = check_plans(random_cases().cases, Mode);
    s.drawn = static_cast<double>(random_cases().drawn);
    return s;
  }();
  return set;
}

template <PlanMode Mode, const PlanSet& (*Set)()>
void bm_plan(benchmark::State& state) {
  const PlanSet& set = Set();
  if (!set.ok) {
    state.SkipWithError("a plan failed its check (or the planner refused a case)");
    return;
  }
  const RigDescription& rig = *gimbal_rig();
  const PlanOptions options = plan_options(Mode, kPlanPeriodS);
  std::size_t i = 0;
  for ([[maybe_unused]] auto _ : state) {
    const PlanCase& c = set.cases[i];
    auto plan = counted([&] { return plan_motion(rig, c.start, c.target, options); });
    benchmark::DoNotOptimize(plan);
    i = i + 1 == set.cases.size() ? 0 : i + 1;
  }
  state.counters["plan_s"] = set.mean_duration_s;
  state.counters["samples"] = set.mean_samples;
  if (set.drawn > 0.0) {
    state.counters["pairs_drawn"] = set.drawn;
  }
}

BENCHMARK(bm_plan<PlanMode::swing_then_spin, codman_plans<PlanMode::swing_then_spin>>)
    ->Name("plan_codman_flexion/swing_then_spin")
    ->Unit(benchmark::kMicrosecond)
    ->Apply(apply_bench_options_cycle<1>);
BENCHMARK(bm_plan<PlanMode::direct, codman_plans<PlanMode::direct>>)
    ->Name("plan_codman_flexion/direct")
    ->Unit(benchmark::kMicrosecond)
    ->Apply(apply_bench_options_cycle<1>);
BENCHMARK(bm_plan<PlanMode::joint, codman_plans<PlanMode::joint>>)
    ->Name("plan_codman_flexion/joint")
    ->Unit(benchmark::kMicrosecond)
    ->Apply(apply_bench_options_cycle<1>);
BENCHMARK(bm_plan<PlanMode::swing_then_spin, random_plans<PlanMode::swing_then_spin>>)
    ->Name("plan_random/swing_then_spin")
    ->Unit(benchmark::kMicrosecond)
    ->Apply(apply_bench_options_cycle<kPlanCases>);
BENCHMARK(bm_plan<PlanMode::direct, random_plans<PlanMode::direct>>)
    ->Name("plan_random/direct")
    ->Unit(benchmark::kMicrosecond)
    ->Apply(apply_bench_options_cycle<kPlanCases>);
BENCHMARK(bm_plan<PlanMode::joint, random_plans<PlanMode::joint>>)
    ->Name("plan_random/joint")
    ->Unit(benchmark::kMicrosecond)
    ->Apply(apply_bench_options_cycle<kPlanCases>);

// ---------------------------------------------------------------------------
// 7b. Two searches at the edge of the limits, which the kinematics unit
//     tests check for what they find (no time budget there): nearest_
//     reachable just outside the plane-of-elevation limit with the arm
//     almost straight up (found on the limit, under 0.01 deg away), and
//     plan_motion refusing a direct path that leaves the limits near the
//     hanging arm. No alternative computes the same answer; they are timed
//     against milliseconds, the order a caller at setup can afford. Each
//     checks its result first and is skipped with an error otherwise.

constexpr double kDegToRad = std::numbers::pi / 180.0;

void bm_nearest_just_outside_overhead(benchmark::State& state) {
  const RigDescription& rig = *gimbal_rig();
  const Rotation target =
      to_rotation(fk_reference(rig, {-61.0 * kDegToRad, -179.9 * kDegToRad, -5.0 * kDegToRad}));
  const JointAngles seed{40.0 * kDegToRad, -90.0 * kDegToRad, 20.0 * kDegToRad};
  const NearestReachable first = nearest_reachable(rig, target, seed);
  bool in_limits = true;
  for (std::size_t i = 0; i < 3; ++i) {
    in_limits = in_limits && first.angles_rad[i] >= rig.joints[i].min_rad &&
                first.angles_rad[i] <= rig.joints[i].max_rad;
  }
  if (!in_limits || !(first.distance_rad <= 0.01 * kDegToRad)) {
    state.SkipWithError("nearest_reachable did not find the limit pose under 0.01 deg away");
    return;
  }
  for ([[maybe_unused]] auto _ : state) {
    auto near = counted([&] { return nearest_reachable(rig, target, seed); });
    benchmark::DoNotOptimize(near);
  }
  state.counters["distance_deg"] = first.distance_rad / kDegToRad;
}

void bm_plan_refusal_near_hanging_arm(benchmark::State& state) {
  const RigDescription& rig = *gimbal_rig();
  const JointAngles start{89.3 * kDegToRad, -137.4 * kDegToRad, 1.5 * kDegToRad};
  const Rotation target =
      to_rotation(fk_reference(rig, {23.9 * kDegToRad, 0.38 * kDegToRad, -91.6 * kDegToRad}));
  const PlanOptions options = plan_options(PlanMode::direct, kPlanPeriodS);
  const auto first = plan_motion(rig, start, target, options);
  if (first || first.error().message.find("leaves the rig's limits") == std::string::npos) {
    state.SkipWithError("plan_motion did not refuse the path for leaving the limits");
    return;
  }
  for ([[maybe_unused]] auto _ : state) {
    auto plan = counted([&] { return plan_motion(rig, start, target, options); });
    benchmark::DoNotOptimize(plan);
  }
}

BENCHMARK(bm_nearest_just_outside_overhead)
    ->Name("nearest_reachable/just_outside_overhead")
    ->Unit(benchmark::kMicrosecond)
    ->Apply(apply_bench_options_cycle<1>);
BENCHMARK(bm_plan_refusal_near_hanging_arm)
    ->Name("plan_refusal/direct_near_hanging_arm")
    ->Unit(benchmark::kMicrosecond)
    ->Apply(apply_bench_options_cycle<1>);

// ---------------------------------------------------------------------------
// 8. The simulated rig running sequences/codman.seq: per move plan_motion
//    and the ticks of the plan, then ticks until the servos settle (at most
//    1 s); per wait, its ticks. Each tick is SimRig::advance by one period
//    and Controller::tick(). Simulated seconds over the seconds it took.

struct SimRun {
  double sim_s = 0.0;
  double planning_wall_s = 0.0;
  std::size_t ticks = 0;
  Rotation end = Rotation::identity();
  bool ok = false;
};

SimRun run_sequence(const RigDescription& rig, const sequence::Sequence& seq, double rate_hz) {
  SimRun run;
  auto made = sim::SimRig::create(rig);
  if (!made) {
    return run;
  }
  sim::SimRig& sim = **made;
  Controller controller(rig, sim.bus());
  if (!controller.start(sim.model().joint_angles_rad())) {
    return run;
  }
  const double dt = 1.0 / rate_hz;
  const auto tick = [&] {
    (void)controller.tick();
    sim.advance(dt);
    ++run.ticks;
  };
  for (const sequence::Step& step : seq.steps) {
    if (step.kind == sequence::StepKind::wait) {
      for (auto n = std::llround(step.wait_s * rate_hz); n > 0; --n) {
        tick();
      }
      continue;
    }
    const auto p0 = TimerClock::now();
    auto plan =
        plan_motion(rig, controller.command_rad(), step.target, plan_options(step.mode, dt));
    run.planning_wall_s += seconds_between(p0, TimerClock::now());
    if (!plan || !controller.load_plan(&*plan)) {
      return run;
    }
    while (!controller.plan_done() && controller.state() == ControllerState::moving) {
      tick();
    }
    for (int k = 0; k < static_cast<int>(std::lround(rate_hz)) && !settled(sim, controller); ++k) {
      tick();
    }
    if (controller.state() != ControllerState::idle) {
      return run;
    }
  }
  run.sim_s = sim.clock().now_s();
  run.end = sim.model().q_thorax_humerus();
  run.ok = sim.bus().rejected_writes() == 0 && controller.fault() == ControlFault::none;
  return run;
}

const Result<sequence::Sequence>& codman_sequence() {
  static const Result<sequence::Sequence> seq =
      sequence::load_sequence_file(SWINGSPIN_SOURCE_DIR "/sequences/codman.seq");
  return seq;
}

/// One run at `rate_hz` ends with the arm hanging (long axis back along
/// -Y within 2 deg) and turned -90 deg about it (ISB external rotation;
/// the end pose R(X, 90) R(Y, -90) R(Z, 90) = R(Y, -90), within 2 deg:
/// the servos rest within their deadband, 0.5 deg, of each command).
bool codman_run_is_sound(double rate_hz) {
  const Result<RigDescription>& rig = gimbal_rig();
  const Result<sequence::Sequence>& seq = codman_sequence();
  if (!rig || !seq) {
    return false;
  }
  const SimRun run = run_sequence(*rig, *seq, rate_hz);
  if (!run.ok) {
    return false;
  }
  const double quarter = std::numbers::pi / 2.0;
  const Eigen::Quaterniond expected =
      Eigen::Quaterniond(Eigen::AngleAxisd(quarter, Eigen::Vector3d::UnitX())) *
      Eigen::Quaterniond(Eigen::AngleAxisd(-quarter, Eigen::Vector3d::UnitY())) *
      Eigen::Quaterniond(Eigen::AngleAxisd(quarter, Eigen::Vector3d::UnitZ()));
  const Eigen::Quaterniond axial(Eigen::AngleAxisd(-quarter, Eigen::Vector3d::UnitY()));
  const Eigen::Vector3d arm = run.end.eigen() * -Eigen::Vector3d::UnitY();
  return angle_between_rad(expected, axial) < 1e-12 &&
         angle_between_rad(run.end.eigen(), expected) < deg_to_rad(2.0) &&
         std::acos(std::clamp(-arm.y(), -1.0, 1.0)) < deg_to_rad(2.0);
}

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

template <int RateHz>
void bm_codman_sequence(benchmark::State& state) {
  static const bool sound = codman_run_is_sound(RateHz);
  if (!sound) {
    state.SkipWithError("the Codman run failed its check");
    return;
  }
  const RigDescription& rig = *gimbal_rig();
  const sequence::Sequence& seq = *codman_sequence();
  double sim_s = 0.0;
  double planning_s = 0.0;
  double ticks = 0.0;
  const auto wall0 = TimerClock::now();
  const double cpu0 = thread_cpu_s();
  for ([[maybe_unused]] auto _ : state) {
    const SimRun run = counted([&] { return run_sequence(rig, seq, RateHz); });
    sim_s += run.sim_s;
    planning_s += run.planning_wall_s;
    ticks += static_cast<double>(run.ticks);
  }
  const double wall_s = seconds_between(wall0, TimerClock::now());
  const double cpu_s = thread_cpu_s() - cpu0;
  const auto n = static_cast<double>(state.iterations());
  state.counters["x_real_time"] = sim_s / wall_s;
  state.counters["x_real_time_cpu"] = sim_s / cpu_s;
  state.counters["sim_s"] = sim_s / n;
  state.counters["ticks"] = ticks / n;
  state.counters["planning_share"] = planning_s / wall_s;
}

BENCHMARK(bm_codman_sequence<100>)
    ->Name("codman_sequence/100Hz")
    ->Unit(benchmark::kMillisecond)
    ->Apply(apply_bench_options_cycle<1>);
BENCHMARK(bm_codman_sequence<1000>)
    ->Name("codman_sequence/1000Hz")
    ->Unit(benchmark::kMillisecond)
    ->Apply(apply_bench_options_cycle<1>);

}  // namespace
}  // namespace swingspin::bench
