// Internal numeric helpers of core.
#pragma once

#include <Eigen/Core>

namespace swingspin::detail {

/// |v| without intermediate over- or underflow: the plain sum of squares
/// where it is safe (about 1e-150..1e150), Eigen's scaled norm elsewhere.
inline double safe_norm(const Eigen::Vector3d& v) noexcept {
  const double n = v.norm();
  if (n > 1e-150 && n < 1e150) {
    return n;
  }
  return v.stableNorm();
}

}  // namespace swingspin::detail
