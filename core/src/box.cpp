#include "swingspin/core/box.hpp"

#include <algorithm>

namespace swingspin {

Status Box::add(std::string name, const FramedVector& fv) {
  if (name.empty()) {
    return Error{ErrorCode::parse, "a box part needs a name"};
  }
  if (find(name) != nullptr) {
    return Error{ErrorCode::duplicate_name, "the box already has a part named \"" + name + "\""};
  }
  auto checked = check_framed_vector(fv, name);
  if (!checked) {
    return checked.error();
  }
  parts_.push_back(Part{std::move(name), fv});
  return {};
}

const FramedVector* Box::find(std::string_view name) const noexcept {
  const auto it =
      std::find_if(parts_.begin(), parts_.end(), [&](const Part& p) { return p.name == name; });
  return it == parts_.end() ? nullptr : &it->framed_vector;
}

template <class F>
Box Box::transformed(F&& f) const {
  Box out;
  out.parts_.reserve(parts_.size());
  for (const Part& p : parts_) {
    out.parts_.push_back(Part{p.name, f(p.framed_vector)});
  }
  return out;
}

Box Box::rotated(const Rotation& r) const {
  return transformed([&](const FramedVector& fv) { return fv.rotated(r); });
}

Box Box::rotated_about(const Rotation& r, const Eigen::Vector3d& center) const {
  return transformed([&](const FramedVector& fv) { return fv.rotated_about(r, center); });
}

Box Box::translated(const Eigen::Vector3d& offset) const {
  return transformed([&](const FramedVector& fv) { return fv.translated(offset); });
}

Box Box::rescaled(double factor, const Eigen::Vector3d& center) const {
  return transformed([&](const FramedVector& fv) {
    FramedVector out = fv.rescaled(factor);
    out.L = center + factor * (fv.L - center);
    return out;
  });
}

}  // namespace swingspin
