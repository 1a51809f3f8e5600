// Magnetometer calibration: the ellipse fit recovers known hard- and soft-iron
// distortions, fails cleanly on degenerate input, the adequacy verdict follows the
// picture, and the estimator calibrates raw logs and rides through disturbances.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "estimation_helpers.hpp"
#include "spinroll/calibration/ellipse_fit.hpp"
#include "spinroll/config/scenario_file.hpp"
#include "spinroll/core/angle.hpp"
#include "spinroll/estimation/estimate_log.hpp"
#include "spinroll/sim/random.hpp"
#include "spinroll/sim/simulator.hpp"

namespace spinroll {
namespace {

using io::Channel;
constexpr double kPiD = std::numbers::pi;

struct Distortion {
  double hy, hz;      // hard iron
  double a, b, tilt;  // semi-axes (soft iron scaling) and tilt, rad
};

// Samples of a field of unit strength turned through `arc` radians, distorted and noisy.
std::vector<std::array<double, 2>> ellipse_samples(const Distortion& d, double arc, double noise,
                                                   int n, std::uint64_t seed) {
  sim::Random rng(seed);
  std::vector<std::array<double, 2>> out;
  const double c = std::cos(d.tilt), s = std::sin(d.tilt);
  for (int i = 0; i < n; ++i) {
    const double t = arc * i / n;
    // Scale along the tilted axes: A = R diag(a, b) R^T applied to the unit vector.
    const double u = std::cos(t), v = std::sin(t);
    const double p = c * u + s * v, q = -s * u + c * v;
    const double y = c * d.a * p - s * d.b * q, z = s * d.a * p + c * d.b * q;
    out.push_back({y + d.hy + noise * rng.gaussian(), z + d.hz + noise * rng.gaussian()});
  }
  return out;
}

double max_radius_error(const EllipseCalibration& cal, const Distortion& d) {
  const auto clean = ellipse_samples(d, 2 * kPiD, 0.0, 360, 1);
  double worst = 0.0;
  for (const auto& m : clean) {
    const auto u = cal.apply(m[0], m[1]);
    worst = std::max(worst, std::fabs(std::hypot(u[0], u[1]) - 1.0));
  }
  return worst;
}

class EllipseRecovery : public ::testing::TestWithParam<Distortion> {};

TEST_P(EllipseRecovery, RecoversOffsetAxesAndTilt) {
  const Distortion d = GetParam();
  const auto samples = ellipse_samples(d, 2 * kPiD, 0.002, 4000, 7);
  const auto p = calibrate(samples, 0.002);
  ASSERT_TRUE(p.calibration) << to_string(*p.failure);
  const auto& c = *p.calibration;
  const double scale = std::max(d.a, d.b);
  EXPECT_NEAR(c.offset[0], d.hy, 2e-3 * scale);
  EXPECT_NEAR(c.offset[1], d.hz, 2e-3 * scale);
  EXPECT_NEAR(c.semi_major, std::max(d.a, d.b), 2e-3 * scale);
  EXPECT_NEAR(c.semi_minor, std::min(d.a, d.b), 2e-3 * scale);
  if (std::fabs(d.a - d.b) > 0.05 * scale) {
    const double major_tilt = (d.a >= d.b ? d.tilt : d.tilt + kPiD / 2) * 180 / kPiD;
    EXPECT_NEAR(std::remainder(c.tilt_deg - major_tilt, 180.0), 0.0, 0.5);
  }
  EXPECT_LT(max_radius_error(c, d), 3e-3);
  EXPECT_EQ(p.adequacy.verdict,
            d.a / d.b > 2.0 || d.b / d.a > 2.0 ? MagVerdict::degraded : MagVerdict::adequate);
}

INSTANTIATE_TEST_SUITE_P(
    Distortions, EllipseRecovery,
    ::testing::Values(Distortion{0.0, 0.0, 1.0, 1.0, 0.0},        // calibrated already
                      Distortion{0.3, -0.2, 1.15, 0.885, 0.52},   // hard 0.3, ratio 1.3, tilt
                      Distortion{6.0, -4.0, 23.0, 17.7, -1.0},    // microtesla
                      Distortion{500.0, 800.0, 40.0, 35.0, 0.3},  // far from the origin
                      Distortion{0.1, 0.1, 1.6, 0.55, 1.2}));     // elongated (ratio 2.9)

TEST(EllipseFit, PartialArcsAndNoise) {
  const Distortion d{0.3, -0.2, 1.15, 0.885, 0.52};
  // Half a revolution with 1 % noise still gives a usable fit, flagged by its coverage.
  const auto half = calibrate(ellipse_samples(d, kPiD, 0.01, 3000, 3), 0.01);
  ASSERT_TRUE(half.calibration);
  EXPECT_LT(max_radius_error(*half.calibration, d), 0.03);
  EXPECT_LT(half.adequacy.coverage, 0.6);
  EXPECT_NE(half.adequacy.verdict, MagVerdict::adequate);
  // A quarter revolution: the verdict says not to trust it.
  const auto quarter = calibrate(ellipse_samples(d, kPiD / 2, 0.01, 3000, 4), 0.01);
  EXPECT_EQ(quarter.adequacy.verdict, MagVerdict::not_usable);
  // Strong noise on a full circle: the fit stays close.
  const auto noisy = calibrate(ellipse_samples(d, 2 * kPiD, 0.05, 20000, 5), 0.05);
  ASSERT_TRUE(noisy.calibration);
  EXPECT_LT(max_radius_error(*noisy.calibration, d), 0.02);
}

TEST(EllipseFit, DegenerateInputIsNotUsable) {
  std::vector<std::array<double, 2>> line, point, few;
  for (int i = 0; i < 500; ++i) line.push_back({0.1 * i, 0.05 * i + 1.0});
  for (int i = 0; i < 500; ++i) point.push_back({2.0, 3.0});
  for (int i = 0; i < 5; ++i) few.push_back({std::cos(i), std::sin(i)});
  for (const auto* s : {&line, &point, &few}) {
    const auto p = calibrate(*s, 0.0);
    EXPECT_FALSE(p.calibration);
    EXPECT_EQ(p.adequacy.verdict, MagVerdict::not_usable);
    EXPECT_FALSE(p.adequacy.reason.empty());
  }
  EXPECT_EQ(*calibrate(few, 0.0).failure, FitFailure::too_few_samples);
}

TEST(Adequacy, DistortedPictureIsNotUsable) {
  // A field that is not homogeneous: a radius that swings with the angle (a disturbance
  // fixed in the body that appears and disappears) makes the calibrated picture rough.
  std::vector<std::array<double, 2>> s;
  sim::Random rng(2);
  for (int i = 0; i < 4000; ++i) {
    const double t = 2 * kPiD * i / 400.0;
    const double r = 1.0 + 0.3 * std::sin(3.0 * t) * (i % 800 < 400 ? 1.0 : -1.0);
    s.push_back(
        {r * std::cos(t) + 0.005 * rng.gaussian(), r * std::sin(t) + 0.005 * rng.gaussian()});
  }
  const auto p = calibrate(s, 0.005);
  EXPECT_EQ(p.adequacy.verdict, MagVerdict::not_usable) << p.adequacy.reason;
}

// --- the estimator with raw magnetometers -----------------------------------------------

sim::Scenario scenario(const char* name) {
  return test::load_scenario(name);
}

std::vector<io::LogRow> simulate(const sim::Scenario& s) {
  return test::simulate(s, s.seed);
}

struct Errors {
  std::vector<double> err;  // offset removed, rad
  double rms_deg{0}, max_deg{0};
  EstimateSummary summary;
};

Errors run(const std::vector<io::LogRow>& log, const EstimatorSettings& settings, double settle_s) {
  const auto r = test::run_estimator(log, settings);
  Errors e;
  e.err = test::roll_errors(log, r.est, settle_s);
  const auto stats = test::error_stats(e.err);
  e.rms_deg = stats.rms_deg;
  e.max_deg = stats.max_deg;
  e.summary = r.summary;
  return e;
}

TEST(RawMagnetometer, AutoCalibrationWithinTenPercentOfTheTrueCalibration) {
  const sim::Scenario s = scenario("raw-magnetometer.toml");
  const auto log = simulate(s);
  const Errors automatic = run(log, {}, 10.0);
  // The true calibration: the inverse of the soft-iron block, scaled to the 20 uT field.
  const auto& S = s.magnetometer.soft_iron;  // 3x3, rows x, y, z: the y-z block
  const double a = S[4], b = S[5], c = S[7], d = S[8], det = a * d - b * c, f = 20.0;
  EstimatorSettings told;
  told.magnetometer.calibration = MagnetometerSettings::Calibration::fixed;
  told.magnetometer.offset = {s.magnetometer.hard_iron[1], s.magnetometer.hard_iron[2]};
  told.magnetometer.soft_iron = {d / det / f, -b / det / f, -c / det / f, a / det / f};
  const Errors truth = run(log, told, 10.0);
  RecordProperty("auto_rms_deg", std::to_string(automatic.rms_deg));
  RecordProperty("true_cal_rms_deg", std::to_string(truth.rms_deg));
  EXPECT_LT(automatic.rms_deg, 1.10 * truth.rms_deg);
  ASSERT_TRUE(automatic.summary.tuning.mag_picture);
  EXPECT_EQ(automatic.summary.tuning.mag_picture->adequacy.verdict, MagVerdict::adequate);
}

TEST(Disturbance, TwiceTheFieldForSixSecondsIsRiddenThrough) {
  const sim::Scenario s = scenario("magnetometer-disturbance.toml");
  const auto& dist = s.magnetometer.disturbances.at(0);
  const auto log = simulate(s);
  const Errors e = run(log, {}, 10.0);
  RecordProperty("max_deg", std::to_string(e.max_deg));
  EXPECT_LT(e.max_deg, 2.0);  // throughout, the disturbance included
  // Detected: every sample of the 6 s (1 kHz) flagged, none used.
  EXPECT_GE(e.summary.counts.mag_disturbed,
            static_cast<std::uint64_t>((dist.end_s - dist.start_s) * 1000.0) - 5);
  EXPECT_EQ(e.summary.counts.reacquisitions, 0u);
}

TEST(Disturbance, DetectedWithinAFewSamples) {
  sim::Scenario s = scenario("magnetometer-disturbance.toml");
  s.duration_s = 30.0;
  const auto log = simulate(s);
  const auto result = test::run_estimator(log);
  // The first row after the switch-on whose magnetometer sample is not used.
  const double on = s.magnetometer.disturbances[0].start_s;
  double first_unused = -1;
  for (const auto& r : result.est)
    if (r.t_s >= on && !(r.sources & io::kSourceMagnetometer)) {
      first_unused = r.t_s;
      break;
    }
  EXPECT_GE(first_unused, on);
  EXPECT_LT(first_unused - on, 0.005);  // five samples
}

TEST(Disturbance, ALastingChangeIsCalibratedAfresh) {
  sim::Scenario s = scenario("magnetometer-disturbance.toml");
  s.magnetometer.disturbances[0].end_s = 1e9;  // the field changed for good
  const auto log = simulate(s);
  const Errors e = run(log, {}, 10.0);
  EXPECT_EQ(e.summary.counts.mag_recalibrations, 1u);
  EXPECT_LT(e.max_deg, 2.0);
  // The magnetometer is used again after the fresh calibration.
  EXPECT_GT(e.summary.counts.mag_accepted, 45000u);
}

}  // namespace
}  // namespace spinroll

namespace spinroll {
namespace {

TEST(OnlineCalibration, RefinementFollowsAShiftedHardIron) {
  // The unit's own field shifts by 1 uT (5 % of the field, below the disturbance
  // threshold) at 20 s: the windowed refinement follows it, a frozen calibration does not.
  // Seen best in the magnetometer's own roll (the baseline): the frozen calibration's error
  // goes round with the roll; the filter, which down-weights a magnetometer whose errors
  // hold over many samples, is good with both, and better refined.
  sim::Scenario s = scenario("raw-magnetometer.toml");
  s.duration_s = 90.0;
  sim::FieldDisturbance shift;
  shift.body_fixed = true;
  shift.field = {0.0, 0.8, 0.6};
  shift.start_s = 20.0;
  s.magnetometer.disturbances.push_back(shift);
  const auto log = simulate(s);
  EstimatorSettings frozen;
  frozen.magnetometer.refine_every_s = 0.0;
  EstimatorSettings baseline;
  baseline.mode = EstimatorMode::magnetometer_only;
  EstimatorSettings frozen_baseline = frozen;
  frozen_baseline.mode = EstimatorMode::magnetometer_only;
  const Errors with = run(log, {}, 70.0);
  const Errors without = run(log, frozen, 70.0);
  const Errors mag_with = run(log, baseline, 70.0);
  const Errors mag_without = run(log, frozen_baseline, 70.0);
  RecordProperty("refined_rms_deg", std::to_string(with.rms_deg));
  RecordProperty("frozen_rms_deg", std::to_string(without.rms_deg));
  RecordProperty("refined_magnetometer_rms_deg", std::to_string(mag_with.rms_deg));
  RecordProperty("frozen_magnetometer_rms_deg", std::to_string(mag_without.rms_deg));
  EXPECT_GT(with.summary.counts.mag_refinements, 3u);
  EXPECT_LT(mag_with.rms_deg, 0.5 * mag_without.rms_deg);
  EXPECT_LT(with.rms_deg, 0.06);
  EXPECT_LT(without.rms_deg, 0.06);
  EXPECT_LT(with.rms_deg, without.rms_deg);
}

}  // namespace
}  // namespace spinroll
