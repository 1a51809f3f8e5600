// The offline smoother (estimate --smooth): its accuracy against the forward filter on
// the paper's magnetometer scenarios, its consistency (Monte Carlo roll NEES inside the
// chi-square bounds, fixed seeds), the last row equal to the forward filter's, and the
// command line's scratch and temporary files: none left after a failure or an interrupted run.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

#include "cli_helpers.hpp"
#include "estimation_helpers.hpp"
#include "spinroll/core/angle.hpp"
#include "spinroll/estimation/smoother.hpp"
#include "spinroll/eval/evaluate.hpp"
#include "spinroll/eval/plot_data.hpp"

namespace spinroll {
namespace {

using io::Channel;
using test::CollectSink;
using test::simulate;
using test::VectorSource;
using Mat3 = Eigen::Matrix3d;

/// Counts what the filter tells its observer.
class CountingObserver final : public RollFilterObserver<double> {
 public:
  void transition(const RollFilter<double>& f, const Mat3& F) override {
    ++transitions;
    last_F = F;
    last_P = f.covariance();
  }
  void updated(const RollFilter<double>& f) override {
    ++updates;
    last_P = f.covariance();
  }
  void restarted(const RollFilter<double>& f) override {
    ++restarts;
    last_P = f.covariance();
  }
  int transitions{0}, updates{0}, restarts{0};
  Mat3 last_F{Mat3::Zero()}, last_P{Mat3::Zero()};
};

TEST(FilterObserver, ToldOfEveryChangeOfTheState) {
  // The smoother's recorder relies on this: every prediction with its F, every accepted
  // update, every restart; nothing for a rejected update.
  RollFilter<double> f;
  CountingObserver o;
  f.set_observer(&o);
  f.initialise(0.0, {-0.05, 0.01}, 142.5);
  EXPECT_EQ(o.restarts, 1);
  f.predict(142.6, 0.001);
  EXPECT_EQ(o.transitions, 1);
  const double c = 1.0 / (1.0 - 0.05);
  const double rate = 0.5 * ((142.5 - 0.01) + (142.6 - 0.01)) * c;
  EXPECT_NEAR(o.last_F(0, 1), rate * c * 0.001, 1e-12);
  EXPECT_NEAR(o.last_F(0, 2), c * 0.001, 1e-15);
  EXPECT_EQ(o.last_F(1, 1), 1.0);
  EXPECT_EQ(o.last_P, f.covariance());
  EXPECT_TRUE(f.update_roll(f.roll() + 0.01, 1e-4, 5.0).accepted());
  EXPECT_EQ(o.updates, 1);
  EXPECT_EQ(o.last_P, f.covariance());
  EXPECT_FALSE(f.update_roll(f.roll() + 3.0, 1e-8, 5.0).accepted());  // gated
  EXPECT_EQ(o.updates, 1);
  f.reset_roll(1.0, 1e-4);
  EXPECT_EQ(o.restarts, 2);
  f.restore_errors({-0.05, 0.01}, Eigen::Matrix2d::Identity() * 1e-6);
  EXPECT_EQ(o.transitions, 2);
  Mat3 D = Mat3::Zero();
  D(0, 0) = 1.0;
  EXPECT_EQ(o.last_F, D);
  EXPECT_EQ(o.last_P, f.covariance());
  f.set_observer(nullptr);
  f.predict(142.6, 0.001);
  EXPECT_EQ(o.transitions, 2);
}

struct Smoothed {
  std::vector<EstimateRow> forward;
  std::vector<EstimateRow> smoothed;
  EstimateSummary summary;
  SmoothSummary smooth;
};

Smoothed run_both(const std::vector<io::LogRow>& log, const EstimatorSettings& settings = {}) {
  Smoothed r;
  r.forward = test::run_estimator(log, settings).est;
  VectorSource src(log);
  CollectSink sink;
  test::TempDir dir;
  SmoothOptions options;
  options.scratch_dir = dir.path();
  options.block_steps = 1000;  // many blocks: their joints are exercised
  const auto e = smooth_rows(src, settings, options, sink, r.summary, &r.smooth);
  EXPECT_FALSE(e) << (e ? e->to_string() : "");
  r.smoothed = std::move(sink.rows);
  EXPECT_TRUE(dir.entries().empty()) << "the scratch file has no name";
  return r;
}

double rms_after(const std::vector<io::LogRow>& log, const std::vector<EstimateRow>& est) {
  return test::error_stats(test::roll_errors(log, est, 10.0)).rms_deg;
}

std::vector<io::LogRow> scenario_log(const char* name) {
  const sim::Scenario s = test::load_scenario(name);
  return simulate(s, s.seed);
}

void expect_one_row_per_gyro_row(const std::vector<io::LogRow>& log, const Smoothed& r) {
  ASSERT_EQ(r.smoothed.size(), r.forward.size());
  for (std::size_t i = 0; i < r.forward.size(); ++i)
    ASSERT_EQ(r.smoothed[i].t_s, r.forward[i].t_s) << i;
  std::size_t gyro_rows = 0;
  for (const auto& row : log) gyro_rows += row.has(Channel::gyro_x) ? 1 : 0;
  EXPECT_EQ(r.smoothed.size(), gyro_rows);
}

TEST(Smoother, PaperMagnetometerScenarioAtMostThreeQuartersOfTheForwardRms) {
  // The optimal smoother of the paper's model gets about 0.68 x the forward filter's RMS.
  const auto log = scenario_log("paper-fig3-magnetometer.toml");
  const Smoothed r = run_both(log);
  expect_one_row_per_gyro_row(log, r);
  const double forward = rms_after(log, r.forward);
  const double smoothed = rms_after(log, r.smoothed);
  RecordProperty("forward_rms_deg", std::to_string(forward));
  RecordProperty("smoothed_rms_deg", std::to_string(smoothed));
  RecordProperty("ratio", std::to_string(smoothed / forward));
  EXPECT_LE(smoothed, 0.75 * forward)
      << "forward " << forward << " deg, smoothed " << smoothed << " deg";
  // The smoothed covariance is never above the forward one.
  EXPECT_LE(r.smooth.max_sigma_ratio, 1.0 + 1e-9);
  EXPECT_EQ(r.smooth.singular, 0u);
}

TEST(Smoother, RawMagnetometerScenarioAtMostThreeQuartersOfTheForwardRms) {
  // Calibrated on the first revolutions, refined as it goes; the optimal smoother gets
  // about 0.75 x.
  const auto log = scenario_log("raw-magnetometer.toml");
  const Smoothed r = run_both(log);
  expect_one_row_per_gyro_row(log, r);
  const double forward = rms_after(log, r.forward);
  const double smoothed = rms_after(log, r.smoothed);
  RecordProperty("forward_rms_deg", std::to_string(forward));
  RecordProperty("smoothed_rms_deg", std::to_string(smoothed));
  RecordProperty("ratio", std::to_string(smoothed / forward));
  EXPECT_LE(smoothed, 0.75 * forward)
      << "forward " << forward << " deg, smoothed " << smoothed << " deg";
}

class SmootherOnEveryScenario : public ::testing::TestWithParam<const char*> {};

TEST_P(SmootherOnEveryScenario, BetterThanTheForwardFilter) {
  // The other sources and fault rules: light sensors alone (resolver and events), a gyro
  // saturated for 18.6 s (its errors put back after: a transition of the error state), a
  // disturbed field. The smoother only consumes what the forward pass recorded; measured:
  // 0.62, 0.49 and 0.35 x the forward RMS.
  const auto log = scenario_log(GetParam());
  const Smoothed r = run_both(log);
  expect_one_row_per_gyro_row(log, r);
  const double forward = rms_after(log, r.forward);
  const double smoothed = rms_after(log, r.smoothed);
  RecordProperty("forward_rms_deg", std::to_string(forward));
  RecordProperty("smoothed_rms_deg", std::to_string(smoothed));
  EXPECT_LE(smoothed, 0.75 * forward)
      << "forward " << forward << " deg, smoothed " << smoothed << " deg";
  EXPECT_LE(r.smooth.max_sigma_ratio, 1.0 + 1e-9);
  EXPECT_EQ(r.smooth.singular, 0u);
}

INSTANTIATE_TEST_SUITE_P(Scenarios, SmootherOnEveryScenario,
                         ::testing::Values("paper-fig4-optical.toml", "gyro-saturation.toml",
                                           "magnetometer-disturbance.toml"),
                         [](const ::testing::TestParamInfo<const char*>& p) {
                           std::string name = p.param;
                           name = name.substr(0, name.find('.'));
                           for (char& c : name)
                             if (c == '-') c = '_';
                           return name;
                         });

TEST(Smoother, LastRowEqualsTheForwardFilters) {
  // Nothing comes after the last row: its smoothed state is the forward one, exactly.
  const auto log = scenario_log("paper-fig3-magnetometer.toml");
  const Smoothed r = run_both(log);
  ASSERT_FALSE(r.smoothed.empty());
  ASSERT_TRUE(log.back().has(Channel::gyro_x));
  const EstimateRow& f = r.forward.back();
  const EstimateRow& s = r.smoothed.back();
  EXPECT_EQ(s.t_s, f.t_s);
  EXPECT_EQ(s.roll_rad, f.roll_rad);
  EXPECT_EQ(s.roll_unwrapped_rad, f.roll_unwrapped_rad);
  EXPECT_EQ(s.rate_rad_s, f.rate_rad_s);
  EXPECT_EQ(s.gyro_bias_rad_s, f.gyro_bias_rad_s);
  EXPECT_EQ(s.gyro_scale_error, f.gyro_scale_error);
  EXPECT_EQ(s.roll_sigma_rad, f.roll_sigma_rad);
  EXPECT_EQ(s.sources, f.sources);
  // And before it the smoother did move the estimate.
  const std::size_t mid = r.smoothed.size() / 2;
  EXPECT_NE(r.smoothed[mid].roll_rad, r.forward[mid].roll_rad);
  EXPECT_LT(r.smoothed[mid].roll_sigma_rad, r.forward[mid].roll_sigma_rad);
}

TEST(Smoother, ARe_acquisitionIsABreak) {
  // The field turns by 120 degrees for good at 30 s (its strength unchanged): the gate
  // rejects the magnetometer for a second, then the filter re-acquires the roll from it.
  // The smoother does not smooth across that restart: just before it the smoothed state is
  // the forward one, exactly; after it the smoother works as before.
  auto log = simulate(test::load_scenario("paper-fig3-magnetometer.toml"), 5);
  const double turn = 120.0 * kPi<double> / 180.0;
  for (auto& row : log) {
    if (row.t_s < 30.0) continue;
    const double y = row[Channel::mag_y], z = row[Channel::mag_z];
    row.set(Channel::mag_y, std::cos(turn) * y - std::sin(turn) * z);
    row.set(Channel::mag_z, std::sin(turn) * y + std::cos(turn) * z);
  }
  // The simulated magnetometer has no delay: configured so (a delay fitted over a log whose
  // field turns is no measure of one).
  EstimatorSettings settings;
  settings.magnetometer.delay_s = 0.0;
  const Smoothed r = run_both(log, settings);
  ASSERT_EQ(r.summary.counts.reacquisitions, 1u);
  EXPECT_EQ(r.smooth.breaks, 2u);  // the start and the re-acquisition
  // The re-acquisition: the forward roll's jump.
  std::size_t k = 1;
  double jump = 0.0;
  for (std::size_t i = 1; i < r.forward.size(); ++i) {
    const double dt = r.forward[i].t_s - r.forward[i - 1].t_s;
    const double d = std::fabs(
        wrap_pi(r.forward[i].roll_rad - r.forward[i - 1].roll_rad - r.forward[i].rate_rad_s * dt));
    if (d > jump) jump = d, k = i;
  }
  ASSERT_GT(jump, 1.0);
  EXPECT_GT(r.forward[k].t_s, 30.5);
  EXPECT_LT(r.forward[k].t_s, 32.0);
  EXPECT_EQ(r.smoothed[k - 1].roll_unwrapped_rad, r.forward[k - 1].roll_unwrapped_rad);
  EXPECT_EQ(r.smoothed[k - 1].roll_sigma_rad, r.forward[k - 1].roll_sigma_rad);
  // Before the turn and well after the re-acquisition, the smoother beats the filter
  // (each span against the truth with its own zero: the re-acquired one is turned).
  const auto span_rms = [&](const std::vector<EstimateRow>& est, double t0, double t1) {
    std::vector<io::LogRow> l;
    std::vector<EstimateRow> e;
    for (std::size_t i = 0; i < log.size(); ++i)
      if (log[i].t_s >= t0 && log[i].t_s < t1) l.push_back(log[i]), e.push_back(est[i]);
    return test::error_stats(test::roll_errors(l, e, 0.0)).rms_deg;
  };
  EXPECT_LT(span_rms(r.smoothed, 10.0, 29.0), 0.8 * span_rms(r.forward, 10.0, 29.0));
  EXPECT_LT(span_rms(r.smoothed, 40.0, 59.0), 0.8 * span_rms(r.forward, 40.0, 59.0));
}

TEST(Smoother, TheSameWhateverTheBlockSize) {
  // The steps are read back in blocks; where the blocks join changes nothing.
  sim::Scenario s = test::load_scenario("paper-fig3-magnetometer.toml");
  s.duration_s = 12.0;
  const auto log = simulate(s, 3);
  std::vector<std::vector<EstimateRow>> results;
  for (const std::size_t block : {std::size_t{1}, std::size_t{777}, std::size_t{1} << 20}) {
    VectorSource src(log);
    CollectSink sink;
    test::TempDir dir;
    SmoothOptions options;
    options.scratch_dir = dir.path();
    options.block_steps = block;
    EstimateSummary summary;
    ASSERT_FALSE(smooth_rows(src, {}, options, sink, summary));
    results.push_back(std::move(sink.rows));
  }
  for (std::size_t k = 1; k < results.size(); ++k) {
    ASSERT_EQ(results[k].size(), results[0].size());
    for (std::size_t i = 0; i < results[0].size(); ++i) {
      ASSERT_EQ(results[k][i].roll_unwrapped_rad, results[0][i].roll_unwrapped_rad) << i;
      ASSERT_EQ(results[k][i].roll_sigma_rad, results[0][i].roll_sigma_rad) << i;
    }
  }
}

TEST(Smoother, OnlyTheFilterIsSmoothed) {
  const auto log = simulate(test::load_scenario("paper-fig3-magnetometer.toml"), 1);
  EstimatorSettings settings;
  settings.mode = EstimatorMode::gyro_only;
  VectorSource src(log);
  CollectSink sink;
  EstimateSummary summary;
  test::TempDir dir;
  SmoothOptions options;
  options.scratch_dir = dir.path();
  EXPECT_TRUE(smooth_rows(src, settings, options, sink, summary));
  EXPECT_TRUE(sink.rows.empty());
}

/// Two-sided 95 % bounds of the mean of n chi-square(dof) samples (Wilson-Hilferty).
std::pair<double, double> chi2_mean_bounds(double dof, double n) {
  const double a = 2.0 / (9.0 * dof * n);
  const auto q = [&](double z) { return dof * std::pow(1.0 - a + z * std::sqrt(a), 3); };
  return {q(-1.959964), q(1.959964)};
}

TEST(Smoother, MonteCarloRollNeesInsideTheChiSquareBounds) {
  // 50 runs of the paper's scenario (seeds 1-50), the filter's model matching the
  // simulated truth (constant bias and scale factor). At instants 1 s apart after 10 s,
  // the mean over the runs of the smoothed roll's NEES (1 dof) lies inside the 95 %
  // bounds of chi-square(50)/50 at about 95 % of the instants (at least 85 %), and the
  // grand mean inside them too.
  constexpr int kRuns = 50;
  const sim::Scenario scenario = test::load_scenario("paper-fig3-magnetometer.toml");
  EstimatorSettings matched;
  matched.gyro.scale_rw = 0.0;
  matched.gyro.bias_rw_rad_s = 0.0;
  std::vector<std::vector<double>> nees;  // [instant][run]
  std::vector<double> forward_nees;
  for (int seed = 1; seed <= kRuns; ++seed) {
    const auto log = simulate(scenario, static_cast<std::uint64_t>(seed));
    VectorSource src(log);
    CollectSink sink;
    EstimateSummary summary;
    test::TempDir dir;
    SmoothOptions options;
    options.scratch_dir = dir.path();
    ASSERT_FALSE(smooth_rows(src, matched, options, sink, summary));
    ASSERT_EQ(sink.rows.size(), log.size());
    std::size_t instant = 0;
    for (std::size_t k = 10000; k < log.size(); k += 1000, ++instant) {
      const EstimateRow& e = sink.rows[k];
      ASSERT_EQ(e.t_s, log[k].t_s);
      const double err = wrap_pi(e.roll_rad - log[k][Channel::roll_true]);
      if (nees.size() <= instant) nees.emplace_back();
      nees[instant].push_back(err * err / (e.roll_sigma_rad * e.roll_sigma_rad));
    }
  }
  const auto [lo, hi] = chi2_mean_bounds(1.0, kRuns);
  int inside = 0;
  double all = 0.0;
  for (const auto& at : nees) {
    ASSERT_EQ(at.size(), static_cast<std::size_t>(kRuns));
    double mean = 0.0;
    for (const double v : at) mean += v;
    mean /= kRuns;
    all += mean;
    inside += (mean > lo && mean < hi) ? 1 : 0;
  }
  const double instants = static_cast<double>(nees.size());
  RecordProperty("smoothed_roll_nees_mean", std::to_string(all / instants));
  RecordProperty("instants_inside", std::to_string(inside) + " of " + std::to_string(nees.size()));
  EXPECT_GE(inside, 0.85 * instants) << "mean NEES " << all / instants;
  EXPECT_GT(all / instants, lo);
  EXPECT_LT(all / instants, hi);
}

// --- the command line

std::string long_scenario(double duration_s) {
  std::string s = test::read_file(test::source_dir() + "/scenarios/paper-fig3-magnetometer.toml");
  const std::string key = "duration_s = 60.0";
  const auto at = s.find(key);
  EXPECT_NE(at, std::string::npos);
  if (at != std::string::npos)
    s.replace(at, key.size(), "duration_s = " + std::to_string(duration_s));
  return s;
}

TEST(CliSmooth, WritesTheSmoothedEstimate) {
  test::TempDir dir;
  test::write_file(dir.file("s.toml"), long_scenario(15.0));
  ASSERT_EQ(test::run_spinroll({"simulate", dir.file("s.toml"), "-o", dir.file("log.csv")}).status,
            0);
  const auto fwd = test::run_spinroll({"estimate", dir.file("log.csv"), "-o", dir.file("fwd.csv")});
  ASSERT_EQ(fwd.status, 0) << fwd;
  const auto r = test::run_spinroll(
      {"estimate", dir.file("log.csv"), "-o", dir.file("smooth.csv"), "--smooth", "-v"});
  ASSERT_EQ(r.status, 0) << r;
  EXPECT_NE(r.err.find("smoothed:"), std::string::npos) << r.err;
  const auto f = test::split_lines(test::read_file(dir.file("fwd.csv")));
  const auto s = test::split_lines(test::read_file(dir.file("smooth.csv")));
  ASSERT_EQ(s.size(), f.size());
  EXPECT_EQ(s.front(), f.front());  // the same header: the contract's estimate file
  EXPECT_EQ(s.back(), f.back());    // the last row the same, to the digit
  for (std::size_t i = 1; i < f.size(); ++i)
    ASSERT_EQ(test::split_cells(s[i])[0], test::split_cells(f[i])[0]) << "row " << i;
  EXPECT_NE(s[s.size() / 2], f[f.size() / 2]);
  EXPECT_EQ(dir.entries(),
            (std::vector<std::string>{"fwd.csv", "log.csv", "s.toml", "smooth.csv"}));
}

TEST(CliSmooth, NotWithABaselineOrDiagnostics) {
  test::TempDir dir;
  test::write_file(dir.file("log.csv"), "t,gyro_x\n0,1\n0.001,1\n");
  EXPECT_EQ(test::run_spinroll({"estimate", dir.file("log.csv"), "-o", dir.file("e.csv"),
                                "--smooth", "--baseline", "gyro"})
                .status,
            2);
  EXPECT_EQ(test::run_spinroll({"estimate", dir.file("log.csv"), "-o", dir.file("e.csv"),
                                "--smooth", "--diagnostics"})
                .status,
            2);
  EXPECT_FALSE(test::file_exists(dir.file("e.csv")));
}

TEST(CliSmooth, InvalidLogLeavesNothing) {
  test::TempDir dir;
  std::string log = "t,gyro_x,mag_y,mag_z\n";
  for (int i = 0; i < 3000; ++i) log += std::to_string(0.001 * i) + ",150,1,0\n";
  log += "3.0,abc,1,0\n";
  const std::string in = dir.file("log.csv");
  test::write_file(in, log);
  test::TempDir out;
  test::write_file(out.file("est.csv"), "existing\n");
  const auto r = test::run_spinroll({"estimate", in, "-o", out.file("est.csv"), "--smooth"});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_NE(r.err.find(":3002:"), std::string::npos) << r.err;
  EXPECT_EQ(out.entries(), std::vector<std::string>{"est.csv"});
  EXPECT_EQ(test::read_file(out.file("est.csv")), "existing\n");
}

TEST(CliSmooth, ReportAndFigureShowTheSmoothedFilterBesideTheForwardOne) {
  test::TempDir dir;
  test::write_file(dir.file("s.toml"), long_scenario(20.0));
  const std::string log = dir.file("log.csv");
  ASSERT_EQ(test::run_spinroll({"simulate", dir.file("s.toml"), "-o", log}).status, 0);
  const std::string fwd = dir.file("fwd.csv"), smooth = dir.file("smooth.csv");
  ASSERT_EQ(test::run_spinroll({"estimate", log, "-o", fwd}).status, 0);
  ASSERT_EQ(test::run_spinroll({"estimate", log, "-o", smooth, "--smooth"}).status, 0);
  eval::EvaluationOptions o;
  eval::Evaluation forward_score, smoothed_score;
  ASSERT_FALSE(eval::evaluate(fwd, log, o, forward_score));
  ASSERT_FALSE(eval::evaluate(smooth, log, o, smoothed_score));
  EXPECT_LT(smoothed_score.rms_deg, 0.8 * forward_score.rms_deg);

  // Fig. 7's data: the smoothed curves scored as evaluate scores them.
  eval::PlotOptions options;
  eval::ComplexFigure figure;
  ASSERT_FALSE(eval::read_complex_figure(fwd, std::string(), smooth, log, options, figure));
  EXPECT_FALSE(figure.magnetometer);
  ASSERT_TRUE(figure.smoothed);
  ASSERT_TRUE(figure.smoothed->truth);
  EXPECT_EQ(figure.smoothed->truth->samples, smoothed_score.samples);
  EXPECT_NEAR(figure.smoothed->truth->rms_deg, smoothed_score.rms_deg, 1e-6);
  EXPECT_NEAR(figure.complex.truth->rms_deg, forward_score.rms_deg, 1e-6);
  EXPECT_FALSE(figure.smoothed->roll_deg.empty());

  // The report: a row of the metrics table with the same score, the figures as without.
  const std::string out = dir.file("report");
  const auto r = test::run_spinroll({"report", log, "-o", out, "--smooth"});
  ASSERT_EQ(r.status, 0) << r;
  const std::string html = test::read_file(out + "/report.html");
  char rms[32];
  std::snprintf(rms, sizeof rms, "%.4f", smoothed_score.rms_deg);
  EXPECT_NE(
      html.find(
          std::string("<tr data-source=\"smoothed\"><th scope=\"row\">full filter, smoothed</th>"
                      "<td class=\"num\">") +
          rms + "</td>"),
      std::string::npos);
  EXPECT_NE(html.find("--smooth"), std::string::npos);  // the command line shown
  EXPECT_TRUE(test::file_exists(out + "/log-complex.png"));
  // plot complex draws it too.
  const auto fig = test::run_spinroll(
      {"plot", "complex", fwd, "--truth", log, "--smoothed", smooth, "-o", dir.file("fig7.png")});
  ASSERT_EQ(fig.status, 0) << fig;
  EXPECT_TRUE(test::file_exists(dir.file("fig7.png")));
  // Without --smooth, no such row.
  const auto plain = test::run_spinroll({"report", log, "-o", dir.file("plain")});
  ASSERT_EQ(plain.status, 0) << plain;
  EXPECT_EQ(test::read_file(dir.file("plain") + "/report.html").find("data-source=\"smoothed\""),
            std::string::npos);
}

/// Starts `spinroll args...` (output discarded) and returns its pid.
pid_t start_spinroll(const std::vector<std::string>& args) {
  std::vector<std::string> full{test::spinroll_binary()};
  full.insert(full.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : full) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int null_fd = ::open("/dev/null", O_RDWR);
    ::dup2(null_fd, STDIN_FILENO);
    ::dup2(null_fd, STDOUT_FILENO);
    ::dup2(null_fd, STDERR_FILENO);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

int wait_status(pid_t pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

TEST(CliSmooth, InterruptedRunLeavesNoTemporaryFile) {
  // A ten-minute log (600,000 rows) takes the smoother over a second: SIGTERM and SIGINT
  // arrive while it runs, at several moments (forward pass, backward pass), and each time
  // the output directory is left as it was: empty.
  test::TempDir dir;
  test::write_file(dir.file("s.toml"), long_scenario(600.0));
  ASSERT_EQ(test::run_spinroll({"simulate", dir.file("s.toml"), "-o", dir.file("log.csv")}).status,
            0);
  const auto t0 = std::chrono::steady_clock::now();
  const auto full =
      test::run_spinroll({"estimate", dir.file("log.csv"), "-o", dir.file("full.csv"), "--smooth"});
  ASSERT_EQ(full.status, 0) << full;
  const double run_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  RecordProperty("smoothed_run_s", std::to_string(run_s));
  int interrupted = 0;
  for (const double fraction : {0.2, 0.5, 0.8}) {
    for (const int sig : {SIGTERM, SIGINT}) {
      test::TempDir out;
      const pid_t pid =
          start_spinroll({"estimate", dir.file("log.csv"), "-o", out.file("est.csv"), "--smooth"});
      ASSERT_GT(pid, 0);
      std::this_thread::sleep_for(std::chrono::duration<double>(fraction * run_s));
      ::kill(pid, sig);
      const int status = wait_status(pid);
      if (status == 128 + sig) {
        ++interrupted;
        EXPECT_TRUE(out.entries().empty()) << "left behind: " << out.entries().front();
      } else {
        EXPECT_EQ(status, 0) << "neither interrupted nor finished";
        EXPECT_EQ(out.entries(), std::vector<std::string>{"est.csv"});
      }
    }
  }
  EXPECT_GE(interrupted, 4) << "too few runs were interrupted while running";
}

}  // namespace
}  // namespace spinroll
