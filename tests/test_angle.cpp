#include <gtest/gtest.h>
#include "spinroll/core/angle.hpp"
TEST(Angle, WrapsToHalfOpenInterval) { EXPECT_DOUBLE_EQ(spinroll::wrap_pi(-spinroll::kPi<double>), spinroll::kPi<double>); }
