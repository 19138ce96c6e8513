#include "swingspin/json/parse_json.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "swingspin/core/angles.hpp"
#include "swingspin/core/isb.hpp"

namespace swingspin::json {
namespace {

using nlohmann::json;

std::string name(std::string_view where, std::string_view field) {
  if (where.empty()) {
    return std::string(field);
  }
  return std::string(where) + "." + std::string(field);
}

const json* member(const json& j, std::string_view key) {
  const auto it = j.find(key);
  return it == j.end() ? nullptr : &*it;
}

Result<double> number_from_json(const json& j, std::string_view where) {
  if (!j.is_number()) {
    return Error{ErrorCode::parse, std::string(where) + " must be a number"};
  }
  const double v = j.get<double>();
  if (!std::isfinite(v)) {
    return Error{ErrorCode::non_finite, std::string(where) + " is not finite"};
  }
  return v;
}

}  // namespace

Status expect_object(const json& j, std::initializer_list<std::string_view> allowed,
                     std::string_view where) {
  if (!j.is_object()) {
    return Error{ErrorCode::parse, (where.empty() ? std::string("input") : std::string(where)) +
                                       " must be a JSON object"};
  }
  for (const auto& item : j.items()) {
    if (std::find(allowed.begin(), allowed.end(), item.key()) == allowed.end()) {
      std::string list;
      for (const std::string_view a : allowed) {
        list += (list.empty() ? "" : ", ") + std::string(a);
      }
      return Error{ErrorCode::parse,
                   R"(unknown field ")" + name(where, item.key()) + R"(" (expected )" + list + ")"};
    }
  }
  return {};
}

Result<Eigen::Vector3d> vector_from_json(const json& j, std::string_view where) {
  if (!j.is_array() || j.size() != 3) {
    return Error{ErrorCode::parse, std::string(where) + " must be an array of 3 numbers [x, y, z]"};
  }
  Eigen::Vector3d v;
  for (std::size_t i = 0; i < 3; ++i) {
    auto c = number_from_json(j[i], std::string(where) + "[" + std::to_string(i) + "]");
    if (!c) {
      return c.error();
    }
    v[static_cast<Eigen::Index>(i)] = *c;
  }
  return v;
}

Result<Rotation> rotation_from_json(const json& j, std::string_view where) {
  if (auto s = expect_object(j, {"quaternion", "axis", "angle_deg"}, where); !s) {
    return s.error();
  }
  const json* q = member(j, "quaternion");
  const json* axis = member(j, "axis");
  const json* angle = member(j, "angle_deg");
  if (q != nullptr) {
    if (axis != nullptr || angle != nullptr) {
      return Error{ErrorCode::parse, std::string(where) +
                                         R"(: give either "quaternion" or "axis" with )"
                                         R"("angle_deg", not both)"};
    }
    const std::string qname = name(where, "quaternion");
    if (!q->is_array() || q->size() != 4) {
      return Error{ErrorCode::parse, qname + " must be an array of 4 numbers [w, x, y, z]"};
    }
    double c[4];
    for (std::size_t i = 0; i < 4; ++i) {
      auto v = number_from_json((*q)[i], qname + "[" + std::to_string(i) + "]");
      if (!v) {
        return v.error();
      }
      c[i] = *v;
    }
    auto r = Rotation::from_quaternion(Quaternion::from_wxyz(c[0], c[1], c[2], c[3]));
    if (!r) {
      return Error{r.error().code, qname + ": " + r.error().message};
    }
    return r;
  }
  if (axis == nullptr || angle == nullptr) {
    return Error{ErrorCode::parse,
                 std::string(where) +
                     R"( needs "quaternion": [w,x,y,z], or "axis": [x,y,z] and "angle_deg")"};
  }
  auto ax = vector_from_json(*axis, name(where, "axis"));
  if (!ax) {
    return ax.error();
  }
  auto a = number_from_json(*angle, name(where, "angle_deg"));
  if (!a) {
    return a.error();
  }
  if (auto s = check_rotation_angle_deg(*a, name(where, "angle_deg"), kMaxAlgebraAngle_deg); !s) {
    return s.error();
  }
  auto r = Rotation::from_axis_angle(*ax, deg_to_rad(*a));
  if (!r) {
    return Error{r.error().code, name(where, "axis") + ": " + r.error().message};
  }
  return r;
}

Result<Frame> frame_from_json(const json& j, std::string_view where) {
  if (auto s = expect_object(j, {"F1", "F2", "F3"}, where); !s) {
    return s.error();
  }
  Frame f = Frame::standard();
  for (const FrameAxis a : {FrameAxis::F1, FrameAxis::F2, FrameAxis::F3}) {
    const json* v = member(j, to_string(a));
    if (v == nullptr) {
      return Error{ErrorCode::parse, name(where, to_string(a)) + " is missing"};
    }
    auto parsed = vector_from_json(*v, name(where, to_string(a)));
    if (!parsed) {
      return parsed.error();
    }
    f.axis(a) = *parsed;
  }
  auto checked = check_frame(f, where);
  if (!checked) {
    return checked.error();
  }
  return f;
}

Result<FramedVector> framed_vector_from_json(const json& j, std::string_view where) {
  if (auto s = expect_object(j, {"L", "E", "F1", "F2", "F3"}, where); !s) {
    return s.error();
  }
  json frame_part = json::object();
  for (const char* key : {"F1", "F2", "F3"}) {
    if (const json* v = member(j, key)) {
      frame_part[key] = *v;
    }
  }
  auto frame = frame_from_json(frame_part, where);
  if (!frame) {
    return frame.error();
  }
  FramedVector fv;
  fv.F = *frame;
  for (const char* key : {"L", "E"}) {
    if (const json* v = member(j, key)) {
      auto parsed = vector_from_json(*v, name(where, key));
      if (!parsed) {
        return parsed.error();
      }
      (key[0] == 'L' ? fv.L : fv.E) = *parsed;
    }
  }
  return fv;
}

}  // namespace swingspin::json
