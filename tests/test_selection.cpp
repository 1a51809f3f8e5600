// Selection among the correction sources: a source that fails its adequacy test is
// dropped (no correction from it in the `sources` column) and picked up again when it
// passes, while the others carry the roll.
#include <gtest/gtest.h>

#include <cmath>

#include "estimation_helpers.hpp"

namespace spinroll {
namespace {

using io::Channel;

/// The paper's magnetometer scenario with two light sensors as well.
sim::Scenario magnetometer_and_light() {
  sim::Scenario s = test::load_scenario("paper-fig3-magnetometer.toml");
  s.duration_s = 40.0;
  s.light.chain.enabled = true;
  s.light.chain.rate_hz = 1000.0;
  return s;
}

/// How many gyro rows in [t0, t1) had the correction `bit` applied, and how many rows there were.
std::pair<int, int> rows_with(const std::vector<io::LogRow>& log,
                              const std::vector<EstimateRow>& est, unsigned bit, double t0,
                              double t1) {
  int with = 0, all = 0;
  std::size_t j = 0;
  for (const auto& row : log) {
    if (!row.has(Channel::gyro_x)) continue;
    if (row.t_s >= t0 && row.t_s < t1) {
      ++all;
      if (est[j].sources & bit) ++with;
    }
    ++j;
  }
  return {with, all};
}

TEST(SourceSelection, HiddenLightIsDroppedAndPickedUpWhileTheMagnetometerCarriesTheRoll) {
  sim::Scenario s = magnetometer_and_light();
  s.light.occlusions = {{20.0, 25.0}};  // the source hidden for five seconds
  const auto log = test::simulate(s, 4);
  const auto run = test::run_estimator(log);
  const auto before = rows_with(log, run.est, io::kSourceOptical, 15.0, 20.0);
  const auto during = rows_with(log, run.est, io::kSourceOptical, 20.1, 24.9);
  const auto after = rows_with(log, run.est, io::kSourceOptical, 27.0, 32.0);
  const auto mag_during = rows_with(log, run.est, io::kSourceMagnetometer, 20.1, 24.9);
  EXPECT_GT(before.first, before.second / 2);  // the resolver, every light sample
  EXPECT_EQ(during.first, 0);                  // nothing from a hidden source
  EXPECT_GT(after.first, after.second / 2);    // back
  EXPECT_GT(mag_during.first, mag_during.second / 3);
  const auto e = test::error_stats(test::roll_errors(log, run.est, 10.0));
  RecordProperty("rms_deg", std::to_string(e.rms_deg));
  RecordProperty("max_deg", std::to_string(e.max_deg));
  EXPECT_LT(e.rms_deg, 0.05);
  EXPECT_LT(e.max_deg, 0.3);
}

TEST(SourceSelection, DisturbedMagnetometerIsDroppedAndPickedUpWhileTheLightCarriesTheRoll) {
  sim::Scenario s = magnetometer_and_light();
  sim::FieldDisturbance d;
  d.start_s = 20.0;
  d.end_s = 23.0;
  d.field = {0.0, 0.8, 0.8};  // a strong field nearby for three seconds
  s.magnetometer.disturbances = {d};
  const auto log = test::simulate(s, 4);
  const auto run = test::run_estimator(log);
  const auto during = rows_with(log, run.est, io::kSourceMagnetometer, 20.1, 22.9);
  const auto after = rows_with(log, run.est, io::kSourceMagnetometer, 25.0, 30.0);
  const auto light_during = rows_with(log, run.est, io::kSourceOptical, 20.1, 22.9);
  EXPECT_LT(during.first, during.second / 50);  // taken as disturbed, not used
  EXPECT_GT(after.first, after.second / 3);     // back (every other gyro row has a sample)
  EXPECT_GT(light_during.first, light_during.second / 2);
  EXPECT_GT(run.summary.counts.mag_disturbed, 2000u);
  // The roll stays within a few tenths of a degree throughout (magnetometer and light
  // together: about 0.04 deg RMS without the disturbance).
  const auto e = test::error_stats(test::roll_errors(log, run.est, 10.0));
  RecordProperty("rms_deg", std::to_string(e.rms_deg));
  RecordProperty("max_deg", std::to_string(e.max_deg));
  EXPECT_LT(e.rms_deg, 0.08);
  EXPECT_LT(e.max_deg, 0.3);
}

TEST(SourceSelection, APulsedLightFailsTheResolverAndTheEventsTakeOver) {
  sim::Scenario s = magnetometer_and_light();
  s.light.response = sim::LightModel::Response::pulse;
  s.light.pulse_width_deg = 15.0;
  const auto log = test::simulate(s, 4);
  const auto run = test::run_estimator(log);
  EXPECT_EQ(run.summary.counts.resolver_updates, 0u);
  EXPECT_GT(run.summary.counts.optical_accepted, 1500u);  // ~24 peaks/s of two sensors
  EXPECT_LT(test::error_stats(test::roll_errors(log, run.est, 10.0)).rms_deg, 0.05);
}

}  // namespace
}  // namespace spinroll
