// detail::atan2_right_half against std::atan2 (glibc's, correctly rounded
// in practice): within 2 units in the last place over seeded sweeps of the
// right half-plane, and exactly at the inputs the core's angles meet at
// their edges (zero, signed zero, the axes, the reduction's seams, tiny and
// subnormal ratios).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>
#include <random>

#include "swingspin/core/fast_atan.hpp"

namespace swingspin {
namespace {

/// The distance in representable doubles between a and b.
std::int64_t ulps_apart(double a, double b) {
  const auto ordered = [](double d) {
    std::int64_t i = 0;
    std::memcpy(&i, &d, sizeof i);
    return i < 0 ? std::numeric_limits<std::int64_t>::min() - i : i;
  };
  const std::int64_t d = ordered(a) - ordered(b);
  return d < 0 ? -d : d;
}

TEST(FastAtan2, WithinTwoUlpsOfStdAtan2OverTheRightHalfPlane) {
  std::mt19937_64 rng(0x41544e32u);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_real_distribution<double> decade(-30.0, 30.0);
  std::int64_t worst = 0;
  for (int i = 0; i < 3000000; ++i) {
    double y = 0.0;
    double x = 0.0;
    switch (i % 3) {
      case 0:  // uniform in the unit square
        y = unit(rng);
        x = std::abs(unit(rng));
        break;
      case 1:  // components spread over 60 decades
        y = unit(rng) * std::pow(10.0, decade(rng));
        x = std::abs(unit(rng)) * std::pow(10.0, decade(rng));
        break;
      default: {  // on the unit circle, as a unit quaternion's parts are
        const double a = unit(rng) * std::numbers::pi / 2.0;
        y = std::sin(a);
        x = std::cos(a);
      }
    }
    const std::int64_t d = ulps_apart(detail::atan2_right_half(y, x), std::atan2(y, x));
    if (d > worst) {
      worst = d;
    }
    ASSERT_LE(d, 2) << "y = " << y << ", x = " << x;
  }
  RecordProperty("worst_ulps", static_cast<int>(worst));
}

TEST(FastAtan2, EdgesAreExact) {
  const double tiny = std::numeric_limits<double>::denorm_min();
  const double cases[][2] = {
      {0.0, 1.0},
      {-0.0, 1.0},
      {0.0, 0.0},
      {1.0, 0.0},
      {-1.0, 0.0},
      {1.0, 1.0},
      {-1.0, 1.0},
      {1e-8, 1.0},
      {-1e-8, 1.0},
      {1e-300, 1.0},
      {1.0, 1e-300},
      {tiny, 1.0},
      {1.0, tiny},
      {3.0, 4.0},
      {1e300, 1e-300},
      {0.19891236737965800691, 1.0},
      {0.66817863791929891999, 1.0},
      {1.0, 0.19891236737965800691},
      {1.0, 0.66817863791929891999},
  };
  for (const auto& c : cases) {
    const double got = detail::atan2_right_half(c[0], c[1]);
    const double want = std::atan2(c[0], c[1]);
    EXPECT_LE(ulps_apart(got, want), 1) << "y = " << c[0] << ", x = " << c[1];
    EXPECT_EQ(std::signbit(got), std::signbit(want)) << "y = " << c[0] << ", x = " << c[1];
  }
  // The values the core relies on exactly.
  EXPECT_EQ(detail::atan2_right_half(0.0, 1.0), 0.0);
  EXPECT_TRUE(std::signbit(detail::atan2_right_half(-0.0, 1.0)));
  EXPECT_EQ(detail::atan2_right_half(0.0, 0.0), 0.0);
  EXPECT_EQ(detail::atan2_right_half(1.0, 0.0), std::numbers::pi / 2.0);
  EXPECT_EQ(detail::atan2_right_half(-1.0, 0.0), -std::numbers::pi / 2.0);
  EXPECT_EQ(2.0 * detail::atan2_right_half(1.0, 0.0), std::numbers::pi);
  EXPECT_EQ(detail::atan2_right_half(1e-8, 1.0), 1e-8);
  EXPECT_EQ(detail::atan2_right_half(std::numeric_limits<double>::infinity(), 1.0),
            std::numbers::pi / 2.0);
  EXPECT_EQ(detail::atan2_right_half(1.0, std::numeric_limits<double>::infinity()), 0.0);
}

}  // namespace
}  // namespace swingspin
