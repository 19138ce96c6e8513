// Boxes (essay, "Framed Vectors"): a named array of framed vectors that
// describe the parts of one object (the essay's vertebra: superior and
// inferior surfaces of the body, facet joints, spine) and move together.
//
// Insertion order is kept. Not thread-safe for concurrent mutation; the
// movements return new boxes and allocate (not for the control tick path).
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "swingspin/core/framed_vector.hpp"
#include "swingspin/core/result.hpp"

namespace swingspin {

class Box {
 public:
  struct Part {
    std::string name;
    FramedVector framed_vector;
  };

  /// Adds a part; duplicate_name if the name is taken, parse for an empty
  /// name, and the errors of check_framed_vector for a bad framed vector.
  Status add(std::string name, const FramedVector& fv);
  /// The part of that name, or nullptr.
  [[nodiscard]] const FramedVector* find(std::string_view name) const noexcept;
  [[nodiscard]] std::size_t size() const noexcept { return parts_.size(); }
  [[nodiscard]] bool empty() const noexcept { return parts_.empty(); }
  [[nodiscard]] auto begin() const noexcept { return parts_.begin(); }
  [[nodiscard]] auto end() const noexcept { return parts_.end(); }

  /// Every part rotated about the origin.
  [[nodiscard]] Box rotated(const Rotation& r) const;
  /// Every part rotated about the axis through `center` (the box moves as
  /// one rigid body).
  [[nodiscard]] Box rotated_about(const Rotation& r, const Eigen::Vector3d& center) const;
  [[nodiscard]] Box translated(const Eigen::Vector3d& offset) const;
  /// The whole object grows by `factor` about `center`: each location moves
  /// to c + factor (L - c), each extension grows by `factor`; frames stay.
  [[nodiscard]] Box rescaled(double factor, const Eigen::Vector3d& center) const;

 private:
  template <class F>
  Box transformed(F&& f) const;
  std::vector<Part> parts_;
};

}  // namespace swingspin
