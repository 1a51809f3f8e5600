// Fault injection against truth: the simulator's faults ([[gyro.faults]], ...) do what
// docs/scenario.md says, and the estimator on the paper's magnetometer scenario with each
// fault stays as good outside the fault as on the same log without it, says at each row
// whether its roll can be trusted (the `health` column), and keeps a roll sigma that covers
// its error. Fixed seeds throughout.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "estimation_helpers.hpp"
#include "spinroll/config/scenario_file.hpp"
#include "spinroll/core/angle.hpp"
#include "spinroll/core/circular_mean.hpp"
#include "spinroll/estimation/estimate_log.hpp"
#include "spinroll/estimation/plausibility.hpp"
#include "spinroll/estimation/stream_estimator.hpp"
#include "spinroll/sim/simulator.hpp"

namespace spinroll {
namespace {

using io::Channel;
using Fault = sim::SensorFault;
constexpr double kDeg = 180.0 / kPi<double>;

sim::Scenario paper() {
  return test::load_scenario("paper-fig3-magnetometer.toml");
}
sim::Scenario paper_30s() {
  sim::Scenario s = paper();
  s.duration_s = 30.0;
  return s;
}
constexpr double kInfinity = std::numeric_limits<double>::infinity();

Fault fault(Fault::Sensor sensor, Fault::Kind kind, double start_s, double duration_s,
            double factor = 1.0) {
  Fault f;
  f.sensor = sensor;
  f.kind = kind;
  f.start_s = start_s;
  f.duration_s = duration_s;
  f.factor = factor;
  return f;
}

// ---------------------------------------------------------------------------------------
// The simulator's faults.

TEST(SimulatorFaults, AGapRemovesTheSensorsCellsInItsWindowOnly) {
  sim::Scenario s = paper();
  s.duration_s = 4.0;
  const auto clean = test::simulate(s, 3);
  s.faults.push_back(fault(Fault::Sensor::magnetometer, Fault::Kind::gap, 1.0, 0.5));
  const auto faulty = test::simulate(s, 3);
  // Every row keeps its gyro sample (the same rows), the magnetometer's are gone in the window.
  ASSERT_EQ(clean.size(), faulty.size());
  std::size_t removed = 0;
  for (std::size_t i = 0; i < clean.size(); ++i) {
    const double t = clean[i].t_s;
    EXPECT_EQ(clean[i][Channel::gyro_x], faulty[i][Channel::gyro_x]);
    EXPECT_EQ(clean[i][Channel::roll_true], faulty[i][Channel::roll_true]);
    const bool in = t >= 1.0 && t < 1.5;
    EXPECT_EQ(faulty[i].has(Channel::mag_y), !in) << "t = " << t;
    if (!in) {
      EXPECT_EQ(clean[i][Channel::mag_y], faulty[i][Channel::mag_y]);
    }
    removed += in ? 1 : 0;
  }
  EXPECT_EQ(removed, 500u);
}

TEST(SimulatorFaults, ARowLeftWithoutASensorCellIsNotWritten) {
  sim::Scenario s = paper();
  s.duration_s = 2.0;
  s.faults.push_back(fault(Fault::Sensor::gyro, Fault::Kind::gap, 0.5, 0.25));
  s.faults.push_back(fault(Fault::Sensor::magnetometer, Fault::Kind::gap, 0.5, 0.25));
  const auto rows = test::simulate(s, 3);
  EXPECT_EQ(rows.size(), 2001u - 250u);  // t = 0, 0.001, ..., 2 less the quarter second
  for (const auto& r : rows) EXPECT_FALSE(r.t_s >= 0.5 && r.t_s < 0.75) << r.t_s;
}

TEST(SimulatorFaults, StuckScaleInvertAndSwapChangeTheSamplesAsDocumented) {
  sim::Scenario s = paper();
  s.duration_s = 2.0;
  const auto clean = test::simulate(s, 5);
  s.faults = {fault(Fault::Sensor::gyro, Fault::Kind::stuck, 0.5, 0.5),
              fault(Fault::Sensor::gyro, Fault::Kind::scale, 1.0, 0.5, 57.29577951308232),
              fault(Fault::Sensor::magnetometer, Fault::Kind::invert, 0.5, 0.5),
              fault(Fault::Sensor::magnetometer, Fault::Kind::swap, 1.0, 0.5)};
  const auto f = test::simulate(s, 5);
  ASSERT_EQ(clean.size(), f.size());
  double held = 0.0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const double t = clean[i].t_s;
    const double g = clean[i][Channel::gyro_x], y = clean[i][Channel::mag_y],
                 z = clean[i][Channel::mag_z];
    if (t >= 0.5 && t < 1.0) {
      if (held == 0.0) held = g;
      EXPECT_EQ(f[i][Channel::gyro_x], held);
      EXPECT_EQ(f[i][Channel::mag_y], -y);
      EXPECT_EQ(f[i][Channel::mag_z], -z);
    } else if (t >= 1.0 && t < 1.5) {
      EXPECT_DOUBLE_EQ(f[i][Channel::gyro_x], 57.29577951308232 * g);
      EXPECT_EQ(f[i][Channel::mag_y], z);
      EXPECT_EQ(f[i][Channel::mag_z], y);
    } else {
      EXPECT_EQ(f[i][Channel::gyro_x], g);
      EXPECT_EQ(f[i][Channel::mag_y], y);
    }
  }
}

TEST(SimulatorFaults, AreReadFromTheScenarioFileAndChecked) {
  const std::string dir = ::testing::TempDir();
  const auto write = [&](const std::string& name, const std::string& text) {
    const std::string path = dir + "/" + name;
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs(text.c_str(), f);
    std::fclose(f);
    return path;
  };
  sim::Scenario s;
  const auto ok = write("faults-ok.toml",
                        "[magnetometer]\n"
                        "[[magnetometer.faults]]\nkind = \"gap\"\nstart_s = 30.0\n"
                        "duration_s = 1.0\n"
                        "[[gyro.faults]]\nkind = \"scale\"\nfactor = 57.3\n");
  ASSERT_FALSE(config::load_scenario(ok, s));
  ASSERT_EQ(s.faults.size(), 2u);
  EXPECT_EQ(s.faults[0].sensor, Fault::Sensor::gyro);  // read sensor by sensor
  EXPECT_EQ(s.faults[0].kind, Fault::Kind::scale);
  EXPECT_EQ(s.faults[0].factor, 57.3);
  EXPECT_TRUE(std::isinf(s.faults[0].duration_s));
  EXPECT_EQ(s.faults[1].sensor, Fault::Sensor::magnetometer);
  EXPECT_EQ(s.faults[1].start_s, 30.0);
  EXPECT_EQ(s.faults[1].duration_s, 1.0);

  const auto kind = write("faults-kind.toml", "[[gyro.faults]]\nkind = \"melted\"\n");
  const auto e1 = config::load_scenario(kind, s);
  ASSERT_TRUE(e1);
  EXPECT_EQ(e1->line, 2u);
  const auto swap = write("faults-swap.toml", "[[gyro.faults]]\nkind = \"swap\"\n");
  const auto e2 = config::load_scenario(swap, s);
  ASSERT_TRUE(e2);
  EXPECT_NE(e2->message.find("swap"), std::string::npos) << e2->message;
  const auto zero = write("faults-zero.toml", "[[light.faults]]\nduration_s = 0\n");
  EXPECT_TRUE(config::load_scenario(zero, s));
}

// ---------------------------------------------------------------------------------------
// The estimator against truth on faulty logs.

struct Windowed {
  double rms_deg{0};  // offset removed, over the rows outside every excluded window
  std::size_t rows{0};
};

// The offset-removed roll RMS over the gyro rows from `settle_s` on and outside
// [start, end) of every window.
Windowed rms_outside(const std::vector<io::LogRow>& log, const std::vector<EstimateRow>& est,
                     double settle_s, const std::vector<std::array<double, 2>>& windows) {
  std::vector<double> err;
  std::size_t j = 0;
  for (const auto& r : log) {
    if (!r.has(Channel::gyro_x)) continue;
    const auto& e = est[j++];
    bool out = r.t_s >= settle_s;
    for (const auto& w : windows) out = out && !(r.t_s >= w[0] && r.t_s < w[1]);
    if (out) err.push_back(wrap_pi(e.roll_rad - r[Channel::roll_true]));
  }
  CircularMean mean;
  for (const double x : err) mean.add(x);
  double sq = 0.0;
  for (const double x : err) sq += std::pow(wrap_pi(x - mean.mean_rad()), 2);
  return {std::sqrt(sq / static_cast<double>(std::max<std::size_t>(err.size(), 1))) * kDeg,
          err.size()};
}

struct FaultCase {
  const char* name;
  std::vector<Fault> faults;
};

class EstimatorFaults : public ::testing::TestWithParam<int> {};

std::vector<FaultCase> fault_cases() {
  using S = Fault::Sensor;
  using K = Fault::Kind;
  return {
      {"gyro silent 0.5 s at 30 s", {fault(S::gyro, K::gap, 30.0, 0.5)}},
      {"magnetometer silent 1 s three times",
       {fault(S::magnetometer, K::gap, 15.0, 1.0), fault(S::magnetometer, K::gap, 30.0, 1.0),
        fault(S::magnetometer, K::gap, 45.0, 1.0)}},
      {"magnetometer silent 3 s twice",
       {fault(S::magnetometer, K::gap, 20.0, 3.0), fault(S::magnetometer, K::gap, 40.0, 3.0)}},
      {"magnetometer silent 1 s early, at 2 s", {fault(S::magnetometer, K::gap, 2.0, 1.0)}},
      {"gyro silent 2 s at 20 s", {fault(S::gyro, K::gap, 20.0, 2.0)}},
  };
}

TEST(EstimatorFaults, OutsideEachFaultAsGoodAsWithoutItAndNotOkDuringIt) {
  const sim::Scenario clean_scenario = paper();
  const auto clean_log = test::simulate(clean_scenario, 11);
  const auto clean = test::run_estimator(clean_log);
  for (const FaultCase& c : fault_cases()) {
    SCOPED_TRACE(c.name);
    sim::Scenario s = clean_scenario;
    s.faults = c.faults;
    const auto log = test::simulate(s, 11);
    const auto run = test::run_estimator(log);
    ASSERT_EQ(run.est.size(),
              static_cast<std::size_t>(std::count_if(
                  log.begin(), log.end(), [](const auto& r) { return r.has(Channel::gyro_x); })));
    // Outside the faults (each with the second after it, in which the absolute source
    // takes the roll back), against the same windows of the clean log.
    std::vector<std::array<double, 2>> windows;
    for (const Fault& f : c.faults) windows.push_back({f.start_s, f.start_s + f.duration_s + 1.0});
    const Windowed with = rms_outside(log, run.est, 10.0, windows);
    const Windowed without = rms_outside(clean_log, clean.est, 10.0, windows);
    EXPECT_GT(with.rows, 30000u);
    EXPECT_LT(with.rms_deg, 1.25 * without.rms_deg)
        << "with the fault " << with.rms_deg << " deg, without " << without.rms_deg << " deg";
    // During each magnetometer gap (from 0.9 s into it, past the coasting limit) the
    // health is not ok. A gyro gap has no estimate rows; it is counted, and the roll
    // sigma covers the error after it (the test below).
    std::size_t gyro_gaps = 0;
    for (const Fault& f : c.faults) {
      if (f.sensor == Fault::Sensor::gyro) {
        ++gyro_gaps;
        continue;
      }
      std::size_t inside = 0, not_ok = 0;
      for (const auto& e : run.est) {
        const bool in = e.t_s >= f.start_s + 0.9 && e.t_s < f.start_s + f.duration_s;
        if (!in) continue;
        ++inside;
        not_ok += e.health != Health::ok ? 1 : 0;
      }
      EXPECT_GT(inside, 0u) << "at " << f.start_s;
      EXPECT_EQ(not_ok, inside) << "at " << f.start_s;
    }
    EXPECT_EQ(run.summary.counts.gyro_gaps, gyro_gaps);
    // And ok again once the magnetometer is back: most of the rows outside the windows.
    std::size_t ok_rows = 0, outside = 0;
    for (const auto& e : run.est) {
      bool out = e.t_s >= 10.0;
      for (const auto& w : windows) out = out && !(e.t_s >= w[0] && e.t_s < w[1]);
      if (!out) continue;
      ++outside;
      ok_rows += e.health == Health::ok ? 1 : 0;
    }
    EXPECT_GT(static_cast<double>(ok_rows), 0.99 * static_cast<double>(outside));
  }
}

TEST(EstimatorFaults, TheRollSigmaCoversTheErrorThroughAGyroGap) {
  // The rows right after a gyro gap: the error against truth within 3 sigma of each row
  // (one log, the gap where the spin rate changes fastest).
  sim::Scenario s = paper_30s();
  s.faults = {fault(Fault::Sensor::gyro, Fault::Kind::gap, 17.5, 1.0)};
  const auto log = test::simulate(s, 4);
  const auto run = test::run_estimator(log);
  std::size_t j = 0, checked = 0;
  for (const auto& r : log) {
    if (!r.has(Channel::gyro_x)) continue;
    const auto& e = run.est[j++];
    if (!(r.t_s >= 18.5 && r.t_s < 18.6)) continue;
    ++checked;
    const double err = std::fabs(wrap_pi(e.roll_rad - r[Channel::roll_true]));
    EXPECT_LT(err, 3.0 * e.roll_sigma_rad + 0.01) << "t = " << r.t_s;
  }
  EXPECT_GT(checked, 50u);
  EXPECT_EQ(run.summary.counts.gyro_gaps, 1u);
}

TEST(EstimatorFaults, AStuckGyroDoesNotEnterTheSurvey) {
  // A gyro that repeats one sample for a second at 30 s: the delay fit and the roll noise
  // against the gyro leave it out, so the run is tuned as on the clean log.
  sim::Scenario s = paper();
  const auto clean = test::run_estimator(test::simulate(s, 11));
  s.faults = {fault(Fault::Sensor::gyro, Fault::Kind::stuck, 30.0, 1.0)};
  const auto run = test::run_estimator(test::simulate(s, 11));
  EXPECT_EQ(run.summary.tuning.gyro_delay_s, clean.summary.tuning.gyro_delay_s);
  EXPECT_LT(run.summary.tuning.mag_variance_scale, 2.0 * clean.summary.tuning.mag_variance_scale);
}

TEST(EstimatorFaults, TheCleanLogIsOkAfterItsFirstCorrections) {
  const auto log = test::simulate(paper(), 11);
  const auto run = test::run_estimator(log);
  EXPECT_EQ(run.summary.counts.unhealthy_scored, 0u);
  EXPECT_EQ(run.summary.counts.gyro_gaps, 0u);
  EXPECT_EQ(run.est.back().health, Health::ok);
}

}  // namespace
}  // namespace spinroll

namespace spinroll {
namespace {

// The 99.9 % two-sided bounds of the mean of n chi-square(1) samples (Wilson-Hilferty).
std::pair<double, double> chi2_1_mean_bounds_999(double n) {
  const double a = 2.0 / (9.0 * n);
  const auto q = [a](double z) { return std::pow(1.0 - a + z * std::sqrt(a), 3); };
  return {q(-3.290527), q(3.290527)};
}

struct FaultyMonteCarlo {
  const char* name;
  std::vector<Fault> faults;
  std::vector<double> instants;  // where the roll NEES is taken: in and just after the fault
};

TEST(EstimatorFaults, MonteCarloRollNeesInsideItsBoundsOnFaultyLogs) {
  // 40 seeds of two faulty logs (the filter's gyro model matched to the constant truth, as
  // consistency needs): at each instant in and after the fault (from the first row after a
  // gyro gap, where one magnetometer sample has just taken the roll back), the mean over the seeds
  // of the roll NEES e^2 / sigma^2 lies inside the 99.9 % bounds of chi-square(40)/40. A roll sigma
  // that did not grow through the fault (coasting on the gyro, a gap of the gyro) would put the
  // NEES far above them.
  using S = Fault::Sensor;
  using K = Fault::Kind;
  const std::vector<FaultyMonteCarlo> cases = {
      {"magnetometer silent 4 s at 20 s",
       {fault(S::magnetometer, K::gap, 20.0, 4.0)},
       {20.5, 21.0, 22.0, 23.0, 23.9, 24.5, 26.0}},
      {"gyro silent 1 s at 20 s",
       {fault(S::gyro, K::gap, 20.0, 1.0)},
       {21.0, 21.002, 21.05, 21.1, 21.5, 22.0}},
  };
  constexpr int kRuns = 40;
  EstimatorSettings matched;
  matched.gyro.scale_rw = 0.0;
  matched.gyro.bias_rw_rad_s = 0.0;
  const auto [lo, hi] = chi2_1_mean_bounds_999(kRuns);
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    sim::Scenario s = paper_30s();
    s.faults = c.faults;
    std::vector<double> sum(c.instants.size(), 0.0);
    for (int seed = 1; seed <= kRuns; ++seed) {
      const auto log = test::simulate(s, static_cast<std::uint64_t>(seed));
      const auto run = test::run_estimator(log, matched);
      std::size_t j = 0, k = 0;
      for (const auto& r : log) {
        if (!r.has(Channel::gyro_x)) continue;
        const auto& e = run.est[j++];
        if (k < c.instants.size() && r.t_s >= c.instants[k] - 1e-9) {
          const double err = wrap_pi(e.roll_rad - r[Channel::roll_true]);
          sum[k] += err * err / (e.roll_sigma_rad * e.roll_sigma_rad);
          ++k;
        }
      }
      ASSERT_EQ(k, c.instants.size());
    }
    for (std::size_t k = 0; k < c.instants.size(); ++k) {
      const double mean = sum[k] / kRuns;
      EXPECT_GT(mean, lo) << "t = " << c.instants[k];
      EXPECT_LT(mean, hi) << "t = " << c.instants[k];
    }
  }
}

TEST(EstimatorFaults, UnitAndAxisMistakesAreNamedAndNoRowIsOk) {
  using S = Fault::Sensor;
  using K = Fault::Kind;
  struct Mistake {
    const char* name;
    Fault fault;
    const char* check;
  };
  const std::vector<Mistake> mistakes = {
      {"gyro in deg/s", fault(S::gyro, K::scale, 0.0, kInfinity, 57.29577951308232), "gyro_unit"},
      {"gyro of the other sign", fault(S::gyro, K::invert, 0.0, kInfinity), "gyro_sign"},
      {"magnetometer axes swapped", fault(S::magnetometer, K::swap, 0.0, kInfinity), "gyro_sign"},
      {"gyro at twice its rate", fault(S::gyro, K::scale, 0.0, kInfinity, 2.0), "gyro_scale"},
  };
  sim::Scenario s = paper();
  s.duration_s = 20.0;
  for (const auto& m : mistakes) {
    SCOPED_TRACE(m.name);
    s.faults = {m.fault};
    const auto run = test::run_estimator(test::simulate(s, 2));
    const auto warnings = plausibility_warnings(run.summary);
    bool named = false;
    for (const auto& w : warnings) named = named || w.check == m.check;
    EXPECT_TRUE(named) << "no '" << m.check << "' warning";
    EXPECT_EQ(run.summary.counts.health_rows[static_cast<std::size_t>(Health::ok)], 0u);
  }
  // The clean log: no warning at all.
  s.faults.clear();
  const auto clean = test::run_estimator(test::simulate(s, 2));
  EXPECT_TRUE(plausibility_warnings(clean.summary).empty());
}

TEST(EstimatorFaults, AStuckMagnetometerIsNotUsedAndTheRollCoasts) {
  sim::Scenario s = paper_30s();
  s.faults = {fault(Fault::Sensor::magnetometer, Fault::Kind::stuck, 20.0, 2.0)};
  const auto log = test::simulate(s, 6);
  const auto run = test::run_estimator(log);
  EXPECT_GT(run.summary.counts.mag_stuck, 1900u);
  // The first samples of the run are used (or rejected) before it counts as stuck.
  EXPECT_LE(run.summary.counts.mag_rejected, 4u);
  for (const auto& e : run.est)
    if (e.t_s >= 20.6 && e.t_s < 22.0) {
      EXPECT_EQ(e.health, Health::coasting) << e.t_s;
    }
  std::vector<std::array<double, 2>> windows = {{20.0, 23.0}};
  const auto clean_log = test::simulate(paper_30s(), 6);
  EXPECT_LT(
      rms_outside(log, run.est, 10.0, windows).rms_deg,
      1.25 * rms_outside(clean_log, test::run_estimator(clean_log).est, 10.0, windows).rms_deg);
}

}  // namespace
}  // namespace spinroll

namespace spinroll {
namespace {

EstimateSummary stream_run(const std::vector<io::LogRow>& log, std::vector<EstimateRow>& est,
                           const EstimatorSettings& settings = {}) {
  test::VectorSource src(log);
  test::CollectSink sink;
  EstimateSummary summary;
  EXPECT_FALSE(estimate_stream(src, settings, sink, summary));
  est = std::move(sink.rows);
  return summary;
}

TEST(EstimatorFaults, AStreamOfArrivalStampsIsRestampedAndEndsNearTheOfflineRun) {
  // A host that stamps samples on arrival (bursts 20-60 ms apart): `--stream`, configured
  // with the noise levels an offline run measured (as the README says), judges the stamps
  // over the first detect_s, rebuilds the instants as the rows come and ends within 10 % of
  // the offline run's RMS; nothing warns of arrival stamps, and the rows are ok.
  sim::Scenario host = test::load_scenario("timing/paper-host-arrival.toml");
  host.duration_s = 30.0;
  const std::vector<io::LogRow> log = test::simulate(host, 1);
  const test::EstimatorRun offline_run = test::run_estimator(log);
  EstimatorSettings configured;
  configured.gyro.noise_sigma_rad_s = offline_run.summary.tuning.gyro_sigma_rad_s;
  configured.magnetometer.noise_sigma = offline_run.summary.tuning.mag_sigma;
  std::vector<EstimateRow> est;
  const EstimateSummary s = stream_run(log, est, configured);
  EXPECT_FALSE(s.arrival_stamps_not_rebuilt);
  for (const auto& w : plausibility_warnings(s)) EXPECT_NE(w.check, "arrival_stamps");
  ASSERT_TRUE(s.restamp);
  EXPECT_TRUE(s.restamp->any_restamped());
  const double live = test::error_stats(test::roll_errors(log, est, 10.0)).rms_deg;
  const double offline = test::error_stats(test::roll_errors(log, offline_run.est, 10.0)).rms_deg;
  EXPECT_LT(live, 1.1 * offline) << "live " << live << " deg, offline " << offline << " deg";
  std::size_t ok = 0;
  for (const auto& e : est) ok += e.health == Health::ok;
  EXPECT_GT(ok, 9 * est.size() / 10);
}

TEST(EstimatorFaults, AStepByStepRunOnArrivalStampsSaysSoAndIsNeverOk) {
  // The step-by-step estimator (the Python Estimator) gives each row's estimate at once and
  // cannot rebuild instants: from the first seconds on every row is inconsistent and the
  // warning names timing.restamp; on sample instants it has neither.
  const auto run = [](const std::vector<io::LogRow>& log, std::vector<EstimateRow>& est) {
    StreamEstimator estimator{EstimatorSettings{}};
    EstimateRow out;
    est.clear();
    for (const auto& row : log)
      if (estimate_row(estimator, row, out)) est.push_back(out);
    return estimator.summary();
  };
  sim::Scenario host = test::load_scenario("timing/paper-host-arrival.toml");
  host.duration_s = 10.0;
  std::vector<EstimateRow> est;
  const EstimateSummary s = run(test::simulate(host, 1), est);
  EXPECT_TRUE(s.arrival_stamps_not_rebuilt);
  EXPECT_LT(s.arrival_stamps_found_t_s, 3.0);
  std::size_t after = 0;
  for (const auto& e : est)
    if (e.t_s > s.arrival_stamps_found_t_s) {
      ++after;
      EXPECT_NE(e.health, Health::ok) << e.t_s;
    }
  EXPECT_GT(after, 5000u);
  bool named = false;
  for (const auto& w : plausibility_warnings(s)) named = named || w.check == "arrival_stamps";
  EXPECT_TRUE(named);

  sim::Scenario regular = paper();
  regular.duration_s = 10.0;
  const EstimateSummary r = run(test::simulate(regular, 1), est);
  EXPECT_FALSE(r.arrival_stamps_not_rebuilt);
  for (const auto& w : plausibility_warnings(r)) EXPECT_NE(w.check, "arrival_stamps");
}

}  // namespace
}  // namespace spinroll

namespace spinroll {
namespace {

TEST(EstimatorFaults, AnAccelerometerMistakeIsNamedWhileTheMagnetometerHoldsTheRoll) {
  // Accelerometers written in g, or with their axes swapped, beside a good magnetometer:
  // their corrections are rejected and named by the warning, the magnetometer keeps the
  // roll, and the rows stay ok (one agreeing source holds the roll).
  using S = Fault::Sensor;
  using K = Fault::Kind;
  const std::vector<Fault> mistakes = {
      fault(S::accelerometer, K::scale, 0.0, kInfinity, 1.0 / 9.80665),
      fault(S::accelerometer, K::swap, 0.0, kInfinity)};
  sim::Scenario s = test::load_scenario("accelerometer-magnetometer.toml");
  s.duration_s = 30.0;
  EstimatorSettings settings;
  settings.geometry.accelerometer_radius_m = 0.01;
  for (const Fault& f : mistakes) {
    s.faults = {f};
    const auto log = test::simulate(s, 4);
    const auto run = test::run_estimator(log, settings);
    bool named = false;
    for (const auto& w : plausibility_warnings(run.summary))
      named = named || w.check == "acc_rejected";
    EXPECT_TRUE(named);
    const auto& c = run.summary.counts;
    EXPECT_GT(static_cast<double>(c.health_rows[static_cast<std::size_t>(Health::ok)]),
              0.99 * static_cast<double>(c.gyro_rows));
    EXPECT_LT(test::error_stats(test::roll_errors(log, run.est, 10.0)).rms_deg, 0.1);
  }
}

}  // namespace
}  // namespace spinroll
