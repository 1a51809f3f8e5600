// The accelerometer source: gravity-referenced roll and centripetal spin rate.
#include <gtest/gtest.h>

#include <cmath>

#include "estimation_helpers.hpp"
#include "spinroll/core/circular_mean.hpp"
#include "spinroll/sources/accelerometer/model.hpp"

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
  const sim::Scenario s = test::accelerometers_at(60.0);
  const auto log = test::simulate(s, 11);
  double lo = 1e9, hi = 0;
  for (const auto& r : log)
    lo = std::min(lo, r[Channel::rate_true]), hi = std::max(hi, r[Channel::rate_true]);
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
  CircularMean mean;
  for (std::size_t i = 10000; i < log.size(); ++i)
    mean.add(wrap_pi(run.est[i].roll_rad - log[i][Channel::roll_true]));
  EXPECT_LT(std::fabs(mean.mean_rad()), 0.01);
}

class AccelerometerRate : public ::testing::TestWithParam<double> {};

TEST_P(AccelerometerRate, FollowsTheTrueRateAndTheRoll) {
  // The centripetal term gives the rate; its precision grows with omega (a0 = -omega^2 r),
  // so the rate error shrinks with the spin rate while the gravity roll stays as good.
  const double rate = GetParam();
  const auto log = test::simulate(test::accelerometers_at(rate), 21);
  EstimatorSettings settings;
  settings.geometry.accelerometer_radius_m = 0.01;
  const auto run = test::run_estimator(log, settings, /*has_magnetometer=*/false);
  // The rate error averaged over 0.1 s (the gyro's white noise, 0.032 rad/s per sample,
  // averages out; what stays is the error of the estimated bias and scale factor).
  double sq = 0.0, window = 0.0;
  std::size_t n = 0, in_window = 0;
  for (std::size_t i = 0; i < log.size(); ++i) {
    if (log[i].t_s < 10.0) continue;
    window += run.est[i].rate_rad_s - log[i][Channel::rate_true];
    if (++in_window == 100) {
      sq += (window / 100.0) * (window / 100.0);
      ++n;
      window = 0.0;
      in_window = 0;
    }
  }
  const double rate_rms = std::sqrt(sq / static_cast<double>(n));
  const auto e = test::error_stats(test::roll_errors(log, run.est, 10.0));
  RecordProperty("rate_rms_rad_s", std::to_string(rate_rms));
  RecordProperty("roll_rms_deg", std::to_string(e.rms_deg));
  EXPECT_LT(rate_rms, 0.01);
  EXPECT_LT(e.rms_deg, 0.1);
  EXPECT_NEAR(run.summary.final_errors.scale_error, -0.05, 2e-3);
}

INSTANTIATE_TEST_SUITE_P(SpinRates, AccelerometerRate, ::testing::Values(30.0, 60.0, 120.0, 200.0),
                         [](const ::testing::TestParamInfo<double>& p) {
                           return std::to_string(static_cast<int>(p.param)) + "_rad_s";
                         });

TEST(AccelerometerSource, ClippedSamplesAreNotUsed) {
  // A +-40 m/s^2 part at 60 rad/s: the centripetal 36 m/s^2 plus gravity clips acc_y over a
  // third of each revolution. Recognised (configured range, or flat tops), the clipped
  // samples are left out and the rest of each revolution still gives rate and roll.
  sim::Scenario s = test::accelerometers_at(60.0);
  s.torque.spin.amplitude_n_m = 0.0;
  s.accelerometer.chain.range = 40.0;
  const auto log = test::simulate(s, 22);
  EstimatorSettings settings;
  settings.geometry.accelerometer_radius_m = 0.01;
  EstimatorSettings configured = settings;
  configured.accelerometer.range_m_s2 = 40.0;
  for (const auto& st : {settings, configured}) {
    const auto run = test::run_estimator(log, st, /*has_magnetometer=*/false);
    EXPECT_GT(run.summary.counts.acc_saturated, run.summary.counts.acc_samples / 5);
    EXPECT_LT(test::error_stats(test::roll_errors(log, run.est, 10.0)).rms_deg, 0.2);
  }
}

}  // namespace
}  // namespace spinroll
