// The estimator in single precision (estimator.scalar = "float", BasicRollEstimator<float>)
// against the double one on every built-in scenario: the same tuning, the same sources, the
// filter and every per-sample step in float. Float's resolution of an angle is 2e-7 rad; its
// roll must stay with the double run's to a tenth of the run's own error, score as well
// against the truth, report the same uncertainty and accept the same updates.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "estimation_helpers.hpp"

namespace spinroll {
namespace {

struct FloatCase {
  const char* scenario;
  std::uint64_t seed;
  double settle_s;
};

class FloatEstimator : public ::testing::TestWithParam<FloatCase> {};

TEST_P(FloatEstimator, StaysWithTheDoubleRun) {
  const FloatCase& c = GetParam();
  const auto log = test::simulate(test::load_scenario(c.scenario), c.seed);
  EstimatorSettings s;
  const auto d = test::run_estimator(log, s);
  s.scalar = EstimatorScalar::single_precision;
  const auto f = test::run_estimator(log, s);
  ASSERT_EQ(f.est.size(), d.est.size());
  ASSERT_FALSE(d.est.empty());

  const double t_settle = d.est.front().t_s + c.settle_s;
  double max_diff = 0.0, sigma_diff = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < d.est.size(); ++i) {
    ASSERT_EQ(f.est[i].t_s, d.est[i].t_s);
    if (d.est[i].t_s < t_settle) continue;
    max_diff = std::max(max_diff, std::fabs(wrap_pi(f.est[i].roll_rad - d.est[i].roll_rad)));
    sigma_diff += std::fabs(f.est[i].roll_sigma_rad / d.est[i].roll_sigma_rad - 1.0);
    ++n;
  }
  sigma_diff /= static_cast<double>(std::max<std::size_t>(n, 1));
  const auto ed = test::error_stats(test::roll_errors(log, d.est, c.settle_s));
  const auto ef = test::error_stats(test::roll_errors(log, f.est, c.settle_s));
  RecordProperty("max_roll_difference_rad", std::to_string(max_diff));
  RecordProperty("rms_error_deg_double", std::to_string(ed.rms_deg));
  RecordProperty("rms_error_deg_float", std::to_string(ef.rms_deg));
  RecordProperty("mean_sigma_difference", std::to_string(sigma_diff));

  EXPECT_GT(max_diff, 0.0);  // the float run is its own
  EXPECT_LT(max_diff, 0.1 * ed.rms_deg * kPi<double> / 180.0);
  // As good against the truth: float's rounding is far below the filter's error.
  EXPECT_LT(ef.rms_deg, 1.05 * ed.rms_deg + 1e-4);
  // The same uncertainty to 1 % on the mean, which moves the roll's NEES by 2 %: a row's
  // sigma may differ more where an optical event's update lands a row apart, and the
  // events' variances come from the detector's sums in float (optical-pulse: 0.13 %).
  EXPECT_LT(sigma_diff, 1e-2);
  // The same decisions: the sources' updates accepted alike (to a few in a thousand).
  const auto near = [](std::uint64_t a, std::uint64_t b) {
    return std::fabs(static_cast<double>(a) - static_cast<double>(b)) <=
           2.0 + 5e-3 * static_cast<double>(std::max(a, b));
  };
  EXPECT_TRUE(near(f.summary.counts.mag_accepted, d.summary.counts.mag_accepted));
  EXPECT_TRUE(near(f.summary.counts.optical_accepted, d.summary.counts.optical_accepted));
  EXPECT_TRUE(near(f.summary.counts.acc_accepted, d.summary.counts.acc_accepted));
}

INSTANTIATE_TEST_SUITE_P(BuiltInScenarios, FloatEstimator,
                         ::testing::Values(FloatCase{"paper-fig3-magnetometer.toml", 1, 5.0},
                                           FloatCase{"paper-fig4-optical.toml", 2, 5.0},
                                           FloatCase{"optical-pulse.toml", 3, 5.0},
                                           FloatCase{"accelerometer-magnetometer.toml", 4, 5.0},
                                           FloatCase{"gyro-saturation.toml", 5, 5.0},
                                           FloatCase{"magnetometer-disturbance.toml", 6, 5.0},
                                           FloatCase{"raw-magnetometer.toml", 7, 5.0},
                                           FloatCase{"bench-7000-10000dps.toml", 8, 5.0},
                                           FloatCase{"consumer-imu-hand.toml", 9, 5.0}),
                         [](const ::testing::TestParamInfo<FloatCase>& i) {
                           std::string n = i.param.scenario;
                           n = n.substr(0, n.find('.'));
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });

TEST(FloatEstimator, TheBaselinesFollowTheirDoubleRuns) {
  auto sc = test::load_scenario("paper-fig3-magnetometer.toml");
  sc.duration_s = 20.0;
  const auto log = test::simulate(sc, 1);
  for (const EstimatorMode mode : {EstimatorMode::gyro_only, EstimatorMode::magnetometer_only}) {
    EstimatorSettings s;
    s.mode = mode;
    const auto d = test::run_estimator(log, s);
    s.scalar = EstimatorScalar::single_precision;
    const auto f = test::run_estimator(log, s);
    ASSERT_EQ(f.est.size(), d.est.size());
    double max_diff = 0.0;
    for (std::size_t i = 0; i < d.est.size(); ++i)
      max_diff = std::max(max_diff, std::fabs(wrap_pi(f.est[i].roll_rad - d.est[i].roll_rad)));
    // The magnetometer's roll of a sample in float: 1e-7 rad. The gyro integrated over
    // 20,000 rows, each rounded to float's 2.4e-7 rad near pi: a random walk of ~2e-5 rad
    // (5.8e-5 measured), far under the drift the baseline shows (degrees).
    RecordProperty(mode == EstimatorMode::gyro_only ? "gyro_only_max_rad" : "mag_only_max_rad",
                   std::to_string(max_diff));
    EXPECT_GT(max_diff, 0.0) << static_cast<int>(mode);  // the float run is its own
    EXPECT_LT(max_diff, mode == EstimatorMode::magnetometer_only ? 1e-5 : 5e-4)
        << static_cast<int>(mode);
    EXPECT_EQ(f.summary.counts.mag_samples, d.summary.counts.mag_samples);
    EXPECT_EQ(f.summary.counts.mag_accepted, 0u);  // a baseline corrects nothing
  }
}

/// Records every step of the filter (as the smoother does).
class Recorder final : public RollFilterObserver<double> {
 public:
  void transition(const RollFilter<double>&, const Eigen::Matrix3d&) override {}
  void updated(const RollFilter<double>&) override {}
  void restarted(const RollFilter<double>&) override {}
};

class ObservedSink final : public EstimateSink {
 public:
  void row(const EstimateRow&) override { ++rows; }
  RollFilterObserver<double>* filter_observer() override { return &recorder; }
  Recorder recorder;
  std::size_t rows{0};
};

TEST(FloatEstimator, IsRefusedWhereTheSmootherRecordsTheFilter) {
  auto sc = test::load_scenario("paper-fig3-magnetometer.toml");
  sc.duration_s = 2.0;
  const auto log = test::simulate(sc, 1);
  EstimatorSettings s;
  s.scalar = EstimatorScalar::single_precision;
  test::VectorSource src(log);
  ObservedSink sink;
  EstimateSummary summary;
  const auto e = estimate_rows(src, s, sink, summary);
  ASSERT_TRUE(e);
  EXPECT_NE(e->message.find("smoother"), std::string::npos) << e->message;
  EXPECT_EQ(sink.rows, 0u);
}

}  // namespace
}  // namespace spinroll
