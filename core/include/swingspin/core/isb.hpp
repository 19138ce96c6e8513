// Humerothoracic angles in the ISB convention (G. Wu et al., "ISB
// recommendation on definitions of joint coordinate systems ... Part II:
// shoulder, elbow, wrist and hand", J. Biomech. 38 (2005) 981-992, sec.
// 3.3.3): the Y-X'-Y'' sequence q_thorax_humerus = Ry(plane) Rx(-elevation)
// Ry(axial) about the thorax axes (Y up, X forward, Z right), for the
// right arm with the humerus frame equal to the thorax frame when the arm
// hangs.
//
// Sign conventions used at swingspin's edges: plane of elevation 0 =
// abduction (arm out to the side), 90 = forward flexion; elevation positive
// when the arm is raised (the ISB rotation about X is -elevation, as most
// tools display it); axial rotation positive internal.
//
// Singular where sin(elevation) = 0 (arm at the side or straight up): only
// plane + axial (at the side) or plane - axial (overhead) is defined; the
// extraction then reports plane = 0 and puts the sum (or difference) into
// axial, and says so.
#pragma once

#include <string_view>

#include "swingspin/core/result.hpp"
#include "swingspin/core/rotation.hpp"

namespace swingspin {

struct IsbAngles {
  double plane_rad = 0.0;
  double elevation_rad = 0.0;  ///< in [0, pi]
  double axial_rad = 0.0;
  bool singular = false;  ///< elevation within kIsbSingularTolerance of 0 or pi
};

inline constexpr double kIsbSingularTolerance = 1e-6;

Rotation rotation_from_isb(double plane_rad, double elevation_rad, double axial_rad) noexcept;
IsbAngles isb_from_rotation(const Rotation& q_thorax_humerus) noexcept;

/// The widest absolute angle a target may give, in degrees: a full turn
/// either way (every pose has angles within -180..180; a full turn written
/// out is accepted as written, anything beyond it is a typing error).
inline constexpr double kMaxTargetAngle_deg = 360.0;

/// The one check of a target given as ISB angles in degrees, wherever it
/// enters (the command line, sequence files, JSON): each angle finite
/// (non_finite), elevation within 0..180 and plane and axial within
/// -360..360 (out_of_range). The message names the angle in ISB degrees.
Status check_isb_deg(double plane_deg, double elevation_deg, double axial_deg);

/// The widest angle the frames tool takes for a rotation about an axis,
/// in degrees: beyond it a double no longer holds the angle's remainder of
/// a turn to a millionth of a degree (the tool is for the algebra, where
/// 540 deg is a fine input).
inline constexpr double kMaxAlgebraAngle_deg = 1e9;

/// The same for the angle of a rotation about an axis, in degrees, within
/// -max_deg..max_deg (`what` names it in the message: "--axis-angle",
/// "rotation.angle_deg").
Status check_rotation_angle_deg(double angle_deg, std::string_view what,
                                double max_deg = kMaxTargetAngle_deg);

}  // namespace swingspin
