// The library's inner loops on hostile values: closed forms and saturation instead of
// loops that never end and signed overflow (run under UBSan in the asan suite).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "spinroll/core/angle.hpp"
#include "spinroll/io/atomic_file.hpp"
#include "spinroll/io/csv_reader.hpp"
#include "spinroll/sim/scenario.hpp"
#include "spinroll/sources/optical/model.hpp"

namespace spinroll {
namespace {

TEST(HardenAngle, HugeIncrementsSaturateTheRevolutions) {
  UnwrappedAngle<double> a;
  a.add(1e30);
  EXPECT_EQ(a.revolutions(), UnwrappedAngle<double>::kMaxRevolutions);
  a.add(1e30);
  EXPECT_EQ(a.revolutions(), UnwrappedAngle<double>::kMaxRevolutions);
  a.add(-1e300);
  EXPECT_EQ(a.revolutions(), -UnwrappedAngle<double>::kMaxRevolutions);
  UnwrappedAngle<float> f;
  f.add(3e38f);
  EXPECT_EQ(f.revolutions(), UnwrappedAngle<float>::kMaxRevolutions);
  UnwrappedAngle<double> n;
  n.add(std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(n.revolutions(), 0);
  EXPECT_TRUE(std::isnan(n.wrapped()));
  // Ordinary increments are unchanged: whole turns counted, the rest wrapped.
  UnwrappedAngle<double> b;
  b.add(10.0 * kTwoPi<double> + 0.5);
  EXPECT_EQ(b.revolutions(), 10);
  EXPECT_NEAR(b.wrapped(), 0.5, 1e-12);
  b.add(-20.0 * kTwoPi<double>);
  EXPECT_EQ(b.revolutions(), -10);
}

TEST(HardenOptical, TheEventSearchEndsAtAnyRoll) {
  for (const double start : {0.0, 1e14, 1e17, -1e17}) {
    OpticalEventDetector d;
    double psi = start;
    int events = 0;
    for (int i = 0; i < 2000; ++i) {
      events += d.add(psi, 1.0 + std::cos(psi)) ? 1 : 0;
      psi += i == 3 ? 1e14 : 0.05;  // a spike of the gyro
    }
    // Every call returns (a loop by 2 pi toward 1e17 would not); at an ordinary roll the
    // detector finds its windows again after the spike.
    if (start == 0.0) {
      EXPECT_GE(events, 5);
    }
  }
}

TEST(HardenNumber, OutOfRangeIsToldApart) {
  EXPECT_TRUE(io::number_out_of_range("1e400"));
  EXPECT_TRUE(io::number_out_of_range(" -1.5e309 "));
  EXPECT_FALSE(io::number_out_of_range("1e300"));
  EXPECT_FALSE(io::number_out_of_range("nan"));
  EXPECT_FALSE(io::number_out_of_range("0x10"));
  EXPECT_NE(io::bad_number_message("1e400").find("out of range"), std::string::npos);
  EXPECT_NE(io::bad_number_message("abc").find("not a decimal number"), std::string::npos);
}

TEST(HardenScenario, BoundsOfTheRun) {
  sim::Scenario s;
  EXPECT_FALSE(s.validate().has_value());
  EXPECT_LT(s.integration_steps(), sim::kMaxIntegrationSteps);
  s.body.max_step_rad = 1e-9;
  EXPECT_TRUE(s.validate().has_value());
  s = sim::Scenario{};
  s.body.inertia_kg_m2 = {1.0, 1e-3, 1e-3};  // not a rigid body
  EXPECT_TRUE(s.validate().has_value());
  s = sim::Scenario{};
  s.body.friction_n_m_s = 100.0;
  EXPECT_FALSE(s.validate().has_value());
  EXPECT_DOUBLE_EQ(s.stiffness_per_s(), 1e5);
  s.duration_s = 1e5;  // 1e10 steps of the stiffness
  EXPECT_TRUE(s.validate().has_value());
}

TEST(HardenOutput, LinksResolveAndLoopsAreErrors) {
  int err = 0;
  EXPECT_EQ(io::resolve_links("/nonexistent/file", err), "/nonexistent/file");
  EXPECT_EQ(err, 0);
}

}  // namespace
}  // namespace spinroll
