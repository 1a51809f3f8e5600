// Segments of a log (estimation/segments.hpp) and the estimator on a log that holds rest,
// handling and a spin: the segments found where the rate says, the magnetometer calibrated
// on the spin alone when the whole picture is no circle, the spin estimated as a log of
// the spin alone would be, and outside it a sigma that covers the error (docs/filter.md
// "Segments").
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "estimation_helpers.hpp"
#include "spinroll/core/angle.hpp"
#include "spinroll/core/circular_mean.hpp"
#include "spinroll/estimation/segments.hpp"
#include "spinroll/sim/simulator.hpp"

namespace spinroll {
namespace {

using io::Channel;

TEST(SegmentFinder, RestSpinAndHandlingWhereTheRateSaysSo) {
  // 100 Hz: rest 3 s, a spin-up over 0.5 s to 60 rad/s, 4 s of spin with a 0.2 s wobble
  // in it (too short to be a segment), a stop, 0.8 s of rest, 2 s of hand motion (+-3 rad/s
  // at 1.5 Hz), rest.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.02);
  SegmentFinder finder;
  for (int i = 0; i <= 1200; ++i) {
    const double t = i * 0.01;
    double w = 0.0;
    if (t >= 3.0 && t < 3.5) w = 120.0 * (t - 3.0);
    if (t >= 3.5 && t < 7.5) w = 60.0 + ((t >= 5.0 && t < 5.2) ? 15.0 : 0.0);
    if (t >= 7.5 && t < 7.7) w = 60.0 * (7.7 - t) / 0.2;
    if (t >= 8.5 && t < 10.5) w = 3.0 * std::sin(2.0 * kPi<double> * 1.5 * t);
    finder.add(t, w + noise(rng));
  }
  const std::vector<Segment> s = finder.segments();
  ASSERT_EQ(s.size(), 5u) << "rest, spinning, rest, handling, rest";
  EXPECT_EQ(s[0].kind, SegmentKind::rest);
  EXPECT_EQ(s[1].kind, SegmentKind::spinning);
  EXPECT_EQ(s[2].kind, SegmentKind::rest);
  EXPECT_EQ(s[3].kind, SegmentKind::handling);
  EXPECT_EQ(s[4].kind, SegmentKind::rest);
  EXPECT_NEAR(s[0].begin_s, 0.0, 1e-12);
  // The spin-up's blocks are not steady: the spin starts with the first steady block.
  EXPECT_NEAR(s[1].begin_s, 3.5, 0.26);
  EXPECT_NEAR(s[1].end_s, 7.5, 0.26);
  EXPECT_NEAR(s[1].mean_rate_rad_s(), 60.0, 2.0);
  EXPECT_NEAR(s[3].begin_s, 8.5, 0.26);
  EXPECT_NEAR(s[3].end_s, 10.5, 0.26);
  EXPECT_NEAR(s[4].end_s, 12.0, 1e-9);
  // The segments tile the log: each starts where the one before ended.
  for (std::size_t i = 1; i < s.size(); ++i) EXPECT_NEAR(s[i].begin_s, s[i - 1].end_s, 0.011);
  std::size_t samples = 0;
  for (const Segment& g : s) samples += g.gyro_samples;
  EXPECT_EQ(samples, 1201u);
  EXPECT_EQ(finder.dropped(), 0u);
}

TEST(SegmentFinder, KeepsAtMostItsBoundAndCountsTheRest) {
  // Alternating 1 s of rest and 1 s of spin for far more segments than are kept.
  SegmentFinder finder;
  const int seconds = 2 * static_cast<int>(SegmentFinder::kMaxSegments) + 100;
  for (int i = 0; i < seconds * 50; ++i) {
    const double t = i * 0.02;
    finder.add(t, (static_cast<int>(t) % 2 == 0) ? 0.0 : 40.0);
  }
  const std::vector<Segment> s = finder.segments();
  EXPECT_EQ(s.size(), SegmentFinder::kMaxSegments);
  EXPECT_GT(finder.dropped(), 90u);
}

struct ThrowRun {
  std::vector<io::LogRow> log;
  test::EstimatorRun run;
};

ThrowRun throw_run(std::uint64_t seed) {
  ThrowRun r;
  // The Earth's field (the scenario's field_source = "wmm"), as `spinroll simulate` has it.
  const sim::Scenario scenario = test::load_scenario("segments/throw.toml");
  sim::ReferenceFields fields;
  const auto e =
      sim::reference_fields(scenario, SPINROLL_SOURCE_DIR "/data/wmm2025/WMM.COF", fields);
  EXPECT_FALSE(e) << (e ? e->to_string() : "");
  sim::Simulator simulator(scenario, seed, fields);
  io::LogRow row;
  while (simulator.next(row)) r.log.push_back(row);
  r.run = test::run_estimator(r.log);
  return r;
}

TEST(EstimatorSegments, AThrowIsCalibratedOnItsSpinAndHonestAroundIt) {
  // Before segments, the calibration was fitted over the whole log (rest and handling
  // included): "not usable", every row lost, about 80 deg RMS.
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE(seed);
    const ThrowRun t = throw_run(seed);
    const EstimateSummary& s = t.run.summary;
    EXPECT_TRUE(s.mag_calibrated_on_spin);
    // Every magnetometer sample counted: used in the spin or set aside outside it.
    std::uint64_t mag_rows = 0;
    for (const auto& r : t.log) mag_rows += r.has(Channel::mag_y) && r.has(Channel::mag_z);
    EXPECT_GT(s.counts.mag_outside_spin, mag_rows / 2);
    EXPECT_EQ(s.counts.mag_samples + s.counts.mag_outside_spin, mag_rows);
    ASSERT_TRUE(s.tuning.mag_picture && s.tuning.mag_picture->calibration);
    EXPECT_NE(s.tuning.mag_picture->adequacy.verdict, MagVerdict::not_usable);
    // The hard iron is [12, -7].
    EXPECT_NEAR(s.tuning.mag_calibration.offset[0], 12.0, 0.3);
    EXPECT_NEAR(s.tuning.mag_calibration.offset[1], -7.0, 0.3);
    // Rest and handling, the spin, handling.
    ASSERT_GE(s.segments.size(), 3u);
    std::size_t spins = 0;
    for (const Segment& g : s.segments)
      if (g.kind == SegmentKind::spinning) {
        ++spins;
        EXPECT_NEAR(g.begin_s, 5.5, 0.6);
        EXPECT_NEAR(g.end_s, 9.5, 0.3);  // the catch (braking) is not a steady spin
        EXPECT_GT(std::fabs(g.turns), 20.0);
      }
    EXPECT_EQ(spins, 1u);
    EXPECT_NE(s.segments.front().kind, SegmentKind::spinning);
    EXPECT_NE(s.segments.back().kind, SegmentKind::spinning);

    // The roll error over the spin (its constant offset removed) and the rows' health.
    std::vector<double> err;
    std::vector<const EstimateRow*> rows;
    std::size_t j = 0;
    for (const auto& r : t.log) {
      if (!r.has(Channel::gyro_x)) continue;
      err.push_back(wrap_pi(t.run.est[j].roll_rad - r[Channel::roll_true]));
      rows.push_back(&t.run.est[j++]);
    }
    CircularMean spin_mean;
    for (std::size_t i = 0; i < err.size(); ++i) {
      if (rows[i]->t_s >= 6.5 && rows[i]->t_s < 9.5) spin_mean.add(err[i]);
    }
    double sq = 0.0, nees_ok = 0.0;
    std::size_t n = 0, ok = 0, covered = 0;
    for (std::size_t i = 0; i < err.size(); ++i) {
      const double e = wrap_pi(err[i] - spin_mean.mean_rad());
      const EstimateRow& r = *rows[i];
      if (r.t_s >= 6.5 && r.t_s < 9.5) {
        sq += e * e;
        ++n;
        EXPECT_EQ(r.health, Health::ok) << r.t_s;
      }
      if (r.t_s < 5.0) {
        EXPECT_NE(r.health, Health::ok) << "at rest, " << r.t_s;
      }
      if (r.health == Health::ok) {
        nees_ok += std::pow(e / r.roll_sigma_rad, 2);
        ++ok;
      }
      covered += std::fabs(e) <= 3.0 * r.roll_sigma_rad;
    }
    const double spin_rms_deg = std::sqrt(sq / static_cast<double>(n)) * 180.0 / kPi<double>;
    EXPECT_LT(spin_rms_deg, 0.5);
    ASSERT_GT(ok, 200u);
    EXPECT_LT(nees_ok / static_cast<double>(ok), 3.0) << "the ok rows' sigma covers their error";
    // Everywhere (rest, handling, the spin), the error inside 3 sigma but for a few rows.
    EXPECT_GT(static_cast<double>(covered), 0.98 * static_cast<double>(err.size()));
  }
}

TEST(EstimatorSegments, ALogOfOneSpinIsCalibratedOnAllItsRowsAsBefore) {
  // The paper scenario spins from its first row: the whole picture is a circle, nothing
  // is fitted on segments and the magnetometer corrects every row.
  sim::Scenario paper = test::load_scenario("paper-fig3-magnetometer.toml");
  paper.duration_s = 15.0;
  const test::EstimatorRun r = test::run_estimator(test::simulate(paper, 1));
  EXPECT_FALSE(r.summary.mag_calibrated_on_spin);
  EXPECT_FALSE(r.summary.tuning.mag_while_spinning);
  ASSERT_EQ(r.summary.segments.size(), 1u);
  EXPECT_EQ(r.summary.segments[0].kind, SegmentKind::spinning);
}

}  // namespace
}  // namespace spinroll
