// The optical correction source: event timing against the truth, robustness to noise,
// occlusion and glare, the resolver's adequacy, and the paper's Fig. 4 scenario with
// Monte Carlo consistency.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <numbers>
#include <vector>

#include "estimation_helpers.hpp"
#include "spinroll/config/scenario_file.hpp"
#include "spinroll/core/angle.hpp"
#include "spinroll/core/circular_mean.hpp"
#include "spinroll/estimation/estimate_log.hpp"
#include "spinroll/sim/simulator.hpp"
#include "spinroll/sources/optical/model.hpp"

namespace spinroll {
namespace {

using io::Channel;
constexpr double kTwoPiD = 2.0 * std::numbers::pi;
constexpr double kDeg = 180.0 / std::numbers::pi;

using test::simulate;

sim::Scenario optical_scenario() {
  return test::load_scenario("paper-fig4-optical.toml");
}

struct OpticalRun {
  std::vector<EstimateRow> est;
  EstimateSummary summary;
};

OpticalRun estimate(const std::vector<io::LogRow>& log, const EstimatorSettings& settings = {}) {
  auto r = test::run_estimator(log, settings, /*has_magnetometer=*/false);
  return {std::move(r.est), r.summary};
}

/// Offset-removed roll error (RMS and max, deg) after `settle_s`.
std::pair<double, double> roll_error(const std::vector<io::LogRow>& log,
                                     const std::vector<EstimateRow>& est, double settle_s) {
  const auto e = test::error_stats(test::roll_errors(log, est, settle_s));
  return {e.rms_deg, e.max_deg};
}

// Event timing: the detector fed with the true roll finds each peak where the sensor
// looks at the source (roll + phi = beta), to within its own predicted sigma.
struct TimingCase {
  double rate_rad_s;
  double noise;
};

class EventTiming : public ::testing::TestWithParam<TimingCase> {};

TEST_P(EventTiming, PeaksAreFoundWithinTheirPredictedSigma) {
  const TimingCase tc = GetParam();
  sim::Scenario s = optical_scenario();
  s.duration_s = 20.0;
  s.torque.spin.kind = sim::TorqueProfile::Kind::constant;
  s.body.initial_rate_rad_s = tc.rate_rad_s;
  s.torque.spin.mean_n_m = tc.rate_rad_s * s.body.friction_n_m_s;
  s.light.noise_relative = tc.noise;
  s.light.source_angle_deg = 30.0;
  const auto log = simulate(s, 21);
  OpticalEventDetector det(OpticalSettings{}, tc.noise * s.light.amplitude);
  double sq = 0.0, predicted = 0.0;
  int valid = 0, total = 0;
  for (const auto& r : log) {
    const auto e = det.add(r[Channel::roll_true], r[Channel::light_1]);
    if (!e) continue;
    ++total;
    if (e->status != OpticalEventStatus::valid) continue;
    ++valid;
    // The true peak nearest the located one: roll = 30 deg (mod 2 pi), light_1 at phi = 0.
    const double err = wrap_pi(e->psi_peak - 30.0 / kDeg);
    sq += err * err;
    predicted += e->variance;
    // No false event: every valid one is within 5 of its own sigma of a true peak.
    ASSERT_LT(std::fabs(err), 5.0 * std::sqrt(e->variance)) << "t " << r.t_s;
  }
  const double revolutions = tc.rate_rad_s * s.duration_s / kTwoPiD;
  EXPECT_GT(valid, 0.95 * revolutions);  // one event per revolution, none lost
  EXPECT_LE(total, revolutions + 1);
  const double rms = std::sqrt(sq / valid);
  const double sigma = std::sqrt(predicted / valid);
  EXPECT_LT(rms, 1.3 * sigma);
  EXPECT_GT(rms, 0.7 * sigma);
  RecordProperty("timing_rms_us", std::to_string(rms / tc.rate_rad_s * 1e6));
}

INSTANTIATE_TEST_SUITE_P(RatesAndNoise, EventTiming,
                         ::testing::Values(TimingCase{50.0, 0.01}, TimingCase{150.0, 0.005},
                                           TimingCase{150.0, 0.01}, TimingCase{150.0, 0.05},
                                           TimingCase{175.0, 0.01}));

TEST(OpticalEvents, TimingAtThePaperRateIsThirtyMicroseconds) {
  // 150 rad/s, 1 kHz, 1 % noise: sigma ~ 0.01 / (0.5 sqrt(42 / 2)) = 4.4 mrad = 29 us.
  sim::Scenario s = optical_scenario();
  s.duration_s = 20.0;
  s.torque.spin.kind = sim::TorqueProfile::Kind::constant;
  const auto log = simulate(s, 5);
  OpticalEventDetector det(OpticalSettings{}, 0.01);
  double sq = 0.0;
  int n = 0;
  for (const auto& r : log) {
    const auto e = det.add(r[Channel::roll_true], r[Channel::light_1]);
    if (!e || e->status != OpticalEventStatus::valid) continue;
    const double err = wrap_pi(e->psi_peak);
    sq += err * err;
    ++n;
  }
  const double rms_us = std::sqrt(sq / n) / 150.0 * 1e6;
  RecordProperty("timing_rms_us_150", std::to_string(rms_us));
  EXPECT_LT(rms_us, 40.0);
}

TEST(OpticalResolver, AngleIsUnbiased) {
  // Noise-free sinusoids at a varying rate: once the trackers take whole revolutions, the
  // angle's mean error is far below a milliradian (sample-by-sample averages of the
  // signal lag it and biased the angle by about 1.5 mrad at 24 rev/s).
  OpticalResolver res(0.0, std::numbers::pi / 2);
  const double beta = 0.5;
  double angle = 0.0, sum = 0.0;
  int n = 0;
  for (int k = 0; k < 60000; ++k) {
    const double t = k * 1e-3;
    const double w = 150.0 + 21.0 * std::sin(2.0 * std::numbers::pi * 0.1 * t);
    angle += w * 1e-3;
    const double l1 = 0.6 + 0.5 * std::cos(angle - beta);
    const double l2 = 0.6 + 0.5 * std::cos(angle + std::numbers::pi / 2 - beta);
    const auto o = res.add(l1, l2, 1e-3 / 5.0, 0.0, 0.0);
    if (!o || t < 20.0) continue;
    sum += wrap_pi(o->theta + beta - angle);
    ++n;
  }
  ASSERT_GT(n, 30000);
  EXPECT_TRUE(res.adequate());
  EXPECT_LT(std::fabs(sum / n), 1e-4);
}

TEST(OpticalResolver, SinusoidsAreAdequatePulsesAreNot) {
  for (const auto response :
       {sim::LightModel::Response::sinusoid, sim::LightModel::Response::pulse}) {
    sim::Scenario s = optical_scenario();
    s.duration_s = 10.0;
    s.light.response = response;
    s.light.fov_deg = 60.0;
    const auto log = simulate(s, 3);
    OpticalResolver res(0.0, std::numbers::pi / 2);
    double sq = 0.0;
    int n = 0;
    for (const auto& r : log) {
      const auto o = res.add(r[Channel::light_1], r[Channel::light_2], 1e-3 / 5.0, 0.01, 0.01);
      if (!o || r.t_s < 5.0) continue;
      sq += std::pow(wrap_pi(o->theta - r[Channel::roll_true]), 2);
      ++n;
    }
    if (response == sim::LightModel::Response::sinusoid) {
      EXPECT_TRUE(res.adequate());
      EXPECT_LT(std::sqrt(sq / n), 0.025);  // the 2 % per-sample noise of the angle
    } else {
      EXPECT_FALSE(res.adequate()) << "radius error " << res.radius_rms_error();
    }
  }
}

struct Target {
  const char* name;
  bool two_sensors;
  const char* mode;  // "events" or "auto"
  double max_rms_deg;
};

class PaperOptical : public ::testing::TestWithParam<Target> {};

TEST_P(PaperOptical, MeetsTheAccuracyTargetAndConverges) {
  // The targets on paper-fig4-optical: one sensor's events 0.25 deg, both 0.1 deg
  // (offset-removed RMS after 10 s); bias and scale factor converge within 3.5 sigma.
  const Target tg = GetParam();
  const sim::Scenario s = optical_scenario();
  auto log = simulate(s, s.seed);
  if (!tg.two_sensors)
    for (auto& r : log) r.mask &= ~(1u << static_cast<unsigned>(Channel::light_2));
  EstimatorSettings settings;
  if (std::string(tg.mode) == "events") settings.optical.mode = OpticalSourceSettings::Mode::events;
  const OpticalRun run = estimate(log, settings);
  const auto [rms, mx] = roll_error(log, run.est, 10.0);
  RecordProperty("rms_deg", std::to_string(rms));
  RecordProperty("max_deg", std::to_string(mx));
  EXPECT_LT(rms, tg.max_rms_deg) << tg.name;
  const auto& P = run.summary.final_covariance;
  EXPECT_LT(std::fabs(run.summary.final_errors.bias_rad_s - s.gyro.bias_rad_s),
            3.5 * std::sqrt(P(2, 2)));
  EXPECT_LT(std::fabs(run.summary.final_errors.scale_error - s.gyro.scale_error),
            3.5 * std::sqrt(P(1, 1)));
  EXPECT_NEAR(run.summary.final_errors.scale_error, s.gyro.scale_error, 1e-3);
}

INSTANTIATE_TEST_SUITE_P(Fig4, PaperOptical,
                         ::testing::Values(Target{"one_sensor_events", false, "events", 0.25},
                                           Target{"two_sensor_events", true, "events", 0.1},
                                           Target{"two_sensors_auto", true, "auto", 0.1}),
                         [](const ::testing::TestParamInfo<Target>& p) {
                           return std::string(p.param.name);
                         });

TEST(OpticalRobustness, OcclusionAndGlareAreRiddenThrough) {
  sim::Scenario s = optical_scenario();
  s.duration_s = 40.0;
  s.light.occlusions = {{20.0, 21.0}};  // the source hidden for one second
  s.light.glare = {{30.0, 30.3, 0.8}};  // a burst of glare
  const auto log = simulate(s, 8);
  const OpticalRun run = estimate(log);
  const auto [rms, mx] = roll_error(log, run.est, 10.0);
  RecordProperty("rms_deg", std::to_string(rms));
  RecordProperty("max_deg", std::to_string(mx));
  EXPECT_LT(rms, 0.1);
  EXPECT_LT(mx, 0.5);
  EXPECT_GT(run.summary.counts.optical_rejected, 0u);  // the bad stretches were noticed
}

TEST(OpticalRobustness, FivePercentNoiseGivesNoFalseEventsAndStillConverges) {
  sim::Scenario s = optical_scenario();
  s.duration_s = 40.0;
  s.light.noise_relative = 0.05;
  const auto log = simulate(s, 9);
  EstimatorSettings settings;
  settings.optical.mode = OpticalSourceSettings::Mode::events;
  const OpticalRun run = estimate(log, settings);
  const auto [rms, mx] = roll_error(log, run.est, 10.0);
  EXPECT_LT(rms, 0.25);
  EXPECT_LT(mx, 1.0);
  // A few windows fail the consistency checks at this noise (and are dropped); none is
  // a false event (EventTiming checks every valid event against the truth at 5 %).
  EXPECT_LT(run.summary.counts.optical_rejected, run.summary.counts.optical_events / 100);
}

TEST(OpticalMonteCarlo, RollNeesOfTheOpticalOnlyFilter) {
  // 30 runs of 30 s; at instants 1 s apart after 10 s the ensemble mean of the roll NEES
  // (1 dof, offset removed per run: the optical roll is relative) is inside the 95 %
  // bounds of chi-square(30)/30 at 85 % of the instants or more.
  constexpr int kRuns = 30;
  sim::Scenario s = optical_scenario();
  s.duration_s = 30.0;
  std::vector<std::vector<double>> nees(kRuns);
  for (int i = 0; i < kRuns; ++i) {
    const auto log = simulate(s, 300 + static_cast<std::uint64_t>(i));
    const OpticalRun run = estimate(log);
    // The run's constant offset (the relative zero) from its second half.
    CircularMean mean;
    for (std::size_t k = run.est.size() / 2; k < run.est.size(); ++k)
      mean.add(wrap_pi(run.est[k].roll_rad - log[k][Channel::roll_true]));
    const double offset = mean.mean_rad();
    for (std::size_t k = 10000; k < run.est.size(); k += 1000) {
      const double e = wrap_pi(run.est[k].roll_rad - log[k][Channel::roll_true] - offset);
      nees[static_cast<std::size_t>(i)].push_back(e * e / std::pow(run.est[k].roll_sigma_rad, 2));
    }
  }
  const double k = kRuns;
  const auto bound = [k](double z) {
    const double a = 2.0 / (9.0 * k);
    return std::pow(1.0 - a + z * std::sqrt(a), 3);
  };
  const double lo = bound(-1.959964), hi = bound(1.959964);
  int inside = 0;
  double grand = 0;
  const std::size_t instants = nees[0].size();
  for (std::size_t t = 0; t < instants; ++t) {
    double m = 0;
    for (const auto& run : nees) m += run[t];
    m /= kRuns;
    grand += m;
    inside += (m > lo && m < hi) ? 1 : 0;
  }
  RecordProperty("optical_roll_nees_mean", std::to_string(grand / static_cast<double>(instants)));
  EXPECT_GE(inside, 0.85 * static_cast<double>(instants))
      << "mean NEES " << grand / static_cast<double>(instants);
}

}  // namespace
}  // namespace spinroll
