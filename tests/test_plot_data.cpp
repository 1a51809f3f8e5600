// Tests of the figure data behind `spinroll plot` (eval/plot_data.hpp): the min/max
// decimation keeps every extreme within its point budget, zoom windows keep full
// resolution, the derived curves (roll error, magnetometer roll) follow docs/formats.md
// section 1, and unreadable or invalid files give the right error kind.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "spinroll/core/angle.hpp"
#include "spinroll/eval/plot_data.hpp"

namespace spinroll::eval {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = 180.0 / kPi;

/// A fresh directory, removed with everything in it.
class Scratch {
 public:
  Scratch() {
    std::string templ = ::testing::TempDir();
    if (templ.empty() || templ.back() != '/') templ += '/';
    templ += "spinroll-plot-data-XXXXXX";
    std::vector<char> name(templ.begin(), templ.end());
    name.push_back('\0');
    if (::mkdtemp(name.data()) != nullptr) path_ = name.data();
    EXPECT_FALSE(path_.empty()) << "mkdtemp failed for " << templ;
  }
  ~Scratch() {
    std::error_code ec;
    if (!path_.empty()) std::filesystem::remove_all(path_, ec);
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;

  /// Writes `text` to a file in the directory and returns its path.
  std::string write(const std::string& name, const std::string& text) const {
    const std::string path = path_ + "/" + name;
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    EXPECT_TRUE(out.good()) << "cannot write " << path;
    return path;
  }
  [[nodiscard]] std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

/// A deterministic, noisy test curve with a few isolated spikes.
double wiggle(std::size_t i) {
  const double x = static_cast<double>(i);
  double v = std::sin(0.001 * x) + 0.3 * std::sin(0.37 * x) + 0.1 * std::sin(1.7 * x);
  if (i == 123457) v = 9.0;   // the global maximum, alone in its bin
  if (i == 777777) v = -7.5;  // the global minimum
  if (i == 500001) v = 4.0;   // a local spike
  return v;
}

void expect_time_ordered(const Series& s) {
  ASSERT_EQ(s.t_s.size(), s.value.size());
  for (std::size_t i = 1; i < s.size(); ++i)
    ASSERT_LT(s.t_s[i - 1], s.t_s[i]) << "at output point " << i;
}

bool contains_point(const Series& s, double t, double v) {
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.t_s[i] == t && s.value[i] == v) return true;
  return false;
}

// ---------------------------------------------------------------------------------------
// EnvelopeDecimator

TEST(EnvelopeDecimator, KeepsEveryBinsExtremesWithinTheBudget) {
  constexpr std::size_t kSamples = 1'000'000;
  constexpr std::size_t kBudget = 4000;
  const TimeWindow window{0.0, static_cast<double>(kSamples - 1) * 1e-3};
  EnvelopeDecimator d(window, kBudget);
  for (std::size_t i = 0; i < kSamples; ++i) d.add(static_cast<double>(i) * 1e-3, wiggle(i));
  const Series s = d.finish();

  EXPECT_LE(s.size(), kBudget);
  EXPECT_GE(s.size(), kBudget - 2);  // every bin holds many samples: two points each
  expect_time_ordered(s);
  // The global extremes and a local spike survive, at their exact times.
  EXPECT_TRUE(contains_point(s, 123457 * 1e-3, 9.0));
  EXPECT_TRUE(contains_point(s, 777777 * 1e-3, -7.5));
  EXPECT_TRUE(contains_point(s, 500001 * 1e-3, 4.0));
  EXPECT_EQ(*std::max_element(s.value.begin(), s.value.end()), 9.0);
  EXPECT_EQ(*std::min_element(s.value.begin(), s.value.end()), -7.5);

  // Brute force: every bin's smallest and largest sample are in the output, bin after bin
  // (max_points / 2 equal bins over the window).
  const std::size_t bins = kBudget / 2;
  const double bins_per_s = static_cast<double>(bins) / window.length_s();
  std::vector<double> lo(bins, HUGE_VAL), hi(bins, -HUGE_VAL);
  for (std::size_t i = 0; i < kSamples; ++i) {
    const double t = static_cast<double>(i) * 1e-3;
    const auto b = std::min(bins - 1, static_cast<std::size_t>((t - window.begin_s) * bins_per_s));
    lo[b] = std::min(lo[b], wiggle(i));
    hi[b] = std::max(hi[b], wiggle(i));
  }
  std::size_t k = 0;
  for (std::size_t b = 0; b < bins; ++b) {
    ASSERT_LT(k + 1, s.size());
    const double a = s.value[k], c = s.value[k + 1];
    EXPECT_EQ(std::min(a, c), lo[b]) << "bin " << b;
    EXPECT_EQ(std::max(a, c), hi[b]) << "bin " << b;
    k += 2;
  }
}

TEST(EnvelopeDecimator, ShortCurvesComeOutUnchanged) {
  EnvelopeDecimator d({0.0, 1.0}, 4000);
  Series in;
  for (int i = 0; i <= 1000; ++i) {
    const double t = i * 1e-3;
    in.t_s.push_back(t);
    in.value.push_back(std::cos(40.0 * t));
    d.add(t, in.value.back());
  }
  const Series out = d.finish();
  EXPECT_EQ(out.t_s, in.t_s);
  EXPECT_EQ(out.value, in.value);
}

TEST(EnvelopeDecimator, TwoEqualSamplesInABinAreBothKept) {
  EnvelopeDecimator d({0.0, 1.0}, 2);  // one bin
  d.add(0.25, 1.0);
  d.add(0.75, 1.0);
  const Series s = d.finish();
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s.t_s[0], 0.25);
  EXPECT_EQ(s.t_s[1], 0.75);
}

TEST(EnvelopeDecimator, DropsSamplesOutsideTheWindowAndStartsAgainAfterFinish) {
  EnvelopeDecimator d({1.0, 2.0}, 100);
  for (int i = 0; i <= 30; ++i) d.add(i * 0.1, static_cast<double>(i));
  const Series s = d.finish();
  ASSERT_FALSE(s.empty());
  for (const double t : s.t_s) {
    EXPECT_GE(t, 1.0);
    EXPECT_LE(t, 2.0);
  }
  EXPECT_EQ(s.value.front(), 10.0);
  EXPECT_EQ(s.value.back(), 20.0);
  EXPECT_TRUE(d.finish().empty());
}

TEST(EnvelopeDecimator, ZeroLengthWindow) {
  EnvelopeDecimator d({5.0, 5.0}, 10);
  d.add(4.0, 1.0);
  d.add(5.0, 2.0);
  const Series s = d.finish();
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s.t_s[0], 5.0);
  EXPECT_EQ(s.value[0], 2.0);
}

// ---------------------------------------------------------------------------------------
// default_zoom

TEST(DefaultZoom, RevolutionsAtTheRateFromTheStartOffset) {
  const TimeWindow run{0.0, 60.0};
  const TimeWindow z = default_zoom(run, 1.0, 150.0, 3.0);
  EXPECT_DOUBLE_EQ(z.begin_s, 1.0);
  EXPECT_NEAR(z.length_s(), 3.0 * 2.0 * kPi / 150.0, 1e-12);
}

TEST(DefaultZoom, FallbacksAndClamping) {
  EXPECT_NEAR(default_zoom({0.0, 60.0}, 1.0, std::nullopt, 3.0).length_s(), 0.1, 1e-12);
  EXPECT_NEAR(default_zoom({0.0, 60.0}, 1.0, 0.0, 3.0).length_s(), 0.1, 1e-12);
  // A run shorter than the start offset: from its start.
  const TimeWindow short_run = default_zoom({10.0, 10.5}, 1.0, 150.0, 3.0);
  EXPECT_DOUBLE_EQ(short_run.begin_s, 10.0);
  // A slow spin: the window ends with the run.
  const TimeWindow slow = default_zoom({0.0, 60.0}, 1.0, 0.01, 3.0);
  EXPECT_DOUBLE_EQ(slow.end_s, 60.0);
}

// ---------------------------------------------------------------------------------------
// Signals figure

/// A 1 kHz log: gyro_x with a spike, a unit field along reference +y seen by the
/// magnetometer at roll alpha = omega t, and an unknown column.
std::string signals_log(std::size_t rows, double omega_rad_s) {
  std::string s = "# test log\nt,gyro_x,mag_y,mag_z,rate_true,extra\n";
  char line[160];
  for (std::size_t i = 0; i < rows; ++i) {
    const double t = static_cast<double>(i) * 1e-3;
    const double alpha = omega_rad_s * t;
    const double gyro = i == rows / 3 ? 500.0 : omega_rad_s + 0.01 * std::sin(1.3 * t * 1e3);
    std::snprintf(line, sizeof line, "%.3f,%.9g,%.9g,%.9g,%.9g,1\n", t, gyro, std::cos(alpha),
                  -std::sin(alpha), omega_rad_s);
    s += line;
  }
  return s;
}

TEST(SignalsFigure, WholeRunWithinBudgetZoomAtFullResolution) {
  Scratch dir;
  const std::size_t rows = 100'000;
  const std::string log = dir.write("log.csv", signals_log(rows, 150.0));
  PlotOptions options;
  SignalsFigure f;
  const auto error = read_signals_figure(log, options, f);
  ASSERT_FALSE(error) << error->to_string();

  EXPECT_EQ(f.rows, rows);
  EXPECT_DOUBLE_EQ(f.run.begin_s, 0.0);
  EXPECT_DOUBLE_EQ(f.run.end_s, 99.999);
  ASSERT_TRUE(f.median_rate_rad_s);
  EXPECT_DOUBLE_EQ(*f.median_rate_rad_s, 150.0);  // from rate_true, not the spiky gyro
  EXPECT_EQ(f.unknown_columns, std::vector<std::string>{"extra"});

  EXPECT_LE(f.gyro_x_rad_s.size(), options.max_points);
  EXPECT_LE(f.rate_true_rad_s.size(), options.max_points);
  expect_time_ordered(f.gyro_x_rad_s);
  // The spike survives the decimation, at its time.
  const auto spike = std::max_element(f.gyro_x_rad_s.value.begin(), f.gyro_x_rad_s.value.end());
  ASSERT_NE(spike, f.gyro_x_rad_s.value.end());
  EXPECT_EQ(*spike, 500.0);
  EXPECT_NEAR(f.gyro_x_rad_s.t_s[static_cast<std::size_t>(spike - f.gyro_x_rad_s.value.begin())],
              static_cast<double>(rows / 3) * 1e-3, 1e-9);

  // Default zoom: 3 revolutions at 150 rad/s from 1 s, every sample in it.
  EXPECT_DOUBLE_EQ(f.zoom.begin_s, 1.0);
  EXPECT_NEAR(f.zoom.length_s(), 3.0 * 2.0 * kPi / 150.0, 1e-12);
  std::size_t in_zoom = 0;
  for (std::size_t i = 0; i < rows; ++i)
    if (f.zoom.contains(static_cast<double>(i) * 1e-3)) ++in_zoom;
  EXPECT_EQ(f.mag_y.size(), in_zoom);
  EXPECT_EQ(f.mag_z.size(), in_zoom);
  // Columns the log does not have stay empty.
  EXPECT_TRUE(f.mag_x.empty());
  EXPECT_TRUE(f.acc_y_m_s2.empty());
  EXPECT_TRUE(f.light_1.empty());
  EXPECT_TRUE(f.encoder_counts.empty());
}

TEST(SignalsFigure, GivenZoomWindow) {
  Scratch dir;
  const std::string log = dir.write("log.csv", signals_log(5000, 100.0));
  PlotOptions options;
  options.zoom = TimeWindow{2.0, 2.0095};
  SignalsFigure f;
  ASSERT_FALSE(read_signals_figure(log, options, f));
  ASSERT_EQ(f.mag_y.size(), 10u);  // 2.000 ... 2.009
  EXPECT_DOUBLE_EQ(f.mag_y.t_s.front(), 2.0);
  EXPECT_DOUBLE_EQ(f.mag_y.t_s.back(), 2.009);
}

TEST(SignalsFigure, MissingFileIsAnIoError) {
  Scratch dir;
  SignalsFigure f;
  const auto e = read_signals_figure(dir.file("no-such-log.csv"), PlotOptions{}, f);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, io::Error::Kind::io);
  EXPECT_NE(e->file.find("no-such-log.csv"), std::string::npos);
}

struct BadLog {
  const char* name;
  const char* text;
  std::size_t line;
  std::size_t column;
};

class SignalsFigureBadLog : public ::testing::TestWithParam<BadLog> {};

TEST_P(SignalsFigureBadLog, IsInvalidDataAtItsLocation) {
  const BadLog& c = GetParam();
  Scratch dir;
  const std::string log = dir.write("bad.csv", c.text);
  SignalsFigure f;
  const auto e = read_signals_figure(log, PlotOptions{}, f);
  ASSERT_TRUE(e) << c.name;
  EXPECT_EQ(e->kind, io::Error::Kind::data) << e->to_string();
  EXPECT_EQ(e->line, c.line) << e->to_string();
  EXPECT_EQ(e->column, c.column) << e->to_string();
}

INSTANTIATE_TEST_SUITE_P(
    Cases, SignalsFigureBadLog,
    ::testing::Values(BadLog{"not_a_number", "t,gyro_x\n0,1\n0.001,abc\n", 3, 2},
                      BadLog{"time_not_increasing", "# c\nt,gyro_x\n0,1\n0,2\n", 4, 1},
                      BadLog{"no_t_column", "gyro_x\n1\n", 1, 1},
                      BadLog{"no_rows", "t,gyro_x\n", 2, 1},
                      BadLog{"truncated_row", "t,gyro_x,mag_y\n0,1\n", 2, 3},
                      BadLog{"nothing_to_plot", "t,roll_true\n0,0\n1,1\n", 1, 0}),
    [](const ::testing::TestParamInfo<BadLog>& p) { return std::string(p.param.name); });

// ---------------------------------------------------------------------------------------
// Estimate figure

/// A 1 kHz log with truth (roll wrapping many times) and an estimate whose roll is off by
/// `error_rad`, so that the wrapped error is known; `sigma_rad` in every row.
struct EstimateFiles {
  std::string log, estimate;
};

EstimateFiles estimate_files(const Scratch& dir, std::size_t rows, double error_rad,
                             bool with_truth = true) {
  std::string log = with_truth ? "t,gyro_x,mag_y,mag_z,roll_true,gyro_bias_true,"
                                 "gyro_scale_error_true\n"
                               : "t,gyro_x,mag_y,mag_z\n";
  std::string est = "t,roll,roll_unwrapped,rate,gyro_bias,gyro_scale_error,roll_sigma\n";
  char line[200];
  for (std::size_t i = 0; i < rows; ++i) {
    const double t = static_cast<double>(i) * 1e-3;
    const double alpha = 100.0 * t;
    if (with_truth)
      std::snprintf(line, sizeof line, "%.3f,100,%.12g,%.12g,%.12g,0.01,-0.05\n", t,
                    std::cos(alpha), -std::sin(alpha), alpha);
    else
      std::snprintf(line, sizeof line, "%.3f,100,%.12g,%.12g\n", t, std::cos(alpha),
                    -std::sin(alpha));
    log += line;
    const double roll = alpha + error_rad;
    std::snprintf(line, sizeof line, "%.3f,%.12g,%.12g,100,%.6g,%.6g,0.002\n", t, wrap_pi(roll),
                  roll, 0.01 * (1.0 - std::exp(-t)), -0.05 * (1.0 - std::exp(-t)));
    est += line;
  }
  return {dir.write("log.csv", log), dir.write("est.csv", est)};
}

TEST(EstimateFigure, ErrorBandAndStatesAgainstTheTruth) {
  Scratch dir;
  const std::size_t rows = 30'000;  // 30 s
  const EstimateFiles files = estimate_files(dir, rows, 0.01);
  PlotOptions options;
  options.settle_s = 10.0;
  EstimateFigure f;
  const auto error = read_estimate_figure(files.estimate, files.log, "", options, f);
  ASSERT_FALSE(error) << error->to_string();

  EXPECT_TRUE(f.has_truth);
  EXPECT_FALSE(f.has_baseline);
  EXPECT_DOUBLE_EQ(f.settle_time_s, 10.0);
  // The error is 0.01 rad everywhere, across every wrap of the roll.
  ASSERT_FALSE(f.roll_error_deg.empty());
  EXPECT_LE(f.roll_error_deg.size(), options.max_points);
  for (const double e : f.roll_error_deg.value) EXPECT_NEAR(e, 0.01 * kDeg, 1e-6);
  EXPECT_EQ(f.error.samples, rows - 10'000);
  EXPECT_NEAR(f.error.rms_deg, 0.01 * kDeg, 1e-6);
  EXPECT_NEAR(f.error.max_abs_deg, 0.01 * kDeg, 1e-6);
  EXPECT_NEAR(f.roll_3sigma_max_deg, 3 * 0.002 * kDeg, 1e-9);
  EXPECT_LE(f.roll_3sigma_deg.size(), options.max_points);
  // Zoom from the settling time; the magnetometer roll equals the true roll there.
  EXPECT_DOUBLE_EQ(f.zoom.begin_s, 10.0);
  ASSERT_FALSE(f.roll_mag_deg.empty());
  ASSERT_EQ(f.roll_mag_deg.size(), f.roll_true_deg.size());
  for (std::size_t i = 0; i < f.roll_mag_deg.size(); ++i)
    EXPECT_NEAR(wrap_pi((f.roll_mag_deg.value[i] - f.roll_true_deg.value[i]) / kDeg), 0.0, 1e-9);
  EXPECT_EQ(f.roll_deg.size(), f.roll_true_deg.size());
  for (const double r : f.roll_deg.value) {
    EXPECT_GT(r, -180.0);
    EXPECT_LE(r, 180.0);
  }
  EXPECT_FALSE(f.gyro_bias_rad_s.empty());
  EXPECT_FALSE(f.gyro_bias_true_rad_s.empty());
  EXPECT_FALSE(f.gyro_scale_error.empty());
  EXPECT_FALSE(f.gyro_scale_error_true.empty());
}

TEST(EstimateFigure, BaselineIsScoredLikeTheEstimate) {
  Scratch dir;
  const EstimateFiles files = estimate_files(dir, 12'000, -0.02);
  // The same estimate as its own baseline: the same error.
  EstimateFigure f;
  PlotOptions options;
  ASSERT_FALSE(read_estimate_figure(files.estimate, files.log, files.estimate, options, f));
  EXPECT_TRUE(f.has_baseline);
  EXPECT_EQ(f.baseline_roll_error_deg.value, f.roll_error_deg.value);
  EXPECT_EQ(f.baseline_error.samples, f.error.samples);
  EXPECT_NEAR(f.baseline_error.rms_deg, 0.02 * kDeg, 1e-6);
}

TEST(EstimateFigure, WithoutTruthTheRestIsStillThere) {
  Scratch dir;
  const EstimateFiles files = estimate_files(dir, 3000, 0.0, false);
  EstimateFigure f;
  ASSERT_FALSE(read_estimate_figure(files.estimate, files.log, files.estimate, PlotOptions{}, f));
  EXPECT_FALSE(f.has_truth);
  EXPECT_FALSE(f.has_baseline);
  EXPECT_TRUE(f.roll_true_deg.empty());
  EXPECT_TRUE(f.roll_error_deg.empty());
  EXPECT_TRUE(f.baseline_roll_error_deg.empty());
  EXPECT_EQ(f.error.samples, 0u);
  EXPECT_FALSE(f.roll_deg.empty());
  EXPECT_FALSE(f.roll_mag_deg.empty());
  EXPECT_FALSE(f.gyro_bias_rad_s.empty());
}

TEST(EstimateFigure, HealthSpansFromTheHealthColumn) {
  // 30 s, coasting over 10-12 s, lost over 20-20.5 s, one inconsistent row at 25 s: each
  // comes out as one span of its state (the run in 1000 bins of 30 ms), ok nowhere.
  Scratch dir;
  std::string log = "t,gyro_x,mag_y,mag_z,roll_true\n";
  std::string est = "t,roll,roll_sigma,health\n";
  char line[160];
  for (int i = 0; i < 30'000; ++i) {
    const double t = i * 1e-3;
    std::snprintf(line, sizeof line, "%.3f,1,1,0,0\n", t);
    log += line;
    const char* h = (t >= 10.0 && t < 12.0)   ? "coasting"
                    : (t >= 20.0 && t < 20.5) ? "lost"
                    : (i == 25'000)           ? "inconsistent"
                                              : "ok";
    std::snprintf(line, sizeof line, "%.3f,0,0.01,%s\n", t, h);
    est += line;
  }
  EstimateFigure f;
  ASSERT_FALSE(read_estimate_figure(dir.write("est.csv", est), dir.write("log.csv", log), "",
                                    PlotOptions{}, f));
  ASSERT_EQ(f.unhealthy.size(), 3u);
  const double bin = f.run.length_s() / 1000.0;
  EXPECT_EQ(f.unhealthy[0].state, Health::coasting);
  EXPECT_NEAR(f.unhealthy[0].begin_s, 10.0, bin);
  EXPECT_NEAR(f.unhealthy[0].end_s, 12.0, bin);
  EXPECT_EQ(f.unhealthy[1].state, Health::lost);
  EXPECT_NEAR(f.unhealthy[1].begin_s, 20.0, bin);
  EXPECT_NEAR(f.unhealthy[1].end_s, 20.5, bin);
  EXPECT_EQ(f.unhealthy[2].state, Health::inconsistent);
  EXPECT_LE(f.unhealthy[2].begin_s, 25.0);
  EXPECT_GE(f.unhealthy[2].end_s, 25.0);
  // An estimate without the column has no spans.
  const EstimateFiles plain = estimate_files(dir, 3000, 0.0);
  ASSERT_FALSE(read_estimate_figure(plain.estimate, plain.log, "", PlotOptions{}, f));
  EXPECT_TRUE(f.unhealthy.empty());
}

TEST(EstimateFigure, MissingFilesAreIoErrors) {
  Scratch dir;
  const EstimateFiles files = estimate_files(dir, 100, 0.0);
  EstimateFigure f;
  auto e = read_estimate_figure(dir.file("none.csv"), files.log, "", PlotOptions{}, f);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, io::Error::Kind::io);
  e = read_estimate_figure(files.estimate, dir.file("none.csv"), "", PlotOptions{}, f);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, io::Error::Kind::io);
  e = read_estimate_figure(files.estimate, files.log, dir.file("none.csv"), PlotOptions{}, f);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, io::Error::Kind::io);
}

TEST(EstimateFigure, InvalidEstimatesAreDataErrors) {
  Scratch dir;
  const EstimateFiles files = estimate_files(dir, 100, 0.0);
  const auto expect_data_error = [&](const std::string& text, std::size_t line) {
    const std::string est = dir.write("bad-est.csv", text);
    EstimateFigure f;
    const auto e = read_estimate_figure(est, files.log, "", PlotOptions{}, f);
    ASSERT_TRUE(e) << text;
    EXPECT_EQ(e->kind, io::Error::Kind::data) << e->to_string();
    EXPECT_EQ(e->line, line) << e->to_string();
  };
  expect_data_error("t,rate\n0,1\n", 1);                // no roll column
  expect_data_error("t,roll\n", 2);                     // no rows
  expect_data_error("t,roll\n0,0.1\n0,0.2\n", 3);       // time not increasing
  expect_data_error("t,roll\n0,0.1\n0.001,\n", 3);      // empty roll
  expect_data_error("t,roll\n0,0.1\n0.001,x\n", 3);     // not a number
  expect_data_error("t,roll\n0,0.1\n0.0005,0.2\n", 3);  // no log row at that time
  // Values no estimate can hold (an evaluation would score them as perfect or as nothing).
  expect_data_error("t,roll\n0,0.1\n0.001,1e300\n", 3);                   // roll not in [-pi, pi]
  expect_data_error("t,roll\n0,0.1\n0.001,3.2\n", 3);                     // just outside
  expect_data_error("t,roll_unwrapped\n0,0.1\n0.001,-1e20\n", 3);         // beyond 2^62 turns
  expect_data_error("t,roll,roll_sigma\n0,0.1,0.01\n0.001,0.1,-1\n", 3);  // negative sigma
  expect_data_error("t,roll,health\n0,0.1,ok\n0.001,0.1,fine\n", 3);      // not a health word
  // The same rules for a baseline.
  const std::string bad = dir.write("bad-baseline.csv", "t,roll\n0,0.1\n0,0.2\n");
  EstimateFigure f;
  const auto e = read_estimate_figure(files.estimate, files.log, bad, PlotOptions{}, f);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, io::Error::Kind::data);
}

}  // namespace
}  // namespace spinroll::eval
