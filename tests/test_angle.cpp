#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <ios>
#include <limits>

#include "spinroll/core/angle.hpp"

namespace spinroll {
namespace {

template <typename T>
class AngleTest : public ::testing::Test {};
using Scalars = ::testing::Types<float, double>;
TYPED_TEST_SUITE(AngleTest, Scalars);

TYPED_TEST(AngleTest, WrapIsHalfOpenAtPi) {
  using T = TypeParam;
  EXPECT_EQ(wrap_pi(kPi<T>), kPi<T>);
  EXPECT_EQ(wrap_pi(-kPi<T>), kPi<T>);
  // 3 * pi is not exact in T: it wraps to the representable neighbourhood of +pi.
  EXPECT_NEAR(wrap_pi(T(3) * kPi<T>), kPi<T>, T(4) * std::numeric_limits<T>::epsilon());
  EXPECT_GT(wrap_pi(T(3) * kPi<T>), -kPi<T>);
  EXPECT_EQ(wrap_pi(T(0)), T(0));
  EXPECT_NEAR(wrap_pi(kTwoPi<T> + T(0.25)), T(0.25), T(1e-5));
  EXPECT_NEAR(wrap_pi(-kTwoPi<T> - T(0.25)), T(-0.25), T(1e-5));
}

TYPED_TEST(AngleTest, WrapStaysInRangeEverywhere) {
  using T = TypeParam;
  for (int i = -20000; i <= 20000; ++i) {
    const T a = static_cast<T>(i) * T(0.0137);
    const T w = wrap_pi(a);
    ASSERT_GT(w, -kPi<T>) << a;
    ASSERT_LE(w, kPi<T>) << a;
    // Same point on the circle.
    ASSERT_NEAR(std::cos(w), std::cos(a), T(1e-4));
    ASSERT_NEAR(std::sin(w), std::sin(a), T(1e-4));
  }
}

TYPED_TEST(AngleTest, UnwrappedAngleCountsRevolutionsExactly) {
  using T = TypeParam;
  UnwrappedAngle<T> a;
  // 10,000 deg/s for an hour at 1 kHz: 3.6e6 steps of 0.1745 rad.
  const double step = 10000.0 * kPi<double> / 180.0 / 1000.0;
  const int steps = 3600000;
  for (int i = 0; i < steps; ++i) a.add(static_cast<T>(step));
  const double expected = static_cast<double>(static_cast<T>(step)) * steps;
  // Each addition rounds to the precision of a value below pi (half an ulp of pi), never
  // to that of the huge running sum: the error is bounded by steps * ulp(pi) / 2.
  const double ulp_pi = static_cast<double>(std::nextafter(kPi<T>, T(4)) - kPi<T>);
  const double bound = steps * ulp_pi / 2.0;
  EXPECT_NEAR(a.unwrapped(), expected, bound);
  if constexpr (std::is_same_v<T, float>) {
    // A plain float accumulator loses the steps altogether once the sum is large.
    float naive = 0.0f;
    for (int i = 0; i < steps; ++i) naive += static_cast<float>(step);
    EXPECT_GT(std::fabs(static_cast<double>(naive) - expected),
              100.0 * std::fabs(a.unwrapped() - expected));
  }
  EXPECT_GT(a.wrapped(), -kPi<T>);
  EXPECT_LE(a.wrapped(), kPi<T>);
}

TYPED_TEST(AngleTest, UnwrappedAngleTakesLargeAndNegativeSteps) {
  using T = TypeParam;
  UnwrappedAngle<T> a(T(3.0));
  a.add(T(0.5));  // crosses +pi
  EXPECT_EQ(a.revolutions(), 1);
  EXPECT_NEAR(a.unwrapped(), 3.5, 1e-6);
  a.add(T(-20.0));  // several turns back
  EXPECT_NEAR(a.unwrapped(), -16.5, 1e-5);
  EXPECT_GT(a.wrapped(), -kPi<T>);
  EXPECT_LE(a.wrapped(), kPi<T>);
}

}  // namespace
}  // namespace spinroll

namespace spinroll {
namespace {

TEST(WrapPi, TheDoubleRemainderEqualsTheLibrarysToTheBit) {
  // remainder_two_pi() answers std::remainder's number or nothing, over the angles a
  // spinning body's roll differences take and far beyond, near the half turns and far
  // from them.
  std::uint64_t state = 0x9E3779B97F4A7C15ull;
  const auto next = [&state] {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return static_cast<double>(state >> 11) * 0x1p-53;  // [0, 1)
  };
  int answered = 0;
  for (int i = 0; i < 400000; ++i) {
    const double scale = std::ldexp(1.0, static_cast<int>(next() * 44.0) - 2);  // 1/4 to 2^41
    double x = (2.0 * next() - 1.0) * scale;
    if (i % 4 == 1) x = (std::round(x / kTwoPi<double>) + 0.5) * kTwoPi<double>;  // half turns
    if (i % 4 == 2) x = std::nextafter(x, 0.0);
    double r = 0.0;
    if (remainder_two_pi(x, r)) {
      ++answered;
      const double lib = std::remainder(x, kTwoPi<double>);
      ASSERT_EQ(r, lib) << std::hexfloat << x;
      ASSERT_EQ(std::signbit(r), std::signbit(lib)) << std::hexfloat << x;
      ASSERT_EQ(wrap_pi(x), r) << std::hexfloat << x;
    } else {
      const double lib = std::remainder(x, kTwoPi<double>);
      // It declines only near a half turn: within its margin, or within the rounding of
      // x / (2 pi) (a few ulps of the turns) of one.
      const double slack = 0x1p-19 + 8.0 * std::numeric_limits<double>::epsilon() * std::fabs(x);
      EXPECT_TRUE(std::fabs(x) >= 0x1p40 || std::fabs(lib) >= kPi<double> - slack)
          << std::hexfloat << x;
    }
  }
  EXPECT_GT(answered, 250000);  // the fast path is the common one
  double r = 0.0;
  for (const double turns : {1.0, 2.0, 4.0, 1024.0}) {  // exact whole turns: a zero of x's sign
    for (const double x : {turns * kTwoPi<double>, -turns * kTwoPi<double>}) {
      ASSERT_TRUE(remainder_two_pi(x, r)) << x;
      EXPECT_EQ(r, 0.0) << x;
      EXPECT_EQ(std::signbit(r), std::signbit(std::remainder(x, kTwoPi<double>))) << x;
      EXPECT_EQ(std::signbit(wrap_pi(x)), std::signbit(x)) << x;
    }
  }
  EXPECT_FALSE(remainder_two_pi(std::nan(""), r));
  EXPECT_FALSE(remainder_two_pi(INFINITY, r));
  EXPECT_FALSE(remainder_two_pi(kPi<double>, r));  // a half turn: the library decides
}

}  // namespace
}  // namespace spinroll
