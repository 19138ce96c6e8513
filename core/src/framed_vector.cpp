#include "swingspin/core/framed_vector.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <string>

#include "numeric.hpp"

namespace swingspin {
namespace {

/// "where.field", built only on the error path.
std::string field_name(std::string_view where, std::string_view field) {
  std::string out;
  if (!where.empty()) {
    out.append(where).append(".");
  }
  out.append(field);
  return out;
}

}  // namespace

Result<FrameAxis> parse_frame_axis(std::string_view name) {
  if (name == "F1") {
    return FrameAxis::F1;
  }
  if (name == "F2") {
    return FrameAxis::F2;
  }
  if (name == "F3") {
    return FrameAxis::F3;
  }
  return Error{ErrorCode::unknown_axis,
               "unknown frame axis \"" + std::string(name) + "\" (expected F1, F2 or F3)"};
}

std::string_view to_string(FrameAxis axis) noexcept {
  switch (axis) {
    case FrameAxis::F1:
      return "F1";
    case FrameAxis::F2:
      return "F2";
    case FrameAxis::F3:
      return "F3";
  }
  return "F?";
}

const Eigen::Vector3d& Frame::axis(FrameAxis a) const noexcept {
  switch (a) {
    case FrameAxis::F1:
      return F1;
    case FrameAxis::F2:
      return F2;
    case FrameAxis::F3:
      break;
  }
  return F3;
}

Eigen::Vector3d& Frame::axis(FrameAxis a) noexcept {
  switch (a) {
    case FrameAxis::F1:
      return F1;
    case FrameAxis::F2:
      return F2;
    case FrameAxis::F3:
      break;
  }
  return F3;
}

Eigen::Matrix3d Frame::matrix() const noexcept {
  Eigen::Matrix3d m;
  m.col(0) = F1;
  m.col(1) = F2;
  m.col(2) = F3;
  return m;
}

Frame Frame::rotated(const Rotation& r) const noexcept {
  // One matrix for several vectors is cheaper than a quaternion product each.
  const Eigen::Matrix3d m = r.matrix();
  return {m * F1, m * F2, m * F3};
}

double Frame::triple_product() const noexcept {
  return F1.dot(F2.cross(F3));
}

Result<FrameCheck> check_frame(const Frame& frame, std::string_view where) {
  for (const FrameAxis a : {FrameAxis::F1, FrameAxis::F2, FrameAxis::F3}) {
    const Eigen::Vector3d& v = frame.axis(a);
    if (!v.allFinite()) {
      return Error{ErrorCode::non_finite, field_name(where, to_string(a)) + " is not finite"};
    }
    if (v.isZero(0.0)) {
      return Error{ErrorCode::zero_length, field_name(where, to_string(a)) + " is the zero vector"};
    }
  }
  // On unit vectors, so that neither tiny nor huge frames under- or overflow.
  const Eigen::Vector3d u1 = frame.F1 / detail::safe_norm(frame.F1);
  const Eigen::Vector3d u2 = frame.F2 / detail::safe_norm(frame.F2);
  const Eigen::Vector3d u3 = frame.F3 / detail::safe_norm(frame.F3);
  const double triple = u1.dot(u2.cross(u3));
  const double non_coplanarity = std::abs(triple);
  if (!(non_coplanarity > kCoplanarTolerance)) {
    std::array<char, 32> buf{};
    std::snprintf(buf.data(), buf.size(), "%.3g", non_coplanarity);
    return Error{ErrorCode::coplanar_frame,
                 (where.empty() ? std::string("frame") : std::string(where)) +
                     ": F1, F2, F3 are coplanar (|F1.(F2xF3)|/(|F1||F2||F3|) = " + buf.data() +
                     ")"};
  }
  return FrameCheck{non_coplanarity, triple > 0.0};
}

Result<FrameCheck> check_framed_vector(const FramedVector& fv, std::string_view where) {
  if (!fv.L.allFinite()) {
    return Error{ErrorCode::non_finite, field_name(where, "L") + " is not finite"};
  }
  if (!fv.E.allFinite()) {
    return Error{ErrorCode::non_finite, field_name(where, "E") + " is not finite"};
  }
  return check_frame(fv.F, where);
}

FramedVector FramedVector::rotated(const Rotation& r) const noexcept {
  const Eigen::Matrix3d m = r.matrix();
  return {m * L, m * E, Frame{m * F.F1, m * F.F2, m * F.F3}};
}

FramedVector FramedVector::rotated_about(const Rotation& r,
                                         const Eigen::Vector3d& center) const noexcept {
  const Eigen::Matrix3d m = r.matrix();
  return {center + m * (L - center), m * E, Frame{m * F.F1, m * F.F2, m * F.F3}};
}

FramedVector FramedVector::translated(const Eigen::Vector3d& offset) const noexcept {
  return {L + offset, E, F};
}

FramedVector FramedVector::rescaled(double factor) const noexcept {
  return {L, factor * E, F};
}

FramedVector FramedVector::rescaled_along_frame(const Eigen::Vector3d& factors) const noexcept {
  const Eigen::Matrix3d m = F.matrix();
  const Eigen::Vector3d components = m.partialPivLu().solve(E);
  return {L, m * factors.cwiseProduct(components), F};
}

}  // namespace swingspin
