// The number texts of the report page, the figures and the command line's messages
// (io/number_text.hpp): printf's forms, with no negative zero in the fixed form.
#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "spinroll/io/number_text.hpp"

namespace spinroll::io {
namespace {

TEST(NumberText, FixedHasTheDecimalsAskedFor) {
  EXPECT_EQ(fixed_text(1.5, 3), "1.500");
  EXPECT_EQ(fixed_text(-2.25, 1), "-2.2");  // printf rounds the binary value, half to even
  EXPECT_EQ(fixed_text(12.5, 0), "12");
  EXPECT_EQ(fixed_text(0.996, 2), "1.00");
}

TEST(NumberText, FixedWritesNoNegativeZero) {
  EXPECT_EQ(fixed_text(-0.0, 2), "0.00");
  EXPECT_EQ(fixed_text(-0.004, 2), "0.00");
  EXPECT_EQ(fixed_text(-0.4, 0), "0");
  EXPECT_EQ(fixed_text(-0.006, 2), "-0.01");
}

TEST(NumberText, FixedWritesLargeValuesWhole) {
  const std::string s = fixed_text(1e80, 4);
  EXPECT_EQ(s.size(), 81u + 5u);
  EXPECT_EQ(s.substr(s.size() - 5), ".0000");
}

TEST(NumberText, SignificantDigits) {
  EXPECT_EQ(significant_text(0.000123456, 3), "0.000123");
  EXPECT_EQ(significant_text(15000000.0, 2), "1.5e+07");
  EXPECT_EQ(significant_text(2.0, 6), "2");
  EXPECT_EQ(significant_text(0.1 + 0.2, 17), "0.30000000000000004");
}

TEST(NumberText, ExponentWithSign) {
  EXPECT_EQ(exponent_text(1.234e-4, 2), "+1.23e-04");
  EXPECT_EQ(exponent_text(-5.0, 1), "-5.0e+00");
  EXPECT_EQ(exponent_text(0.0, 2), "+0.00e+00");
}

TEST(NumberText, NotFinite) {
  EXPECT_EQ(significant_text(std::numeric_limits<double>::infinity(), 4), "inf");
  EXPECT_EQ(exponent_text(-std::numeric_limits<double>::infinity(), 2), "-inf");
}

}  // namespace
}  // namespace spinroll::io
