// Tests of the gyro's Allan deviation (eval/allan.hpp): the overlapping estimator against
// the closed forms of white rate noise, sigma(tau) = sigma_w / sqrt(f tau), inside the
// estimator's own statistical bound (fixed seed), and of a rate random walk,
// sigma(tau) = K sqrt(tau / 3); the noise terms read off the curve; and the steady part
// found in a log whose spin rate changes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "cli_helpers.hpp"
#include "spinroll/eval/allan.hpp"
#include "spinroll/sim/random.hpp"

namespace spinroll::eval {
namespace {

std::vector<double> white(std::size_t n, double sigma, std::uint64_t seed) {
  sim::Random rng(seed);
  std::vector<double> y(n);
  for (double& v : y) v = sigma * rng.gaussian();
  return y;
}

TEST(AllanDeviation, WhiteRateNoiseFallsAsOneOverTheRootOfTau) {
  constexpr double kSigma = 0.01;                          // rad/s per sample
  constexpr double kRate = 200.0;                          // Hz
  const std::vector<double> y = white(400000, kSigma, 7);  // 2000 s
  const auto curve = overlapping_allan(y, kRate);
  ASSERT_GT(curve.size(), 40u);
  EXPECT_EQ(curve.front().cluster, 1u);
  EXPECT_DOUBLE_EQ(curve.front().tau_s, 1.0 / kRate);
  std::size_t checked = 0;
  for (const AllanPoint& p : curve) {
    const double expected = kSigma / std::sqrt(kRate * p.tau_s);
    // Four of the estimator's own standard deviations (equivalent degrees of freedom of
    // white rate noise): the points are correlated, not independent trials.
    EXPECT_NEAR(p.adev_rad_s / expected, 1.0, 4.0 * p.relative_sigma)
        << "tau " << p.tau_s << " s, m " << p.cluster;
    EXPECT_GT(p.relative_sigma, 0.0);
    ++checked;
  }
  EXPECT_EQ(checked, curve.size());
  // Clusters up to a third of the samples, each size once, ten a decade.
  EXPECT_LE(curve.back().cluster, y.size() / 3);
  for (std::size_t i = 1; i < curve.size(); ++i) EXPECT_GT(curve[i].cluster, curve[i - 1].cluster);
  const auto noise = read_noise(curve);
  ASSERT_TRUE(noise);
  // N = sigma / sqrt(f): the short-tau points pin it to far better than a per cent.
  EXPECT_NEAR(noise->arw_rad_sqrt_s / (kSigma / std::sqrt(kRate)), 1.0, 0.01);
  // White noise has no floor within the log: the minimum is at the curve's end.
  EXPECT_GT(noise->min_tau_s, 100.0);
}

TEST(AllanDeviation, IgnoresAConstantRate) {
  std::vector<double> y = white(20000, 0.01, 3);
  const auto a = overlapping_allan(y, 100.0);
  for (double& v : y) v += 1000.0;  // a fast, steady spin
  const auto b = overlapping_allan(y, 100.0);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    EXPECT_NEAR(b[i].adev_rad_s / a[i].adev_rad_s, 1.0, 1e-6);
}

TEST(AllanDeviation, RateRandomWalkRisesAsTheRootOfTau) {
  constexpr double kK = 1e-4;  // rad/s/sqrt(s)
  constexpr double kRate = 100.0;
  sim::Random rng(11);
  std::vector<double> y(400000);  // 4000 s
  double b = 0;
  for (double& v : y) {
    b += kK * std::sqrt(1.0 / kRate) * rng.gaussian();
    v = b;
  }
  const auto curve = overlapping_allan(y, kRate);
  double log_tau = 0, log_ratio = 0;
  std::vector<std::pair<double, double>> fit;
  for (const AllanPoint& p : curve) {
    if (p.tau_s < 1.0 || p.tau_s > 40.0) continue;
    EXPECT_NEAR(p.adev_rad_s / (kK * std::sqrt(p.tau_s / 3.0)), 1.0, 0.3) << "tau " << p.tau_s;
    fit.emplace_back(std::log(p.tau_s), std::log(p.adev_rad_s));
    log_tau += fit.back().first;
    log_ratio += fit.back().second;
  }
  ASSERT_GE(fit.size(), 10u);
  // The log-log slope is +1/2.
  log_tau /= static_cast<double>(fit.size());
  log_ratio /= static_cast<double>(fit.size());
  double sxx = 0, sxy = 0;
  for (const auto& [x, v] : fit) {
    sxx += (x - log_tau) * (x - log_tau);
    sxy += (x - log_tau) * (v - log_ratio);
  }
  EXPECT_NEAR(sxy / sxx, 0.5, 0.1);
}

TEST(AllanDeviation, WhiteNoiseAndARandomWalkMakeAMinimumInBetween) {
  constexpr double kRate = 100.0;
  sim::Random rng(5);
  std::vector<double> y(360000);  // an hour
  double b = 0;
  for (double& v : y) {
    b += 2e-5 * std::sqrt(1.0 / kRate) * rng.gaussian();
    v = b + 0.005 * rng.gaussian();
  }
  const auto noise = read_noise(overlapping_allan(y, kRate));
  ASSERT_TRUE(noise);
  EXPECT_FALSE(noise->min_at_end);
  EXPECT_GT(noise->min_tau_s, 1.0);
  EXPECT_LT(noise->min_tau_s, 1000.0);
  EXPECT_NEAR(noise->arw_rad_sqrt_s / (0.005 / std::sqrt(kRate)), 1.0, 0.05);
  EXPECT_NEAR(noise->bias_instability_rad_s, noise->min_adev_rad_s / 0.6643,
              1e-4 * noise->min_adev_rad_s);
}

TEST(AllanDeviation, TooFewSamplesGiveNoCurve) {
  EXPECT_TRUE(overlapping_allan({1, 2, 3}, 100.0).empty());
  EXPECT_FALSE(read_noise({}));
}

TEST(GyroAllan, AStillLogIsUsedWhole) {
  const std::vector<double> y = white(60000, 0.01, 9);
  std::vector<double> t(y.size());
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = 0.002 * static_cast<double>(i);
  const auto a = gyro_allan(t, y);
  ASSERT_TRUE(a);
  EXPECT_TRUE(a->whole_log);
  EXPECT_EQ(a->samples, y.size());
  EXPECT_NEAR(a->rate_hz, 500.0, 1e-6);
  EXPECT_NEAR(a->noise.arw_rad_sqrt_s / (0.01 / std::sqrt(500.0)), 1.0, 0.02);
}

TEST(GyroAllan, ASpinUpAndSpinDownAreLeftOut) {
  // 0-20 s spin-up to 100 rad/s, steady to 80 s, spin-down to 100 s; 1 kHz.
  constexpr double kRate = 1000.0;
  std::vector<double> t(100000), y(100000);
  sim::Random rng(13);
  for (std::size_t i = 0; i < t.size(); ++i) {
    t[i] = static_cast<double>(i) / kRate;
    const double spin = t[i] < 20 ? 5.0 * t[i] : t[i] < 80 ? 100.0 : 100.0 - 5.0 * (t[i] - 80);
    y[i] = spin + 0.02 * rng.gaussian();
  }
  const auto a = gyro_allan(t, y);
  ASSERT_TRUE(a);
  EXPECT_FALSE(a->whole_log);
  EXPECT_NEAR(a->begin_s, 20.0, 0.51);
  EXPECT_NEAR(a->end_s, 80.0, 0.51);
  EXPECT_NEAR(a->mean_rate_rad_s, 100.0, 0.01);
  EXPECT_NEAR(a->noise.arw_rad_sqrt_s / (0.02 / std::sqrt(kRate)), 1.0, 0.02);
  EXPECT_NE(part_text(*a).find("steady part"), std::string::npos) << part_text(*a);
}

TEST(GyroAllan, ARateThatChangesThroughoutHasNoSteadyPart) {
  std::vector<double> t(20000), y(20000);
  sim::Random rng(17);
  for (std::size_t i = 0; i < t.size(); ++i) {
    t[i] = 0.001 * static_cast<double>(i);
    y[i] = 50.0 * t[i] + 0.01 * rng.gaussian();
  }
  EXPECT_FALSE(gyro_allan(t, y));
}

TEST(GyroAllan, ReadsALogAndRefusesOneWithoutAGyro) {
  test::TempDir dir;
  std::string text = "t,gyro_x,mag_y\n";
  sim::Random rng(19);
  for (int i = 0; i < 5000; ++i) {
    char line[96];
    std::snprintf(line, sizeof line, "%.4f,%.9f,%s\n", 0.002 * i, 30.0 + 0.01 * rng.gaussian(),
                  i % 2 ? "" : "1.0");
    text += line;
  }
  test::write_file(dir.file("log.csv"), text);
  std::optional<GyroAllan> a;
  ASSERT_FALSE(log_gyro_allan(dir.file("log.csv"), {}, a));
  ASSERT_TRUE(a);
  EXPECT_EQ(a->samples, 5000u);
  EXPECT_TRUE(a->whole_log);
  test::write_file(dir.file("nogyro.csv"), "t,mag_y,mag_z\n0,1,0\n0.1,0,1\n");
  const auto e = log_gyro_allan(dir.file("nogyro.csv"), {}, a);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, io::Error::Kind::data);
  EXPECT_NE(e->message.find("gyro_x"), std::string::npos);
}

}  // namespace
}  // namespace spinroll::eval
