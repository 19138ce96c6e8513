// The JSON forms of the core's values, one encoder for every command and
// view (docs/JSON.md): quaternions [w, x, y, z] (w first; a rotation in its
// canonical form, w >= 0), vectors [x, y, z], angles in degrees under a name
// ending in _deg. A -0.0 is written 0.0, and a number that is not finite is
// written null (nlohmann-json's dump).
//
// Two families share the primitives:
//  - the readout's objects (ISB angles, swing/spin, globe, helical axis,
//    the humerus axes), named as in the readout sample and the reports:
//    vectors carry the frame they are in (`swing_axis_thorax`);
//  - the forms of `swingspin frames` (docs/FRAMES_CLI.md): frames,
//    framed vectors, and a swing or spin as {quaternion, axis, angle_deg}.
//
// Threading: pure functions (they allocate; never on the control tick).
#pragma once

#include <optional>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "swingspin/core/framed_vector.hpp"
#include "swingspin/core/quaternion.hpp"
#include "swingspin/core/readout.hpp"
#include "swingspin/core/rotation.hpp"
#include "swingspin/core/swing_spin.hpp"

namespace swingspin::json {

// --- primitives ---------------------------------------------------------------------

/// A number as written: -0.0 becomes 0.0.
double clean(double v) noexcept;
/// [x, y, z].
nlohmann::json vector_json(const Eigen::Vector3d& v);
/// [x, y, z], or null when absent.
nlohmann::json optional_vector_json(const std::optional<Eigen::Vector3d>& v);
/// [w, x, y, z] as stored (a quaternion that need not be a rotation: the
/// ratio of two vectors; not canonicalised).
nlohmann::json quaternion_json(const Quaternion& q);
/// [w, x, y, z] of the canonical form (w >= 0; at w == 0 the first non-zero
/// of x, y, z is positive).
nlohmann::json rotation_json(const Rotation& r);

// --- the readout's objects ----------------------------------------------------------

/// {plane_deg, elevation_deg, axial_deg, raw_b_deg, singular, singularity,
/// defined_deg}: the ISB humerothoracic angles (Y-X'-Y'', core/readout.hpp).
/// singular is true within the readout's tolerance of elevation 0 or 180;
/// singularity is "none", "arm_at_side" or "arm_overhead"; defined_deg the
/// combination the pose defines (plane + axial at the side, axial - plane
/// overhead).
nlohmann::json isb_json(const HumerothoracicAngles& a);
/// {swing_deg, swing_axis_thorax (null for no swing), spin_deg,
/// spin_defined}.
nlohmann::json swing_spin_json(const SwingSpinReadout& s);
/// {plane_deg (null at the poles), elevation_deg, long_axis_thorax}.
nlohmann::json globe_json(const GlobeReadout& g);
/// {angle_deg, axis_thorax (null for no rotation)}.
nlohmann::json helical_json(const HelicalReadout& h);
/// {x, y, z}: the humerus's axes (the columns of `axes_thorax`) in thorax
/// coordinates; y is the long axis, up the arm.
nlohmann::json humerus_axes_json(const Eigen::Matrix3d& axes_thorax);
/// A pose of the arm: {q_thorax_humerus, isb}, the ISB angles as the
/// readout gives them (its singular tolerance, plane 0 at a singular pose).
nlohmann::json pose_json(const Rotation& q_thorax_humerus);

// --- the forms of `swingspin frames` ------------------------------------------------

/// {F1, F2, F3}.
nlohmann::json frame_json(const Frame& f);
/// {L, E, F1, F2, F3}.
nlohmann::json framed_vector_json(const FramedVector& fv);
/// The swing of a decomposition: {quaternion, axis (absent for a zero
/// swing), angle_deg}.
nlohmann::json swing_json(const SwingSpin& s);
/// The spin of a decomposition: {quaternion, axis (the moved axis),
/// angle_deg}.
nlohmann::json spin_json(const SwingSpin& s);

}  // namespace swingspin::json
