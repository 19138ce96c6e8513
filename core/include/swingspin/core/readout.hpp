// Anatomical readouts of the humerus relative to the thorax, and the
// pipeline from sensor orientations to them.
//
// From sensors to q_thorax_humerus (thorax_humerus()):
//   q_world_humerus = q_world_imu * q_humerus_imu^-1
//   q_world_thorax  = q_world_thorax_imu * q_thorax_thorax_imu^-1   (two sensors)
//                   = the calibration's q_world_thorax               (one sensor:
//                     the thorax is taken to stand still as it stood
//                     at the heading reset)
//   q_thorax_humerus = q_world_thorax^-1 * q_world_humerus
// With two sensors the person may turn and lean, and a common heading drift
// of both sensors' world cancels; with one, any drift of the sensor's
// heading turns the plane of elevation.
//
// The readouts of one q_thorax_humerus (anatomical_readout()), all in
// thorax coordinates (ISB, Wu et al. 2005: Y up, X forward, Z right; right
// arm), with D = q_thorax_humerus * q_thorax_humerus_reference^-1 the
// rotation from the reference pose (the identity for the arm hanging):
//  - ISB humerothoracic angles, Y-X'-Y'': q_thorax_humerus =
//    Ry(plane) Rx(b) Ry(axial). The raw angle b about the floating X axis
//    is negative when the arm is raised (right-arm axes, right-hand rule,
//    docs/HARDWARE.md); elevation = -b is reported, in [0, pi], positive raised.
//    Plane of elevation: 0 = abduction (elbow out to the right), +90 deg =
//    forward flexion, in (-pi, pi]. Axial rotation: positive internal (the
//    forearm of a bent elbow turning towards the belly), in (-pi, pi].
//    Note that a pure forward flexion reads plane 90, axial -90: the Euler
//    sequence's own bookkeeping, not a twist of the arm (spin is 0 there).
//  - Singular poses: within singular_tolerance_rad of elevation 0 (arm at
//    the side) only plane + axial is defined; of elevation pi (overhead)
//    only axial - plane. Both combinations are computed everywhere by
//    formulas that stay accurate there (from R00 +- R22 and R02 -+ R20) and
//    reported in `defined_rad`. Splitting convention at a singular pose:
//    the plane is the hint given (the pipeline passes the last plane seen
//    outside the singular zone, so the plane holds still through it) or 0
//    without one, and axial = defined - plane (side) / defined + plane
//    (overhead).
//  - Swing and spin of the long axis (the essay's terms, swing_spin.hpp):
//    D = spin * swing relative to the long axis in the reference pose
//    a = q_thorax_humerus_reference * Y. The swing angle is the angle the
//    long axis has moved (the elevation from hanging); the spin is the turn
//    about the moved long axis, and equals plane + axial of the ISB angles
//    (from the arm hanging). The spin is undefined at a half-turn swing
//    (overhead from hanging): spin_defined is false there (within the
//    singular tolerance of it), and so is the swing's axis; the swing
//    angle stays the long axis's.
//  - The globe: the long axis's direction on a sphere, the elbow direction
//    d = -(q_thorax_humerus * Y): elevation = its angle from straight down,
//    plane = atan2(d.x, d.z) (0 = out to the side, 90 deg = forward); the
//    same numbers as the ISB plane and elevation, but from the direction
//    alone (no third angle), and no plane at the poles.
//  - The helical axis and angle of D (its axis in thorax coordinates and
//    the angle in [0, pi]), the quaternion (canonical, w first at the edge)
//    and the humerus's axes X, Y, Z in thorax coordinates.
//
// Threading: value types. anatomical_readout(), thorax_humerus() and every
// ReadoutPipeline member are noexcept and allocation-free (real-time safe).
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

#include <Eigen/Core>

#include "swingspin/core/rotation.hpp"
#include "swingspin/core/segment_calibration.hpp"
#include "swingspin/core/swing_spin.hpp"

namespace swingspin {

enum class IsbSingularity : std::uint8_t {
  none = 0,
  arm_at_side = 1,   ///< elevation within tolerance of 0: plane + axial defined
  arm_overhead = 2,  ///< elevation within tolerance of pi: axial - plane defined
};
std::string_view to_string(IsbSingularity s) noexcept;

struct HumerothoracicAngles {
  double plane_rad = 0.0;
  double elevation_rad = 0.0;  ///< -b, in [0, pi]: positive when the arm is raised
  double axial_rad = 0.0;      ///< positive internal
  /// ISB's raw rotation about the floating X axis (= -elevation_rad).
  double raw_b_rad = 0.0;
  IsbSingularity singularity = IsbSingularity::none;
  /// plane + axial at the side, axial - plane overhead (the combination the
  /// pose defines); outside the singular zones, that of the nearer pole.
  double defined_rad = 0.0;
};

struct SwingSpinReadout {
  double swing_rad = 0.0;  ///< in [0, pi]
  /// Unit swing axis (perpendicular to the long axis before and after);
  /// absent when the swing is zero.
  std::optional<Eigen::Vector3d> swing_axis_thorax;
  double spin_rad = 0.0;  ///< about the moved long axis, (-pi, pi]
  /// False at (within the tolerance of) a half-turn swing, where the split
  /// is not unique: spin_rad is then 0 and swing_axis_thorax absent; the
  /// swing is still the angle the long axis moved.
  bool spin_defined = true;
  RotationKind kind = RotationKind::identity;
};

struct GlobeReadout {
  double plane_rad = 0.0;      ///< meaningful only when plane_defined
  double elevation_rad = 0.0;  ///< angle of the elbow direction from straight down
  bool plane_defined = false;  ///< false at the poles (within the tolerance)
  Eigen::Vector3d long_axis_thorax = Eigen::Vector3d::UnitY();  ///< humerus Y
};

struct HelicalReadout {
  double angle_rad = 0.0;  ///< in [0, pi]
  /// Unit axis (right-handed, canonical form); absent for the identity.
  std::optional<Eigen::Vector3d> axis_thorax;
};

/// Where the thorax orientation of a readout came from.
enum class ThoraxSource : std::uint8_t {
  calibration = 1,    ///< one sensor: the thorax as it stood at the heading reset
  thorax_sensor = 2,  ///< the sternum sensor of this sample
  held_thorax = 3,    ///< two sensors, but this sample lacked the sternum one: its last
};
std::string_view to_string(ThoraxSource s) noexcept;

struct AnatomicalReadout {
  double t_s = 0.0;
  Rotation q_thorax_humerus = Rotation::identity();  ///< canonical
  /// Columns: the humerus's X, Y (long axis, up the arm), Z in thorax
  /// coordinates.
  Eigen::Matrix3d axes_thorax = Eigen::Matrix3d::Identity();
  HumerothoracicAngles isb;
  SwingSpinReadout swing_spin;
  GlobeReadout globe;
  HelicalReadout helical;
  bool calibrated = false;
  ThoraxSource thorax_source = ThoraxSource::calibration;
};

/// How close to elevation 0 or pi counts as singular by default (1 deg).
inline constexpr double kDefaultSingularToleranceRad = 0.017453292519943295;

struct AnatomicalOptions {
  double singular_tolerance_rad = kDefaultSingularToleranceRad;
  /// The plane to report at a singular pose (else 0).
  std::optional<double> plane_hint_rad;
  Rotation q_thorax_humerus_reference = Rotation::identity();
};

/// All readouts of one orientation (t_s, calibrated and thorax_source are
/// left at their defaults: the pipeline fills them).
AnatomicalReadout anatomical_readout(const Rotation& q_thorax_humerus,
                                     const AnatomicalOptions& options = {}) noexcept;

/// The humerothoracic ISB angles alone (as in anatomical_readout).
HumerothoracicAngles humerothoracic_angles(const Rotation& q_thorax_humerus,
                                           double singular_tolerance_rad,
                                           std::optional<double> plane_hint_rad) noexcept;

/// q_thorax_humerus from the sensors (see the top of this header). A
/// sternum orientation is used only when the mounting has a
/// q_thorax_thorax_imu; otherwise the mounting's q_world_thorax is.
Rotation thorax_humerus(const Rotation& q_world_imu,
                        const std::optional<Rotation>& q_world_thorax_imu,
                        const SensorMounting& mounting) noexcept;

/// One sample for the pipeline.
struct ReadoutInput {
  double t_s = 0.0;
  Rotation q_world_imu = Rotation::identity();
  std::optional<Rotation> q_world_thorax_imu;
};

/// Sensor orientations in, readouts out, with the calibration and the
/// continuity the live display needs (the plane held through singular
/// poses, the last sternum orientation held when a sample lacks it).
/// Uncalibrated, it uses the nominal mounting it was made with and the
/// world as the thorax frame (q_world_thorax = identity: right for tilt and
/// elevation when the world is Y up, meaningless for the plane's heading),
/// and says so (AnatomicalReadout::calibrated = false).
class ReadoutPipeline {
 public:
  explicit ReadoutPipeline(const SensorMounting& nominal = {},
                           double singular_tolerance_rad = kDefaultSingularToleranceRad) noexcept;

  void set_calibration(const SegmentCalibration& calibration) noexcept;
  void set_mounting(const SensorMounting& mounting) noexcept;  ///< counts as calibrated
  void clear_calibration() noexcept;
  [[nodiscard]] bool calibrated() const noexcept { return calibrated_; }
  [[nodiscard]] const SensorMounting& mounting() const noexcept { return mounting_; }

  AnatomicalReadout update(const ReadoutInput& input) noexcept;

 private:
  SensorMounting nominal_;
  SensorMounting mounting_;
  double singular_tolerance_rad_;
  bool calibrated_ = false;
  std::optional<double> last_plane_rad_;
  std::optional<Rotation> last_q_world_thorax_;
};

}  // namespace swingspin
