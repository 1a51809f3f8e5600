// Gyro saturation: detection (configured range, flat tops) and the roll carried by the
// other sources while the gyro reads its limit.
#include <gtest/gtest.h>

#include <cmath>

#include "estimation_helpers.hpp"
#include "spinroll/sources/gyro/saturation.hpp"

namespace spinroll {
namespace {

using io::Channel;
using Detector = GyroSaturationDetector<double>;

TEST(GyroSaturationDetector, ConfiguredRange) {
  Detector::Settings s;
  s.range_rad_s = 100.0;
  s.detect_flat_tops = false;
  Detector d(s);
  EXPECT_FALSE(d.saturated(99.8));
  EXPECT_TRUE(d.saturated(99.95));
  EXPECT_TRUE(d.saturated(-100.0));
  EXPECT_FALSE(d.saturated(-50.0));
}

TEST(GyroSaturationDetector, LearnsTheLimitFromAFlatTop) {
  Detector::Settings s;
  s.noise_sigma_rad_s = 0.02;
  Detector d(s);
  for (int i = 0; i < 100; ++i) EXPECT_FALSE(d.saturated(100.0 + 0.01 * i + 0.003 * (i % 3)));
  // Eight equal samples at the largest magnitude: a flat top.
  for (int i = 0; i < 7; ++i) EXPECT_FALSE(d.saturated(120.0));
  EXPECT_TRUE(d.saturated(120.0));
  EXPECT_DOUBLE_EQ(d.level(0), 120.0);
  EXPECT_FALSE(d.saturated(119.0));
  EXPECT_TRUE(d.saturated(120.0));    // once learned, a single sample at the limit
  EXPECT_FALSE(d.saturated(-120.0));  // the other side has its own limit
  // A sample beyond the level shows it was none.
  EXPECT_FALSE(d.saturated(121.0));
  EXPECT_FALSE(d.saturated(120.0));
}

TEST(GyroSaturationDetector, AQuantisedGyroAtRestIsNotSaturated) {
  Detector::Settings s;
  s.noise_sigma_rad_s = 0.001;
  Detector d(s);
  for (int i = 0; i < 1000; ++i) EXPECT_FALSE(d.saturated(0.0061 * (i % 7 == 0 ? 1 : 0)));
}

TEST(RollFilter, RestoredErrorsKeepRollAndRate) {
  RollFilter<double> f;
  f.initialise(0.3, {0.01, 0.02}, 150.0);
  for (int i = 0; i < 100; ++i) f.predict(150.0, 1e-3);
  const double roll = f.roll_unwrapped();
  const double rate = f.rate();
  Eigen::Matrix2d P;
  P << 1e-6, 1e-9, 1e-9, 4e-6;
  f.restore_errors({-0.03, 0.012}, P);
  EXPECT_DOUBLE_EQ(f.roll_unwrapped(), roll);
  EXPECT_NEAR(f.rate(), rate, 1e-12);
  EXPECT_DOUBLE_EQ(f.errors().scale_error, -0.03);
  EXPECT_DOUBLE_EQ(f.covariance()(0, 1), 0.0);
  EXPECT_DOUBLE_EQ(f.covariance()(2, 0), 0.0);
  EXPECT_DOUBLE_EQ(f.covariance()(2, 2), 4e-6);
}

struct SaturationRun {
  std::vector<io::LogRow> log;
  test::EstimatorRun run;
};

SaturationRun spin_up(const EstimatorSettings& settings) {
  // Spin-up from 6,000 to 10,000 deg/s with a gyro limited to 8,000 deg/s (issue target).
  const sim::Scenario s = test::load_scenario("gyro-saturation.toml");
  SaturationRun r;
  r.log = test::simulate(s, 5);
  r.run = test::run_estimator(r.log, settings);
  return r;
}

// The error after the spin-up began (12 s: the first samples reach the limit at 13 s).
test::ErrorStats after_spin_up(const SaturationRun& r) {
  return test::error_stats(test::roll_errors(r.log, r.run.est, 12.0));
}

TEST(GyroSaturation, SpinUpPastTheRangeKeepsAContinuousRoll) {
  const auto r = spin_up({});
  std::size_t saturated = 0, saturated_last_10s = 0;
  const double t_end = r.log.back().t_s;
  double largest_step_error = 0.0, largest_switch_error = 0.0;
  std::size_t j = 0;
  const io::LogRow* prev = nullptr;
  for (const auto& row : r.log) {
    if (!row.has(Channel::gyro_x)) continue;
    const auto& e = r.run.est[j];
    if (e.sources & io::kGyroSaturated) {
      ++saturated;
      if (row.t_s > t_end - 10.0) ++saturated_last_10s;
    }
    if (prev != nullptr && row.t_s > 12.0) {
      // No jump: each row's roll increment follows the true one, at the switches
      // between the gyro and the other sources most of all.
      const double d_est = e.roll_unwrapped_rad - r.run.est[j - 1].roll_unwrapped_rad;
      const double d_true = wrap_pi(row[Channel::roll_true] - (*prev)[Channel::roll_true]);
      const double step_error = std::fabs(d_est - d_true);
      largest_step_error = std::max(largest_step_error, step_error);
      if ((e.sources ^ r.run.est[j - 1].sources) & io::kGyroSaturated)
        largest_switch_error = std::max(largest_switch_error, step_error);
    }
    prev = &row;
    ++j;
  }
  // The gyro read its limit for a good part of the run, and was resumed after it.
  EXPECT_GT(saturated, 30000u);
  EXPECT_EQ(saturated_last_10s, 0u);
  EXPECT_GE(r.run.summary.counts.saturations, 1u);
  const auto e = after_spin_up(r);
  RecordProperty("rms_deg", std::to_string(e.rms_deg));
  RecordProperty("largest_step_error_rad", std::to_string(largest_step_error));
  EXPECT_LT(e.rms_deg, 0.5);
  EXPECT_LT(e.max_deg, 1.5);
  // A saturated row's roll moves with the magnetometer's and light's noise (each sample
  // corrects it); switching between the gyro and the other sources adds no jump.
  EXPECT_LT(largest_step_error, 1e-2);
  EXPECT_LT(largest_switch_error, 2e-3);  // 0.1 deg in one 0.5 ms row
  // The gyro's errors, restored after the saturation, still give the right rate at the
  // end (bias and scale factor trade off at a nearly steady rate: their sum is tested).
  const auto& fe = r.run.summary.final_errors;
  const double w = r.log.back()[Channel::rate_true];
  EXPECT_NEAR(w * fe.scale_error + fe.bias_rad_s, w * -0.03 + 0.01, 2e-3);
  EXPECT_NEAR(fe.scale_error, -0.03, 1e-3);
}

TEST(GyroSaturation, EachSourceAloneCarriesTheRoll) {
  EstimatorSettings mag_only;
  mag_only.optical.enabled = false;
  EstimatorSettings light_only;
  light_only.magnetometer.enabled = false;
  for (const auto& s : {mag_only, light_only}) {
    const auto e = after_spin_up(spin_up(s));
    EXPECT_LT(e.rms_deg, 0.5);
  }
}

TEST(GyroSaturation, AConfiguredRangeAloneDetectsIt) {
  EstimatorSettings s;
  s.gyro.detect_saturation = false;
  s.gyro.range_rad_s = 139.6;
  const auto r = spin_up(s);
  EXPECT_GE(r.run.summary.counts.saturations, 1u);
  EXPECT_LT(after_spin_up(r).rms_deg, 0.5);
}

TEST(GyroSaturation, UndetectedSaturationLosesTheRoll) {
  // The same log with the detection off: the clipped rate is integrated as if true.
  EstimatorSettings s;
  s.gyro.detect_saturation = false;
  const auto r = spin_up(s);
  EXPECT_EQ(r.run.summary.counts.saturations, 0u);
  EXPECT_GT(after_spin_up(r).rms_deg, 5.0);
}

}  // namespace
}  // namespace spinroll
