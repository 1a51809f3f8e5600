// A consumer IMU turned by hand (scenarios/consumer-imu-hand.toml): 100 Hz gyro with a
// 4 deg/s bias and -1.5 % scale error, 75 Hz magnetometer in microtesla with hard iron, a
// wobbling axis, host arrival stamps. With the default settings the fusion must beat the
// magnetometer alone and its bias and scale-factor estimates converge to the truth.
#include <gtest/gtest.h>

#include <cmath>

#include "cli_helpers.hpp"
#include "estimation_helpers.hpp"

namespace spinroll {
namespace {

using io::Channel;

TEST(ConsumerImu, FusionBeatsTheMagnetometerAloneWithDefaultSettings) {
  const sim::Scenario s = test::load_scenario("consumer-imu-hand.toml");
  const auto log = test::simulate(s, s.seed);
  const auto fused = test::run_estimator(log);
  EstimatorSettings mag_only;
  mag_only.mode = EstimatorMode::magnetometer_only;
  const auto mag = test::run_estimator(log, mag_only);
  const double fused_rms = test::error_stats(test::roll_errors(log, fused.est, 10.0)).rms_deg;
  const double mag_rms = test::error_stats(test::roll_errors(log, mag.est, 10.0)).rms_deg;
  RecordProperty("fused_rms_deg", std::to_string(fused_rms));
  RecordProperty("magnetometer_alone_rms_deg", std::to_string(mag_rms));
  EXPECT_LT(fused_rms, 0.9 * mag_rms);

  // The final bias and scale-factor estimates against the log's truth at its last gyro row.
  const io::LogRow* last = nullptr;
  for (const auto& r : log)
    if (r.has(Channel::gyro_x)) last = &r;
  ASSERT_NE(last, nullptr);
  const double bias_error =
      fused.summary.final_errors.bias_rad_s - (*last)[Channel::gyro_bias_true];
  const double scale_error =
      fused.summary.final_errors.scale_error - (*last)[Channel::gyro_scale_error_true];
  RecordProperty("bias_error_rad_s", std::to_string(bias_error));
  RecordProperty("scale_error_error", std::to_string(scale_error));
  // From 4 deg/s (0.07 rad/s) and -1.5 %: the bias within 1 deg/s, the scale within 0.5 %.
  EXPECT_LT(std::fabs(bias_error), 0.0175);
  EXPECT_LT(std::fabs(scale_error), 0.005);
}

TEST(ConsumerImu, WhiteMagnetometerNoiseIsNotReweighted) {
  // The paper's magnetometer: its roll noise against the gyro is its samples' noise, and
  // the magnetometer keeps its weight.
  const sim::Scenario s = test::load_scenario("paper-fig3-magnetometer.toml");
  const auto log = test::simulate(s, s.seed);
  const auto run = test::run_estimator(log);
  const Tuning& t = run.summary.tuning;
  ASSERT_GT(t.mag_roll_noise_rad, 0.0);
  const double white = t.mag_sigma / t.mag_field_strength;
  RecordProperty("roll_noise_over_sample_noise", std::to_string(t.mag_roll_noise_rad / white));
  EXPECT_NEAR(t.mag_roll_noise_rad / white, 1.0, 0.2);
  EXPECT_EQ(t.mag_variance_scale, 1.0);
}

double rms_of(const test::RunResult& evaluation) {
  const auto at = evaluation.out.find("\"rms_deg\": ");
  return at == std::string::npos ? -1.0 : std::stod(evaluation.out.substr(at + 11));
}

TEST(ConsumerImu, TheLoggedFileIsWeightedByItsRollNoise) {
  // The scenario written and read back as a file (the microtesla values rounded as the log
  // writes them): the axis wobble tilts the field into the magnetometer's roll, an error
  // correlated over the wobble's second that the samples' noise does not show. Measured
  // against the gyro and weighted by it, the magnetometer no longer pulls the gyro astray.
  test::TempDir dir;
  const std::string log = dir.file("log.csv"), est = dir.file("est.csv"), mag = dir.file("mag.csv");
  ASSERT_EQ(test::run_spinroll(
                {"simulate", test::source_dir() + "/scenarios/consumer-imu-hand.toml", "-o", log})
                .status,
            0);
  const test::RunResult run = test::run_spinroll({"estimate", log, "-o", est, "-v"});
  ASSERT_EQ(run.status, 0) << run;
  EXPECT_NE(run.err.find("weighted by it"), std::string::npos) << run.err;
  ASSERT_EQ(test::run_spinroll({"estimate", log, "-o", mag, "--baseline", "magnetometer"}).status,
            0);
  const double fused = rms_of(test::run_spinroll({"evaluate", est, "--truth", log, "--json"}));
  const double alone = rms_of(test::run_spinroll({"evaluate", mag, "--truth", log, "--json"}));
  RecordProperty("fused_rms_deg", std::to_string(fused));
  RecordProperty("magnetometer_alone_rms_deg", std::to_string(alone));
  ASSERT_GT(fused, 0.0);
  // What a constant-parameter gyro model fitted to the truth leaves: 0.64-0.93 x the
  // magnetometer alone on such logs.
  EXPECT_LT(fused, 0.9 * alone);
}

}  // namespace
}  // namespace spinroll
