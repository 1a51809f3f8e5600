// The fixed-decimal formatter of the estimate files against a plain reference: the value
// times 10^decimals rounded half away from zero (std::llround), written as an integer with
// the point put in and the fraction's trailing zeros dropped.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>

#include "spinroll/io/number_format.hpp"

namespace spinroll::io {
namespace {

std::string reference(double v, int decimals) {
  const double scaled = v * std::pow(10.0, decimals);
  if (!(std::fabs(scaled) < 9.0e18)) {
    char buf[64];
    return std::string(buf, format_shortest(buf, v));
  }
  const std::int64_t n = std::llround(scaled);
  if (n == 0) return "0";
  std::string digits = std::to_string(n < 0 ? -n : n);
  if (decimals > 0) {
    if (digits.size() <= static_cast<std::size_t>(decimals))
      digits.insert(0, static_cast<std::size_t>(decimals) + 1 - digits.size(), '0');
    digits.insert(digits.size() - static_cast<std::size_t>(decimals), ".");
    while (digits.back() == '0') digits.pop_back();
    if (digits.back() == '.') digits.pop_back();
  }
  return (n < 0 ? "-" : "") + digits;
}

std::string formatted(double v, int decimals) {
  char buf[kMaxNumberChars];
  return std::string(buf, format_fixed(buf, v, decimals));
}

TEST(FixedFormat, MatchesTheRoundedIntegerReference) {
  std::mt19937_64 rng(20261217);
  std::normal_distribution<double> mantissa(0.0, 1.0);
  std::uniform_int_distribution<int> exponent(-16, 16), places(0, 15);
  for (int i = 0; i < 400000; ++i) {
    const int d = places(rng);
    double v = mantissa(rng) * std::pow(10.0, exponent(rng));
    if (i % 5 == 0) {
      // Exactly or nearly halfway between two outputs.
      const double unit = std::pow(10.0, -d);
      v = (std::round(v / unit) + (i % 2 == 0 ? 0.5 : -0.5)) * unit;
      if (i % 3 == 0) v = std::nextafter(v, 0.0);
    }
    ASSERT_EQ(formatted(v, d), reference(v, d)) << "v = " << v << ", decimals " << d;
  }
}

TEST(FixedFormat, EdgeValues) {
  for (int d = 0; d <= 15; ++d) {
    for (const double v :
         {0.0, -0.0, 0.5, -0.5, 0.49999999999999994, -0.49999999999999994, 1.5, 2.5, -2.5, 1e-300,
          9.2e18, -9.2e18, 123456789.123456789, 1e16, std::numeric_limits<double>::infinity(),
          -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()})
      EXPECT_EQ(formatted(v, d), reference(v, d)) << "v = " << v << ", decimals " << d;
  }
  EXPECT_EQ(formatted(3.14159265358979, 9), "3.141592654");
  EXPECT_EQ(formatted(-0.00012, 9), "-0.00012");
  EXPECT_EQ(formatted(2.0, 6), "2");
}

}  // namespace
}  // namespace spinroll::io
