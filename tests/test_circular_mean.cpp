// The circular mean of angles (core/circular_mean.hpp): across the +-pi wrap, the sums in the
// order added, and nothing added.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "spinroll/core/angle.hpp"
#include "spinroll/core/circular_mean.hpp"

namespace spinroll {
namespace {

TEST(CircularMean, AcrossThePlusMinusPiWrap) {
  // Around pi: the arithmetic mean would be 0, the opposite direction.
  CircularMean m;
  for (const double a : {3.1, -3.1, 3.0, -3.0}) m.add(a);
  EXPECT_EQ(m.count(), 4u);
  EXPECT_NEAR(std::fabs(m.mean_rad()), kPi<double>, 1e-12);
  // Slightly more on the negative side.
  CircularMean n;
  for (const double a : {3.1, -3.05}) n.add(a);
  EXPECT_NEAR(n.mean_rad(), wrap_pi(0.5 * (3.1 + (-3.05 + kTwoPi<double>))), 1e-12);
  EXPECT_LT(n.mean_rad(), 0.0);
  // A turn more or less is the same angle.
  CircularMean turned;
  for (const double a : {3.1 + kTwoPi<double>, -3.05 - 2.0 * kTwoPi<double>}) turned.add(a);
  EXPECT_NEAR(turned.mean_rad(), n.mean_rad(), 1e-12);
}

TEST(CircularMean, AroundZeroIsTheArithmeticMeanForSmallSpreads) {
  CircularMean m;
  for (const double a : {0.01, -0.02, 0.04}) m.add(a);
  EXPECT_NEAR(m.mean_rad(), 0.01, 1e-6);
}

TEST(CircularMean, SumsSinesAndCosinesInTheOrderAdded) {
  // The offset spinroll evaluate removes: bit for bit atan2 of the sums in row order.
  std::vector<double> angles;
  for (int i = 0; i < 1000; ++i) angles.push_back(wrap_pi(0.37 * i * i + 1.1));
  CircularMean m;
  double s = 0, c = 0;
  for (const double a : angles) {
    m.add(a);
    s += std::sin(a);
    c += std::cos(a);
  }
  EXPECT_EQ(m.mean_rad(), std::atan2(s, c));
}

TEST(CircularMean, NothingAddedIsZero) {
  const CircularMean m;
  EXPECT_EQ(m.count(), 0u);
  EXPECT_EQ(m.mean_rad(), 0.0);
}

}  // namespace
}  // namespace spinroll
