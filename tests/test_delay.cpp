// The magnetometer's delay against the gyro: measured on the first rows and compensated.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "estimation_helpers.hpp"

namespace spinroll {
namespace {

TEST(MagnetometerDelay, MeasuredWithinTenPercentAndCompensated) {
  // 1 ms latency and a 300 Hz first-order anti-alias filter (a delay of 1/(2 pi 300 Hz) =
  // 0.53 ms at these spin frequencies): 1.53 ms in all.
  sim::Scenario s = test::load_scenario("paper-fig3-magnetometer.toml");
  s.magnetometer.chain.latency_s = 1e-3;
  s.magnetometer.chain.lowpass_hz = 300.0;
  const double expected = 1e-3 + 1.0 / (2.0 * std::numbers::pi * 300.0);
  const auto log = test::simulate(s, s.seed);
  const auto run = test::run_estimator(log);
  ASSERT_EQ(run.summary.tuning.mag_delay_source, TuningSource::measured);
  EXPECT_NEAR(run.summary.tuning.mag_delay_s, expected, 0.1 * expected);
  const auto compensated = test::error_stats(test::roll_errors(log, run.est, 10.0));
  EstimatorSettings ignore;
  ignore.magnetometer.delay_s = 0.0;
  const auto ignored =
      test::error_stats(test::roll_errors(log, test::run_estimator(log, ignore).est, 10.0));
  RecordProperty("delay_ms", std::to_string(1e3 * run.summary.tuning.mag_delay_s));
  RecordProperty("compensated_rms_deg", std::to_string(compensated.rms_deg));
  RecordProperty("ignored_rms_deg", std::to_string(ignored.rms_deg));
  EXPECT_LT(compensated.rms_deg, 0.25 * ignored.rms_deg);
  // The target: no worse than the same magnetometer without delay, plus 10 %.
  sim::Scenario prompt = test::load_scenario("paper-fig3-magnetometer.toml");
  const auto prompt_log = test::simulate(prompt, prompt.seed);
  const auto undelayed =
      test::error_stats(test::roll_errors(prompt_log, test::run_estimator(prompt_log).est, 10.0));
  RecordProperty("undelayed_rms_deg", std::to_string(undelayed.rms_deg));
  EXPECT_LT(compensated.rms_deg, 1.1 * undelayed.rms_deg);
}

TEST(MagnetometerDelay, NoDelayIsNotInvented) {
  const sim::Scenario s = test::load_scenario("paper-fig3-magnetometer.toml");
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    const auto run = test::run_estimator(test::simulate(s, seed));
    EXPECT_EQ(run.summary.tuning.mag_delay_s, 0.0) << "seed " << seed;
  }
}

TEST(MagnetometerDelay, RefinedAgainstTheOpticalRoll) {
  // With light sensors (no anti-alias filter) the magnetometer's delay is measured on the
  // true time line while filtering, and its zero follows the optical roll's.
  sim::Scenario s = test::load_scenario("paper-fig3-magnetometer.toml");
  s.magnetometer.chain.latency_s = 1e-3;
  s.magnetometer.chain.lowpass_hz = 300.0;
  s.light.chain.enabled = true;
  s.light.chain.rate_hz = 1000.0;
  const double expected = 1e-3 + 1.0 / (2.0 * std::numbers::pi * 300.0);
  const auto log = test::simulate(s, 7);
  const auto run = test::run_estimator(log);
  RecordProperty("delay_ms", std::to_string(1e3 * run.summary.tuning.mag_delay_s));
  EXPECT_TRUE(run.summary.tuning.mag_delay_refined);
  EXPECT_GT(run.summary.counts.mag_delay_refinements, 3u);
  EXPECT_NEAR(run.summary.tuning.mag_delay_s, expected, 0.1 * expected);
  // The combination is at least as good as the better source alone.
  EstimatorSettings optical_only;
  optical_only.magnetometer.enabled = false;
  const auto both = test::error_stats(test::roll_errors(log, run.est, 10.0));
  const auto optical =
      test::error_stats(test::roll_errors(log, test::run_estimator(log, optical_only).est, 10.0));
  RecordProperty("both_rms_deg", std::to_string(both.rms_deg));
  RecordProperty("optical_rms_deg", std::to_string(optical.rms_deg));
  EXPECT_LT(both.rms_deg, 1.05 * optical.rms_deg);
}

TEST(SensorDelay, ConfiguredLightAndAccelerometerDelaysAreCompensated) {
  // Light sensors and accelerometers behind 0.5 ms of latency (no magnetometer): told the
  // delays, the filter is as good as with undelayed sensors; not told, the roll lags by
  // rate x delay, which varies with the rate.
  sim::Scenario s = test::load_scenario("paper-fig3-magnetometer.toml");
  s.magnetometer.chain.enabled = false;
  s.light.chain.enabled = true;
  s.light.chain.rate_hz = 1000.0;
  s.light.source_angle_deg = 30.0;
  s.accelerometer.chain.enabled = true;
  s.accelerometer.position_m = {0.0, 0.01, 0.0};
  s.site.axis_elevation_deg = 0.0;
  const auto undelayed = test::simulate(s, 9);
  s.light.chain.latency_s = 5e-4;
  s.accelerometer.chain.latency_s = 5e-4;
  const auto delayed = test::simulate(s, 9);
  EstimatorSettings settings;
  settings.geometry.accelerometer_radius_m = 0.01;
  settings.geometry.light_source_angle_deg = 30.0;
  const auto rms = [](const std::vector<io::LogRow>& log, const EstimatorSettings& st) {
    return test::error_stats(test::roll_errors(log, test::run_estimator(log, st, false).est, 10.0))
        .rms_deg;
  };
  const double reference = rms(undelayed, settings);
  const double ignored = rms(delayed, settings);
  EstimatorSettings told = settings;
  told.optical.delay_s = 5e-4;
  told.accelerometer.delay_s = 5e-4;
  const double compensated = rms(delayed, told);
  RecordProperty("undelayed_rms_deg", std::to_string(reference));
  RecordProperty("ignored_rms_deg", std::to_string(ignored));
  RecordProperty("compensated_rms_deg", std::to_string(compensated));
  EXPECT_LT(compensated, 1.1 * reference);
  EXPECT_GT(ignored, 1.5 * reference);
}

}  // namespace
}  // namespace spinroll
