// JSON forms of the core's values for `swingspin frames` (the wire format of
// shared/contracts/frames-cli.md): quaternions [w, x, y, z], vectors
// [x, y, z], angles in degrees. Parsing is strict: wrong shapes and unknown
// fields are `parse` errors that name the field.
#pragma once

#include <string_view>

#include <nlohmann/json.hpp>

#include "swingspin/core/core.hpp"

namespace swingspin::cli {

using nlohmann::json;

Result<Eigen::Vector3d> vector_from_json(const json& j, std::string_view where);
/// {"quaternion": [w,x,y,z]} (normalised) or {"axis": v, "angle_deg": a}.
Result<Rotation> rotation_from_json(const json& j, std::string_view where);
/// {"F1": v, "F2": v, "F3": v}, checked by check_frame.
Result<Frame> frame_from_json(const json& j, std::string_view where);
/// {"L": v?, "E": v?, "F1": v, "F2": v, "F3": v}, checked.
Result<FramedVector> framed_vector_from_json(const json& j, std::string_view where);

/// Numbers as written: -0.0 is written 0.0.
json to_json(const Eigen::Vector3d& v);
/// [w, x, y, z] as stored (not canonicalised).
json to_json(const Quaternion& q);
/// [w, x, y, z] of the canonical form (w >= 0).
json to_json(const Rotation& r);
json to_json(const Frame& f);
json to_json(const FramedVector& fv);
/// {"quaternion", "axis" (absent for a zero swing), "angle_deg"} and
/// {"quaternion", "axis", "angle_deg"} for the swing and the spin.
json swing_to_json(const SwingSpin& s);
json spin_to_json(const SwingSpin& s);

/// Fails with `parse` if `j` is not an object or has a key not in `allowed`.
Status expect_object(const json& j, std::initializer_list<std::string_view> allowed,
                     std::string_view where);

}  // namespace swingspin::cli
