// The encoder edge finder (eval/encoder_edges.hpp): edge times and angles of captured and
// sampled edges, missed and doubled counts found from the edge times and the later counts
// corrected, and `spinroll evaluate` and the complex figure scoring the same edges.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "cli_helpers.hpp"
#include "spinroll/core/angle.hpp"
#include "spinroll/eval/encoder_edges.hpp"
#include "spinroll/eval/evaluate.hpp"
#include "spinroll/eval/plot_data.hpp"

namespace spinroll::eval {
namespace {

using io::Channel;

constexpr int kCountsPerRev = 24;
constexpr double kStep = kTwoPi<double> / kCountsPerRev;
constexpr std::uint32_t kEncoderBit = 1u << static_cast<unsigned>(Channel::encoder);
constexpr std::uint32_t kGyroBit = 1u << static_cast<unsigned>(Channel::gyro_x);

/// A row written at an edge: only the encoder cell.
io::LogRow captured(double t_s, double count) {
  io::LogRow r;
  r.t_s = t_s;
  r.value[static_cast<std::size_t>(Channel::encoder)] = count;
  r.mask = kEncoderBit;
  return r;
}

/// A row of a logger that samples the encoder with the gyro.
io::LogRow sampled(double t_s, double count) {
  io::LogRow r = captured(t_s, count);
  r.mask |= kGyroBit;
  return r;
}

/// The edges of `rows`, in order.
std::vector<EncoderEdge> edges_of(EncoderEdgeFinder& finder, const std::vector<io::LogRow>& rows) {
  std::vector<EncoderEdge> edges;
  for (const io::LogRow& r : rows)
    if (const auto e = finder.add(r)) edges.push_back(*e);
  return edges;
}

/// Captured edges 1 ms apart into the counts 1 to `last` (count 0 at t = 0).
std::vector<io::LogRow> regular_edges(int last) {
  std::vector<io::LogRow> rows;
  for (int k = 0; k <= last; ++k) rows.push_back(captured(1e-3 * k, k));
  return rows;
}

TEST(EncoderEdgeFinder, CapturedEdgesAreExactAndCrossTheCountsBoundary) {
  EncoderEdgeFinder finder(kCountsPerRev);
  std::vector<io::LogRow> rows = regular_edges(5);
  // Counting down from 5: the edge into count n crosses the boundary at n + 1 steps.
  rows.push_back(captured(6e-3, 4.0));
  const auto edges = edges_of(finder, rows);
  ASSERT_EQ(edges.size(), 6u);  // the first count is no edge
  for (int k = 1; k <= 5; ++k) {
    const EncoderEdge& e = edges[static_cast<std::size_t>(k - 1)];
    EXPECT_EQ(e.t_s, 1e-3 * k);
    EXPECT_DOUBLE_EQ(e.angle_rad, k * kStep);
    EXPECT_TRUE(e.captured);
    EXPECT_EQ(e.half_interval_s, 0.0);
  }
  EXPECT_DOUBLE_EQ(edges.back().angle_rad, 5 * kStep);
  EXPECT_EQ(finder.check().missed + finder.check().doubled + finder.check().lost_rows, 0u);
}

TEST(EncoderEdgeFinder, AMissedCountIsFoundAndTheLaterCountsCorrected) {
  EncoderEdgeFinder finder(kCountsPerRev);
  std::vector<io::LogRow> rows = regular_edges(9);
  // The edge into count 10 (at 10 ms) is not counted: the logger's counts are one less.
  rows.push_back(captured(11e-3, 10.0));
  rows.push_back(captured(12e-3, 11.0));
  const auto edges = edges_of(finder, rows);
  ASSERT_EQ(edges.size(), 11u);
  EXPECT_EQ(finder.check().missed, 1u);
  EXPECT_EQ(finder.check().doubled, 0u);
  EXPECT_EQ(finder.check().lost_rows, 0u);
  EXPECT_EQ(edges[9].t_s, 11e-3);
  EXPECT_DOUBLE_EQ(edges[9].angle_rad, 11 * kStep);
  EXPECT_DOUBLE_EQ(edges[10].angle_rad, 12 * kStep);
}

TEST(EncoderEdgeFinder, ADoubledCountIsFoundAndTheLaterCountsCorrected) {
  EncoderEdgeFinder finder(kCountsPerRev);
  std::vector<io::LogRow> rows = regular_edges(9);
  // The edge into count 10 is counted twice: the logger's counts are one more.
  rows.push_back(captured(10e-3, 11.0));
  rows.push_back(captured(11e-3, 12.0));
  const auto edges = edges_of(finder, rows);
  ASSERT_EQ(edges.size(), 11u);
  EXPECT_EQ(finder.check().doubled, 1u);
  EXPECT_EQ(finder.check().missed, 0u);
  EXPECT_DOUBLE_EQ(edges[9].angle_rad, 10 * kStep);
  EXPECT_DOUBLE_EQ(edges[10].angle_rad, 11 * kStep);
}

TEST(EncoderEdgeFinder, ALostEdgeRowKeepsTheCounts) {
  EncoderEdgeFinder finder(kCountsPerRev);
  std::vector<io::LogRow> rows = regular_edges(9);
  // The row of the edge into count 10 is missing; the counts are right.
  rows.push_back(captured(11e-3, 11.0));
  rows.push_back(captured(12e-3, 12.0));
  const auto edges = edges_of(finder, rows);
  ASSERT_EQ(edges.size(), 11u);
  EXPECT_EQ(finder.check().lost_rows, 1u);
  EXPECT_EQ(finder.check().missed + finder.check().doubled, 0u);
  EXPECT_DOUBLE_EQ(edges[9].angle_rad, 11 * kStep);
  EXPECT_DOUBLE_EQ(edges[10].angle_rad, 12 * kStep);
}

TEST(EncoderEdgeFinder, SampledEdgesLieBetweenTheRowsAndSeveralCountsAreUnscored) {
  EncoderEdgeFinder finder(kCountsPerRev);
  io::LogRow gyro_only;
  gyro_only.t_s = 1.5e-4;
  gyro_only.mask = kGyroBit;
  const std::vector<io::LogRow> rows{sampled(0.0, 3.0),  gyro_only,          sampled(2e-4, 3.0),
                                     sampled(3e-4, 4.0), sampled(4e-4, 6.0), sampled(5e-4, 7.0)};
  const auto edges = edges_of(finder, rows);
  ASSERT_EQ(edges.size(), 2u);
  // Between the last row with the old count and the first with the new one.
  EXPECT_DOUBLE_EQ(edges[0].t_s, 2.5e-4);
  EXPECT_DOUBLE_EQ(edges[0].half_interval_s, 0.5e-4);
  EXPECT_FALSE(edges[0].captured);
  EXPECT_DOUBLE_EQ(edges[0].angle_rad, 4 * kStep);
  // 4 to 6 between two rows: no edge time; the next edge is counted from 6.
  EXPECT_EQ(finder.check().unscored, 1u);
  EXPECT_DOUBLE_EQ(edges[1].t_s, 4.5e-4);
  EXPECT_DOUBLE_EQ(edges[1].angle_rad, 7 * kStep);
  EXPECT_EQ(finder.check().missed + finder.check().doubled, 0u);
}

TEST(EncoderEdgeFinder, EdgeJitterFromTwentyThirdDifferencesOn) {
  // Edges 1 ms apart, +-1 us alternately: every third difference is 8 us.
  const auto rows = [](int last) {
    std::vector<io::LogRow> r;
    for (int k = 0; k <= last; ++k) r.push_back(captured(1e-3 * k + (k % 2 ? 1e-6 : -1e-6), k));
    return r;
  };
  EncoderEdgeFinder few(kCountsPerRev);
  edges_of(few, rows(22));  // 22 edges: 19 third differences
  EXPECT_FALSE(few.edge_jitter_s());
  EncoderEdgeFinder enough(kCountsPerRev);
  edges_of(enough, rows(23));
  ASSERT_TRUE(enough.edge_jitter_s());
  EXPECT_NEAR(*enough.edge_jitter_s(), 8e-6 / 0.6744897501960817 / std::sqrt(20.0), 1e-12);
}

// ---------------------------------------------------------------------------------------
// evaluate and the complex figure on the same log

/// 10 revolutions per second: the edge into count k at t = (k + 0.5) / 240 s, between the
/// log's 1 kHz gyro rows.
double true_roll(double t_s) {
  return 10.0 * kTwoPi<double> * t_s - 0.5 * kStep;
}

struct EncoderFiles {
  std::string log, estimate;
};

/// A 2 s log with captured encoder edges, in which the edge into count `missed` is not
/// counted and the one into count `doubled` is counted twice (the later counts one off
/// each), and an estimate off the truth by a constant and a small wobble.
EncoderFiles encoder_files(const test::TempDir& dir, int missed, int doubled) {
  std::string log = "t,gyro_x,encoder\n";
  std::string est = "t,roll,roll_unwrapped,roll_sigma\n";
  char line[128];
  int k = 1, shift = 0;
  for (int i = 0; i <= 2000; ++i) {
    const double t = 1e-3 * i;
    for (double te = (k + 0.5) / 240.0; te < t; te = (++k + 0.5) / 240.0) {
      if (k == missed) {
        --shift;
        continue;
      }
      if (k == doubled) ++shift;
      std::snprintf(line, sizeof line, "%.9f,,%d\n", te, k + shift);
      log += line;
    }
    std::snprintf(line, sizeof line, "%.3f,62.83,\n", t);
    log += line;
    const double roll = true_roll(t) + 0.3 + 0.002 * std::sin(7.0 * t);
    std::snprintf(line, sizeof line, "%.3f,%.12g,%.12g,0.01\n", t, wrap_pi(roll), roll);
    est += line;
  }
  const EncoderFiles f{dir.file("log.csv"), dir.file("est.csv")};
  test::write_file(f.log, log);
  test::write_file(f.estimate, est);
  return f;
}

TEST(EncoderEdgesEvaluateAndPlot, GiveTheSameEdgeErrorsOnALogWithAMissedAndADoubledCount) {
  test::TempDir dir;
  const EncoderFiles f = encoder_files(dir, /*missed=*/300, /*doubled=*/400);
  EvaluationOptions o;
  o.settle_s = 0.5;
  o.reference = "encoder";
  o.encoder_counts_per_rev = kCountsPerRev;
  Evaluation e;
  const auto eval_error = evaluate(f.estimate, f.log, o, e);
  ASSERT_FALSE(eval_error) << eval_error->to_string();
  EXPECT_EQ(e.encoder_missed, 1u);
  EXPECT_EQ(e.encoder_doubled, 1u);
  // Corrected: no edge is a count (15 deg) off.
  EXPECT_LT(e.max_deg, 0.5);
  EXPECT_GT(e.samples, 300u);

  PlotOptions p;
  p.settle_s = 0.5;
  p.encoder_counts_per_rev = kCountsPerRev;
  p.max_points = 100000;  // every edge's error
  ComplexFigure figure;
  const auto plot_error = read_complex_figure(f.estimate, std::string(), f.log, p, figure);
  ASSERT_FALSE(plot_error) << plot_error->to_string();
  ASSERT_TRUE(figure.complex.encoder);
  EXPECT_EQ(figure.encoder_anomalies, e.encoder_anomalies);
  const ReferenceScore& s = *figure.complex.encoder;
  EXPECT_EQ(s.samples, e.samples);
  EXPECT_EQ(s.offset_deg, e.offset_deg);
  EXPECT_EQ(s.rms_deg, e.rms_deg);
  EXPECT_EQ(s.max_deg, e.max_deg);
  // The curve is those errors.
  const Series& curve = figure.complex.edge_error_deg;
  double largest = 0;
  std::size_t scored = 0;
  for (std::size_t i = 0; i < curve.size(); ++i) {
    if (curve.t_s[i] < figure.settle_time_s) continue;
    ++scored;
    largest = std::max(largest, std::fabs(curve.value[i]));
  }
  EXPECT_EQ(scored, e.samples);
  EXPECT_EQ(largest, e.max_deg);
}

}  // namespace
}  // namespace spinroll::eval
