// Strict readers of the core's values in JSON, as `swingspin frames` takes
// them (docs/FRAMES_CLI.md): a wrong shape, a number that is not finite or
// a field that is not allowed is an error naming the field by its path
// ("rotation.quaternion[2] must be a number").
//
// Threading: pure functions (they allocate).
#pragma once

#include <initializer_list>
#include <string_view>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "swingspin/core/framed_vector.hpp"
#include "swingspin/core/result.hpp"
#include "swingspin/core/rotation.hpp"

namespace swingspin::json {

/// Fails with `parse` when `j` is not an object or has a key not in
/// `allowed` (the message lists the allowed keys). `where` names the object
/// ("" for the whole request).
Status expect_object(const nlohmann::json& j, std::initializer_list<std::string_view> allowed,
                     std::string_view where);
/// [x, y, z] of finite numbers (parse for a wrong shape, non_finite).
Result<Eigen::Vector3d> vector_from_json(const nlohmann::json& j, std::string_view where);
/// {"quaternion": [w, x, y, z]} (normalised; a zero one is zero_length) or
/// {"axis": [x, y, z], "angle_deg": a} (the axis normalised).
Result<Rotation> rotation_from_json(const nlohmann::json& j, std::string_view where);
/// {"F1": v, "F2": v, "F3": v}, checked (coplanar_frame, ...).
Result<Frame> frame_from_json(const nlohmann::json& j, std::string_view where);
/// {"L": v?, "E": v?, "F1": v, "F2": v, "F3": v}; L and E default to zero.
Result<FramedVector> framed_vector_from_json(const nlohmann::json& j, std::string_view where);

}  // namespace swingspin::json
