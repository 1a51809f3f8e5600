// Time as the sensors saw it: corrections on rows of their own, a delta-angle gyro, delays of
// either sign, a magnetometer calibrated already in another unit, and the bench's lagging
// gyro and accelerometers. Each against truth, on the paper's magnetometer scenario.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "estimation_helpers.hpp"

namespace spinroll {
namespace {

using io::Channel;

constexpr unsigned bit(Channel c) {
  return 1u << static_cast<unsigned>(c);
}
constexpr unsigned kMagBits = bit(Channel::mag_y) | bit(Channel::mag_z);

double rms_deg(const std::vector<io::LogRow>& log, const EstimatorSettings& settings = {}) {
  return test::error_stats(test::roll_errors(log, test::run_estimator(log, settings).est, 10.0))
      .rms_deg;
}

// The paper scenario with the logger `n` times as fast as the gyro: every sensor sampled on
// every tick, so a log can keep the gyro on some ticks and the magnetometer on others.
std::vector<io::LogRow> fine_paper_log(int n) {
  sim::Scenario s = test::load_scenario("paper-fig3-magnetometer.toml");
  s.rate_hz *= n;
  s.gyro.chain.rate_hz *= n;
  s.magnetometer.chain.rate_hz *= n;
  return test::simulate(s, s.seed);
}

// Keeps the gyro on the ticks k n and the magnetometer on the ticks k n + phase; the
// other ticks go.
std::vector<io::LogRow> interleave(const std::vector<io::LogRow>& fine, int n, int phase) {
  std::vector<io::LogRow> out;
  for (std::size_t i = 0; i < fine.size(); ++i) {
    io::LogRow r = fine[i];
    const auto k = static_cast<int>(i % static_cast<std::size_t>(n));
    if (k != 0) r.mask &= ~bit(Channel::gyro_x);
    if (k != phase) r.mask &= ~kMagBits;
    if (r.mask & (bit(Channel::gyro_x) | kMagBits)) out.push_back(r);
  }
  return out;
}

TEST(Timing, CorrectionsOnRowsOfTheirOwnAreAsGoodAsOnTheGyroRows) {
  // The target: the same data with the magnetometer on the gyro's rows and on rows
  // of its own at any phase give the same accuracy within 5 %.
  const int n = 4;
  const auto fine = fine_paper_log(n);
  const double on_gyro_rows = rms_deg(interleave(fine, n, 0));
  RecordProperty("on_gyro_rows_rms_deg", std::to_string(on_gyro_rows));
  for (const int phase : {1, 2, 3}) {
    const double own_rows = rms_deg(interleave(fine, n, phase));
    RecordProperty("phase_" + std::to_string(phase) + "_rms_deg", std::to_string(own_rows));
    EXPECT_LT(own_rows, 1.05 * on_gyro_rows) << "phase " << phase << "/" << n;
  }
}

// The gyro's sample replaced by the mean rate over the interval since the previous one (a
// delta-angle output), with the same errors and noise.
std::vector<io::LogRow> interval_mean_gyro(std::vector<io::LogRow> log) {
  for (std::size_t i = log.size(); i-- > 1;) {
    io::LogRow& r = log[i];
    const io::LogRow& p = log[i - 1];
    const double k = r[Channel::gyro_scale_error_true], b = r[Channel::gyro_bias_true];
    const double noise = r[Channel::gyro_x] - ((1.0 + k) * r[Channel::rate_true] + b);
    const double mean_rate = (r[Channel::roll_true] - p[Channel::roll_true]) / (r.t_s - p.t_s);
    r.set(Channel::gyro_x, (1.0 + k) * mean_rate + b + noise);
  }
  return log;
}

TEST(Timing, DeltaAngleGyroComesWithinTenPercentOfAnInstantaneousOne) {
  sim::Scenario s = test::load_scenario("paper-fig3-magnetometer.toml");
  const auto log = test::simulate(s, s.seed);
  const double instantaneous = rms_deg(log);
  const auto delta_angle = interval_mean_gyro(log);
  // Told: integrated exactly. Not told: the magnetometer appears to lead by half a sample,
  // which is the gyro lagging, measured and compensated.
  EstimatorSettings told;
  told.gyro.output = GyroSettings::Output::interval_mean;
  const double with_output = rms_deg(delta_angle, told);
  const auto untold = test::run_estimator(delta_angle);
  const double measured =
      test::error_stats(test::roll_errors(delta_angle, untold.est, 10.0)).rms_deg;
  RecordProperty("instantaneous_rms_deg", std::to_string(instantaneous));
  RecordProperty("interval_mean_told_rms_deg", std::to_string(with_output));
  RecordProperty("interval_mean_measured_rms_deg", std::to_string(measured));
  EXPECT_LT(with_output, 1.1 * instantaneous);
  EXPECT_LT(measured, 1.1 * instantaneous);
  EXPECT_EQ(untold.summary.tuning.gyro_delay_source, TuningSource::measured);
  EXPECT_NEAR(untold.summary.tuning.gyro_delay_s, 0.5e-3, 0.1e-3);
}

TEST(Timing, DelaysOfEitherSignAreMeasuredAndCompensated) {
  // A magnetometer 2 ms late, and a gyro 2 ms late (the magnetometer then leads it).
  sim::Scenario prompt = test::load_scenario("paper-fig3-magnetometer.toml");
  const double undelayed = rms_deg(test::simulate(prompt, prompt.seed));
  for (const double mag_delay : {2e-3, -2e-3}) {
    sim::Scenario s = prompt;
    if (mag_delay > 0.0)
      s.magnetometer.chain.latency_s = mag_delay;
    else
      s.gyro.chain.latency_s = -mag_delay;
    const auto log = test::simulate(s, s.seed);
    const auto run = test::run_estimator(log);
    const auto& t = run.summary.tuning;
    const double rms = test::error_stats(test::roll_errors(log, run.est, 10.0)).rms_deg;
    RecordProperty("relative_delay_" + std::to_string(mag_delay) + "_rms_deg", std::to_string(rms));
    EXPECT_NEAR(t.mag_delay_s - t.gyro_delay_s, mag_delay, 0.1e-3) << mag_delay;
    EXPECT_LT(rms, 1.1 * undelayed) << mag_delay;
  }
}

TEST(Timing, CalibratedMagnetometerInAnyUnit) {
  // `calibration = "none"`: calibrated already, here in uT (20 uT): the field strength
  // comes from the data and the adequacy is judged against it.
  sim::Scenario s = test::load_scenario("paper-fig3-magnetometer.toml");
  const auto log = test::simulate(s, s.seed);
  auto micro_tesla = log;
  for (auto& r : micro_tesla)
    if (r.has(Channel::mag_y)) {
      r.set(Channel::mag_y, 20.0 * r[Channel::mag_y]);
      r.set(Channel::mag_z, 20.0 * r[Channel::mag_z]);
    }
  EstimatorSettings none;
  none.magnetometer.calibration = MagnetometerSettings::Calibration::none;
  const auto run = test::run_estimator(micro_tesla, none);
  ASSERT_TRUE(run.summary.tuning.mag_usable);
  EXPECT_NEAR(run.summary.tuning.mag_field_strength, 20.0, 0.2);
  const double rms = test::error_stats(test::roll_errors(micro_tesla, run.est, 10.0)).rms_deg;
  EXPECT_LT(rms, 1.05 * rms_deg(log));
}

TEST(Timing, BenchGetsBetterWhenToldTheTruth) {
  // The bench's gyro and accelerometers lag behind 400 Hz anti-alias filters: measured
  // (the gyro against the light sensors' roll, the accelerometers against the filter's),
  // and the true accelerometer radius makes the roll better, not worse.
  sim::Scenario s = test::load_scenario("bench-7000-10000dps.toml");
  const auto log = test::simulate(s, s.seed);
  const auto run = test::run_estimator(log);
  const double lag = 1.0 / (2.0 * std::numbers::pi * 400.0);
  EXPECT_NEAR(run.summary.tuning.gyro_delay_s, lag, 0.1 * lag);
  const double without_radius = test::error_stats(test::roll_errors(log, run.est, 10.0)).rms_deg;
  EstimatorSettings radius;
  radius.geometry.accelerometer_radius_m = 0.01;
  const auto with = test::run_estimator(log, radius);
  EXPECT_NEAR(with.summary.tuning.acc_delay_s, lag, 0.1 * lag);
  const double with_radius = test::error_stats(test::roll_errors(log, with.est, 10.0)).rms_deg;
  RecordProperty("without_radius_rms_deg", std::to_string(without_radius));
  RecordProperty("with_radius_rms_deg", std::to_string(with_radius));
  EXPECT_LT(with_radius, without_radius);
}

}  // namespace
}  // namespace spinroll
