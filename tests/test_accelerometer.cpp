// The accelerometer source: gravity-referenced roll and centripetal spin rate.
#include <gtest/gtest.h>

#include <cmath>

#include "estimation_helpers.hpp"
#include "spinroll/sources/accelerometer.hpp"

namespace spinroll {
namespace {

using io::Channel;

TEST(GravityRoll, InvertsTheContractsFormula) {
  const double g = 9.81, r = 0.01;
  for (const double alpha : {0.0, 0.7, -2.0, 3.0}) {
    const double w = 70.0, wdot = 12.0;
    const double acc_y = g * std::sin(alpha) - w * w * r;
    const double acc_z = g * std::cos(alpha) + wdot * r;
    const auto m = gravity_roll(acc_y, acc_z, w, wdot, r, 0.05);
    ASSERT_TRUE(m);
    EXPECT_NEAR(wrap_pi(m->roll_rad - alpha), 0.0, 1e-12);
    EXPECT_NEAR(m->variance_rad2, std::pow(0.05 / g, 2), 1e-12);
  }
  // A vertical axis: no transverse gravity, no measurement.
  EXPECT_FALSE(gravity_roll(-49.0, 0.1, 70.0, 0.0, 0.01, 0.05));
}

TEST(AccelerometerSource, GyroPlusAccelerometersMeetTheTarget) {
  // Issue target: radius 0.01 m, spin 40-80 rad/s, axis horizontal, noise 0.05 m/s^2:
  // roll RMS under 0.1 deg (gravity gives the angle, the centripetal term the rate).
  sim::Scenario s = test::load_scenario("paper-fig3-magnetometer.toml");
  s.magnetometer.chain.enabled = false;
  s.body.initial_rate_rad_s = 60.0;
  s.torque.spin.mean_n_m = 0.06;
  s.torque.spin.amplitude_n_m = 0.024;
  s.accelerometer.chain.enabled = true;
  s.accelerometer.position_m = {0.0, 0.01, 0.0};
  s.accelerometer.noise_sigma_m_s2 = 0.05;
  s.site.axis_elevation_deg = 0.0;
  const auto log = test::simulate(s, 11);
  double lo = 1e9, hi = 0;
  for (const auto& r : log) lo = std::min(lo, r[Channel::rate_true]), hi = std::max(hi, r[Channel::rate_true]);
  EXPECT_GT(lo, 38.0);
  EXPECT_LT(hi, 82.0);
  EstimatorSettings settings;
  settings.geometry.accelerometer_radius_m = 0.01;
  const auto run = test::run_estimator(log, settings, /*has_magnetometer=*/false);
  const auto e = test::error_stats(test::roll_errors(log, run.est, 10.0));
  RecordProperty("rms_deg", std::to_string(e.rms_deg));
  EXPECT_LT(e.rms_deg, 0.1);
  EXPECT_GT(run.summary.counts.acc_rate_updates, 300u);
  EXPECT_NEAR(run.summary.final_errors.scale_error, s.gyro.scale_error, 1e-4);
  // Gravity makes the roll absolute: the raw error is small too.
  double sum_sin = 0, sum_cos = 0;
  for (std::size_t i = 10000; i < log.size(); ++i) {
    const double d = wrap_pi(run.est[i].roll_rad - log[i][Channel::roll_true]);
    sum_sin += std::sin(d);
    sum_cos += std::cos(d);
  }
  EXPECT_LT(std::fabs(std::atan2(sum_sin, sum_cos)), 0.01);
}

}  // namespace
}  // namespace spinroll
