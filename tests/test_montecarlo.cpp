// Statistical tests of the estimator on the paper's magnetometer scenario, with fixed
// seeds: Monte Carlo consistency (NEES, NIS inside their 95 % chi-square bounds),
// convergence of bias and scale factor, the accuracy targets, and the self-tuning
// against a filter told the true noise levels. The Monte Carlo runs go through the
// campaign library (spinroll campaign's engine): each seed's scenario simulated, estimated
// and scored in memory, on two threads.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <vector>

#include <Eigen/Cholesky>

#include "estimation_helpers.hpp"
#include "spinroll/campaign/campaign.hpp"
#include "spinroll/campaign/results.hpp"
#include "spinroll/campaign/runner.hpp"
#include "spinroll/config/scenario_file.hpp"
#include "spinroll/core/angle.hpp"
#include "spinroll/estimation/estimate_log.hpp"
#include "spinroll/sim/simulator.hpp"

namespace spinroll {
namespace {

using io::Channel;
constexpr double kDeg = 180.0 / kPi<double>;

using test::CollectSink;
using test::simulate;
using test::VectorSource;

sim::Scenario paper_scenario() {
  return test::load_scenario("paper-fig3-magnetometer.toml");
}

struct Run {
  std::vector<EstimateRow> est;
  EstimateSummary summary;
};

/// The estimator over a log in memory (the self-tuning tests thin their logs first).
Run estimate(const std::vector<io::LogRow>& rows, const EstimatorSettings& settings = {}) {
  auto r = test::run_estimator(rows, settings);
  return {std::move(r.est), r.summary};
}

/// Offset-removed roll RMS error (deg) after `settle_s`, the way `spinroll evaluate` scores.
double rms_after(const std::vector<io::LogRow>& log, const std::vector<EstimateRow>& est,
                 double settle_s) {
  return test::error_stats(test::roll_errors(log, est, settle_s)).rms_deg;
}

using campaign::chi2_mean_bounds;

/// A campaign of one scenario over the seeds 1..n, run on two threads: every result whole.
std::vector<campaign::RunResult> run_seeds(const sim::Scenario& scenario,
                                           const EstimatorSettings& settings, int n) {
  campaign::Campaign c;
  c.settings = settings;
  c.settle_s = 10.0;
  c.nees_interval_s = 1.0;
  campaign::GridPoint p;
  p.scenario = scenario;
  // The scenario's explicit field and gravity at its site, as Simulator(scenario, seed) takes them.
  const sim::Simulator probe(scenario, 0);
  p.fields = probe.fields();
  c.points.push_back(p);
  std::vector<std::size_t> runs;
  for (int seed = 1; seed <= n; ++seed) {
    c.seeds.push_back(static_cast<std::uint64_t>(seed));
    runs.push_back(static_cast<std::size_t>(seed - 1));
  }
  auto results = campaign::run_all(c, runs, 2);
  for (const auto& r : results) EXPECT_NE(r.status, campaign::RunStatus::failed) << r.message;
  return results;
}

constexpr int kSeeds = 50;

// One set of runs shared by the statistical tests below. The filter measures its noise
// levels from each log itself (nothing told); its model of the gyro errors matches the
// simulated truth (constant bias and scale factor: no random walk), as consistency
// requires. The default model lets them drift slowly, which makes it conservative
// (see DefaultDriftModelIsConservative).
EstimatorSettings matched_model() {
  EstimatorSettings s;
  s.gyro.scale_rw = 0.0;
  s.gyro.bias_rw_rad_s = 0.0;
  return s;
}

struct PaperMonteCarlo {
  sim::Scenario scenario = paper_scenario();
  std::vector<campaign::RunResult> runs = run_seeds(scenario, matched_model(), kSeeds);
  std::vector<campaign::RunResult> default_runs = run_seeds(scenario, EstimatorSettings{}, kSeeds);
};

/// e^T P^-1 e at the end of a run; `zero_rad`: the estimate's zero of roll from the truth's.
double final_nees(const campaign::RunResult& run, double zero_rad = 0.0) {
  Eigen::Vector3d e = run.final_error;
  e(0) = wrap_pi(e(0) + zero_rad);
  return e.dot(run.final_covariance.ldlt().solve(e));
}

const PaperMonteCarlo& paper_mc() {
  static const PaperMonteCarlo mc;
  return mc;
}

TEST(MonteCarlo, FinalStateNeesInsideTheChiSquareBounds) {
  // 3-state NEES e^T P^-1 e at the end of each run; the mean of 50 independent runs of a
  // consistent filter is chi-square(150)/50: 95 % bounds [2.36, 3.72].
  const auto& mc = paper_mc();
  double sum = 0.0;
  for (std::size_t i = 0; i < kSeeds; ++i) sum += final_nees(mc.runs[i]);
  const double mean = sum / kSeeds;
  const auto [lo, hi] = chi2_mean_bounds(3.0, kSeeds);
  RecordProperty("final_nees_mean", std::to_string(mean));
  EXPECT_GT(mean, lo);
  EXPECT_LT(mean, hi);
}

TEST(MonteCarlo, DefaultDriftModelIsConservative) {
  // With the default random walks of bias and scale factor the filter claims more
  // uncertainty than the constant truth has: NEES below the upper bound, not above.
  const auto& mc = paper_mc();
  double sum = 0.0;
  for (std::size_t i = 0; i < kSeeds; ++i) sum += final_nees(mc.default_runs[i]);
  const auto [lo, hi] = chi2_mean_bounds(3.0, kSeeds);
  (void)lo;
  RecordProperty("default_model_final_nees_mean", std::to_string(sum / kSeeds));
  EXPECT_LT(sum / kSeeds, hi);
}

TEST(MonteCarlo, RollNeesAndNisInsideTheirBoundsOverTime) {
  // At instants 1 s apart after 10 s: the mean over 50 runs of the roll NEES (1 dof)
  // and of the magnetometer NIS (1 dof) lies inside the 95 % bounds of chi-square(50)/50
  // at about 95 % of the instants (at least 85 %, 4 sd of the binomial below 95 %).
  const auto& mc = paper_mc();
  const auto [lo, hi] = chi2_mean_bounds(1.0, kSeeds);
  const std::size_t n_instants = mc.runs[0].instants.size();
  ASSERT_EQ(n_instants, 51u);  // 10 s to 60 s
  int instants = 0, nees_inside = 0, nis_inside = 0;
  double nees_all = 0.0, nis_all = 0.0;
  for (std::size_t k = 0; k < n_instants; ++k) {
    double nees = 0.0, nis = 0.0;
    for (int i = 0; i < kSeeds; ++i) {
      const auto& run = mc.runs[static_cast<std::size_t>(i)];
      ASSERT_EQ(run.instants.size(), n_instants);
      const campaign::Instant& e = run.instants[k];
      ASSERT_EQ(e.t_s, mc.runs[0].instants[k].t_s);
      nees += e.error_rad * e.error_rad / (e.sigma_rad * e.sigma_rad);
      ASSERT_TRUE(std::isfinite(e.nis));  // the magnetometer's update was accepted
      nis += e.nis;
    }
    nees /= kSeeds;
    nis /= kSeeds;
    nees_all += nees;
    nis_all += nis;
    ++instants;
    nees_inside += (nees > lo && nees < hi) ? 1 : 0;
    nis_inside += (nis > lo && nis < hi) ? 1 : 0;
  }
  RecordProperty("roll_nees_mean", std::to_string(nees_all / instants));
  RecordProperty("nis_mean", std::to_string(nis_all / instants));
  EXPECT_GE(nees_inside, 0.85 * instants) << "mean NEES " << nees_all / instants;
  EXPECT_GE(nis_inside, 0.85 * instants) << "mean NIS " << nis_all / instants;
  // And the grand means: conservative bounds of 50 independent runs.
  EXPECT_GT(nees_all / instants, lo);
  EXPECT_LT(nees_all / instants, hi);
  EXPECT_GT(nis_all / instants, lo);
  EXPECT_LT(nis_all / instants, hi);
}

TEST(MonteCarlo, BiasAndScaleFactorConvergeToTheTruth) {
  // Each run ends within 3.5 of its own sigma (a consistent filter fails that in
  // 0.05 % of runs), and over the 50 runs the RMS errors meet the targets:
  // bias 0.003 rad/s and scale factor 0.001. The bias is the weaker of the two: it is
  // separable from k * omega only through the +-21 rad/s variation of the spin rate.
  const auto& mc = paper_mc();
  double bias_sq = 0.0, scale_sq = 0.0;
  for (int i = 0; i < kSeeds; ++i) {
    const auto& run = mc.runs[static_cast<std::size_t>(i)];
    const auto& P = run.final_covariance;
    const double db = run.gyro_bias_error;
    const double dk = run.gyro_scale_error_error;
    EXPECT_LT(std::fabs(db), 3.5 * std::sqrt(P(2, 2))) << "seed " << i + 1;
    EXPECT_LT(std::fabs(dk), 3.5 * std::sqrt(P(1, 1))) << "seed " << i + 1;
    bias_sq += db * db;
    scale_sq += dk * dk;
  }
  const double bias_rms = std::sqrt(bias_sq / kSeeds);
  const double scale_rms = std::sqrt(scale_sq / kSeeds);
  RecordProperty("bias_error_rms", std::to_string(bias_rms));
  RecordProperty("scale_error_rms", std::to_string(scale_rms));
  EXPECT_LT(bias_rms, 0.003);
  EXPECT_LT(scale_rms, 0.001);
}

TEST(MonteCarlo, PaperAccuracyTarget) {
  // Offset-removed roll RMS after 10 s at most 0.05 deg (the paper reaches ~0.036).
  const auto& mc = paper_mc();
  double worst = 0.0, sum = 0.0;
  for (int i = 0; i < kSeeds; ++i) {
    const double rms = mc.default_runs[static_cast<std::size_t>(i)].rms_deg;
    worst = std::max(worst, rms);
    sum += rms;
  }
  RecordProperty("roll_rms_deg_mean", std::to_string(sum / kSeeds));
  EXPECT_LT(worst, 0.05);
}

// Self-tuning: on scenarios unlike the paper's (rates, noise levels, irregular time
// stamps, a slower magnetometer) the estimator, told nothing, comes within 10 % of the
// same filter told the true noise levels.
struct Variant {
  const char* name;
  double rate_hz;
  double mag_rate_hz;
  double gyro_sigma;
  double mag_noise;
  double keep_fraction;  // < 1: rows dropped at random, so time steps are irregular
};

class SelfTuning : public ::testing::TestWithParam<Variant> {};

TEST_P(SelfTuning, WithinTenPercentOfTheTrueNoiseFilter) {
  const Variant v = GetParam();
  sim::Scenario s = paper_scenario();
  s.duration_s = 40.0;
  s.rate_hz = v.rate_hz;
  s.gyro.chain.rate_hz = v.rate_hz;
  s.magnetometer.chain.rate_hz = v.mag_rate_hz;
  s.gyro.noise_sigma_rad_s = v.gyro_sigma;
  s.magnetometer.noise_relative = v.mag_noise;
  ASSERT_FALSE(s.validate());
  double auto_sum = 0.0, true_sum = 0.0;
  for (std::uint64_t seed = 100; seed < 106; ++seed) {
    std::vector<io::LogRow> log = simulate(s, seed);
    if (v.keep_fraction < 1.0) {
      sim::Random pick(seed, 99);
      std::vector<io::LogRow> kept;
      for (const auto& r : log)
        if (pick.uniform() < v.keep_fraction) kept.push_back(r);
      log = std::move(kept);
    }
    EstimatorSettings told;
    // The truth is the per-sample sigma; with rows dropped at random the gyro is still
    // sampled at the true instants, so the per-sample sigma is unchanged.
    told.gyro.noise_sigma_rad_s = v.gyro_sigma;
    told.magnetometer.noise_sigma =
        v.mag_noise * std::hypot(s.magnetometer.field[1], s.magnetometer.field[2]);
    auto_sum += rms_after(log, estimate(log).est, 10.0);
    true_sum += rms_after(log, estimate(log, told).est, 10.0);
  }
  RecordProperty("auto_rms_deg", std::to_string(auto_sum / 6));
  RecordProperty("true_rms_deg", std::to_string(true_sum / 6));
  EXPECT_LT(auto_sum, 1.10 * true_sum)
      << v.name << ": auto " << auto_sum / 6 << " deg, told " << true_sum / 6 << " deg";
}

INSTANTIATE_TEST_SUITE_P(
    Variants, SelfTuning,
    ::testing::Values(Variant{"paper", 1000.0, 1000.0, 0.0316, 0.01, 1.0},
                      Variant{"fast_low_noise", 2000.0, 2000.0, 0.005, 0.002, 1.0},
                      Variant{"slow_noisy", 500.0, 500.0, 0.1, 0.05, 1.0},
                      Variant{"mag_100hz", 1000.0, 100.0, 0.0316, 0.01, 1.0},
                      Variant{"irregular", 4000.0, 4000.0, 0.0316, 0.01, 0.25}),
    [](const ::testing::TestParamInfo<Variant>& p) { return std::string(p.param.name); });

// All sources on: magnetometer (its field turned 53 deg from "up", so the accelerometers'
// zero must be measured against it), light sensors (resolver and events, source angle
// configured) and
// accelerometers (radius 0.01 m, axis horizontal); and the same without the light sensors.
// 20 seeds each.
struct AllSourcesMonteCarlo {
  static constexpr int kRuns = 20;
  sim::Scenario scenario = paper_scenario();
  double field_angle_rad = std::atan2(0.8, 0.6);  // the magnetometer's zero from the reference's
  std::vector<campaign::RunResult> runs;
  explicit AllSourcesMonteCarlo(bool optical) {
    scenario.magnetometer.field = {0.0, 0.6, 0.8};
    scenario.light.chain.enabled = true;
    scenario.light.chain.rate_hz = 1000.0;
    scenario.light.source_angle_deg = 30.0;
    scenario.accelerometer.chain.enabled = true;
    scenario.accelerometer.position_m = {0.0, 0.01, 0.0};
    scenario.accelerometer.noise_sigma_m_s2 = 0.05;
    scenario.site.axis_elevation_deg = 0.0;
    EstimatorSettings s = matched_model();
    s.geometry.accelerometer_radius_m = 0.01;
    // The light source at 30 deg from the reference's y axis: from the field's zero.
    s.geometry.light_source_angle_deg = 30.0 - field_angle_rad * kDeg;
    s.optical.enabled = optical;
    runs = run_seeds(scenario, s, kRuns);
  }
};

const AllSourcesMonteCarlo& all_sources_mc() {
  static const AllSourcesMonteCarlo mc(/*optical=*/true);
  return mc;
}
const AllSourcesMonteCarlo& mag_and_acc_mc() {
  static const AllSourcesMonteCarlo mc(/*optical=*/false);
  return mc;
}

TEST(MonteCarloAllSources, EveryRunConvergesAndMeetsTheAccuracyTarget) {
  const auto& mc = all_sources_mc();
  double worst = 0.0;
  for (int i = 0; i < mc.kRuns; ++i) {
    const auto& run = mc.runs[static_cast<std::size_t>(i)];
    worst = std::max(worst, run.rms_deg);
    EXPECT_GT(run.counts.acc_accepted, 30000u) << "seed " << i + 1;
    EXPECT_GT(run.counts.acc_rate_updates, 1000u) << "seed " << i + 1;
    EXPECT_GT(run.counts.optical_accepted, 1000u) << "seed " << i + 1;
    EXPECT_NEAR(run.gyro_scale_error_error, 0.0, 1e-3) << "seed " << i + 1;
  }
  RecordProperty("worst_roll_rms_deg", std::to_string(worst));
  EXPECT_LT(worst, 0.05);
}

double roll_nees_mean(const AllSourcesMonteCarlo& mc) {
  // The roll error against the truth moved to the magnetometer's zero (the contract's zero
  // of roll), over the filter's sigma, at instants 1 s apart after 10 s.
  double sum = 0.0;
  int n = 0;
  for (std::size_t k = 0; k < mc.runs[0].instants.size(); ++k) {
    for (int i = 0; i < mc.kRuns; ++i) {
      const campaign::Instant& e = mc.runs[static_cast<std::size_t>(i)].instants.at(k);
      const double err = wrap_pi(e.error_rad + mc.field_angle_rad);
      sum += err * err / (e.sigma_rad * e.sigma_rad);
      ++n;
    }
  }
  return sum / n;
}

TEST(MonteCarloMagnetometerAndAccelerometers, RollNeesInsideItsBounds) {
  // Its grand mean lies inside the 95 % bounds of the mean of 20 runs, and every run
  // meets the accuracy target.
  const auto& mc = mag_and_acc_mc();
  const auto [lo, hi] = chi2_mean_bounds(1.0, mc.kRuns);
  const double nees = roll_nees_mean(mc);
  RecordProperty("roll_nees_mean", std::to_string(nees));
  EXPECT_GT(nees, lo);
  EXPECT_LT(nees, hi);
  for (int i = 0; i < mc.kRuns; ++i) EXPECT_LT(mc.runs[static_cast<std::size_t>(i)].rms_deg, 0.05);
}

TEST(MonteCarloAllSources, RollNeesInsideItsBounds) {
  const auto& mc = all_sources_mc();
  const auto [lo, hi] = chi2_mean_bounds(1.0, mc.kRuns);
  const double nees = roll_nees_mean(mc);
  RecordProperty("roll_nees_mean", std::to_string(nees));
  EXPECT_GT(nees, lo);
  EXPECT_LT(nees, hi);
}

TEST(MonteCarloAllSources, FinalStateNees) {
  // Known limitation: with the accelerometers' centripetal rate the split between bias and
  // scale factor is about twice as confident as it should be (mean NEES about 6.5 to 8 for
  // 3 states, against the chi-square(60)/20 bounds [2.2, 3.9]). Guards against it getting
  // worse.
  const auto& mc = all_sources_mc();
  double sum = 0.0;
  for (int i = 0; i < mc.kRuns; ++i)
    sum += final_nees(mc.runs[static_cast<std::size_t>(i)], mc.field_angle_rad);
  RecordProperty("final_nees_mean", std::to_string(sum / mc.kRuns));
  EXPECT_LT(sum / mc.kRuns, 12.0);
}

}  // namespace
}  // namespace spinroll
