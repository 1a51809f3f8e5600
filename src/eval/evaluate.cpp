#include "spinroll/eval/evaluate.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include "spinroll/core/angle.hpp"
#include "spinroll/io/estimate_reader.hpp"
#include "spinroll/io/sensor_log.hpp"

namespace spinroll::eval {
namespace {

using io::Channel;
constexpr double kDeg = 180.0 / std::numbers::pi;

using io::EstimateReader;
using io::EstimateSample;
constexpr EstimateReader::Options kEvaluateColumns{.unwrapped = true, .times_only = false};

/// One scored error: estimate minus reference, wrapped, with the filter's sigma.
struct Scored {
  double error_rad;
  double sigma_rad;
  bool has_sigma;
};
using Visitor = std::function<void(const Scored&)>;

struct PassResult {
  std::size_t samples{0};
  double last_bias{0}, last_scale{0}, true_bias{0}, true_scale{0};
  bool has_truth_errors{false};
  double half_interval_sum{0};
  std::size_t sampled_edges{0};
  std::size_t missed{0}, doubled{0}, unscored{0}, lost_rows{0};
  std::vector<float> third_differences;  // |d3| of captured edge times, s
};

/// Against roll_true: every estimate row at or after the settling time.
std::optional<io::Error> truth_pass(const std::string& est_path, const std::string& log_path,
                                    double settle_s, const Visitor& visit, PassResult& out) {
  EstimateReader est;
  if (auto e = est.open(est_path, kEvaluateColumns)) return e;
  io::SensorLogReader log;
  if (auto e = log.open(log_path)) return e;
  io::LogRow row;
  EstimateSample s;
  std::optional<io::Error> error;
  std::optional<double> t0;
  while (est.next(s, error)) {
    // Find the log row with the same time stamp (estimate rows are a subset, in order).
    for (;;) {
      const io::ReadStatus st = log.next(row);
      if (st == io::ReadStatus::error) return log.error();
      if (st == io::ReadStatus::end)
        return est.error_here("estimate row at t = " + std::to_string(s.t_s) +
                              " s has no row with that time in " + log_path);
      if (!t0) t0 = row.t_s;
      if (row.t_s == s.t_s) break;
      if (row.t_s > s.t_s)
        return est.error_here("estimate row at t = " + std::to_string(s.t_s) +
                              " s has no row with that time in " + log_path);
    }
    if (!row.has(Channel::roll_true))
      return est.error_here("the log row at this time has no roll_true");
    out.last_bias = s.bias_rad_s.value_or(0.0);
    out.last_scale = s.scale_error.value_or(0.0);
    if (row.has(Channel::gyro_bias_true) && row.has(Channel::gyro_scale_error_true)) {
      out.true_bias = row[Channel::gyro_bias_true];
      out.true_scale = row[Channel::gyro_scale_error_true];
      out.has_truth_errors = est.has_gyro_errors();
    }
    if (s.t_s < *t0 + settle_s) continue;
    ++out.samples;
    visit({wrap_pi(s.roll_rad - row[Channel::roll_true]), s.sigma_rad.value_or(0.0), s.sigma_rad.has_value()});
  }
  return error;
}

/// Against the encoder: the estimate interpolated to each edge's time.
///
/// Every edge is one count, so the time per count (averaged over the last edges) tells
/// how many counts a change should have been: a captured edge that comes after twice the
/// time per count with one count more missed a count, one with two counts after less than
/// the time per count doubled one. Later counts are corrected by the anomalies found.
std::optional<io::Error> encoder_pass(const std::string& est_path, const std::string& log_path,
                                      double settle_s, int counts_per_rev, const Visitor& visit,
                                      PassResult& out) {
  EstimateReader est;
  if (auto e = est.open(est_path, kEvaluateColumns)) return e;
  io::SensorLogReader log;
  if (auto e = log.open(log_path)) return e;
  const double step = 2.0 * std::numbers::pi / counts_per_rev;
  io::LogRow row;
  std::optional<double> t0;
  bool have_count = false;
  double last_count = 0;    // as logged
  double last_count_t = 0;  // the last row with that count
  double correction = 0;    // counts added to the logged ones (anomalies found so far)
  // The time per count, and the last edge times of single-count captured edges.
  double per_count_s = 0;
  int edges_seen = 0;
  double last_edge_t = 0;
  std::array<double, 4> edge_t{};
  int edge_run = 0;
  EstimateSample prev, cur;
  bool have_prev = false, have_cur = false, est_done = false;
  std::optional<io::Error> error;

  for (;;) {
    const io::ReadStatus st = log.next(row);
    if (st == io::ReadStatus::error) return log.error();
    if (st == io::ReadStatus::end) break;
    if (!t0) t0 = row.t_s;
    if (!row.has(Channel::encoder)) continue;
    const double n = row[Channel::encoder];
    if (!have_count) {
      have_count = true;
      last_count = n;
      last_count_t = row.t_s;
      continue;
    }
    const double dn = n - last_count;
    if (dn == 0.0) {
      last_count_t = row.t_s;
      continue;
    }
    const double t_prev = last_count_t;
    const double prev_count = last_count + correction;
    last_count = n;
    last_count_t = row.t_s;
    // A row with only the encoder cell was written at the edge: its time is exact.
    const bool captured = row.mask == (1u << static_cast<unsigned>(Channel::encoder));
    const double te = captured ? row.t_s : 0.5 * (t_prev + row.t_s);
    const double counts = std::fabs(dn);
    const double direction = dn > 0 ? 1.0 : -1.0;
    double true_counts = counts;
    if (captured && edges_seen >= 4 && per_count_s > 0.0) {
      const double expected = (te - last_edge_t) / per_count_s;
      if (counts == 1.0 && expected > 1.6 && expected < 8.0) {
        true_counts = std::round(expected);  // the edges in between were not counted
        out.missed += static_cast<std::size_t>(true_counts - 1.0);
      } else if (counts == 2.0 && expected < 1.4) {
        true_counts = 1.0;  // one edge counted twice
        ++out.doubled;
      }
    }
    correction += direction * (true_counts - counts);
    const double interval = te - last_edge_t;
    last_edge_t = te;
    if (interval > 0.0 && edges_seen > 0) {
      const double per = interval / true_counts;
      per_count_s = edges_seen < 4 ? per : per_count_s + 0.25 * (per - per_count_s);
    }
    ++edges_seen;
    if (captured && true_counts > 1.0 && true_counts == counts) ++out.lost_rows;
    if (!captured && counts > 1.0) {
      ++out.unscored;  // several edges between two sampled rows: their times are unknown
      edge_run = 0;
      continue;
    }
    if (captured) {
      // Third differences of single-count edge times: 20 sigma^2 of the jitter; a rate
      // changing at a constant pace cancels.
      if (true_counts != 1.0) edge_run = 0;
      edge_t = {edge_t[1], edge_t[2], edge_t[3], te};
      if (++edge_run >= 4)
        out.third_differences.push_back(
            static_cast<float>(std::fabs(edge_t[3] - 3.0 * edge_t[2] + 3.0 * edge_t[1] - edge_t[0])));
    }
    // The edge crossed into the corrected count n: counting up, the boundary at n steps;
    // counting down, the one at n + 1.
    const double n_corr = prev_count + direction * true_counts;
    const double angle = (dn > 0 ? n_corr : n_corr + 1.0) * step;
    // Advance the estimate to bracket te.
    while (!est_done && (!have_cur || cur.t_s < te)) {
      if (have_cur) {
        prev = cur;
        have_prev = true;
      }
      if (!est.next(cur, error)) {
        if (error) return error;
        est_done = true;
        have_cur = false;
      } else {
        have_cur = true;
      }
    }
    if (!have_cur || !have_prev || te < prev.t_s) continue;  // outside the estimate
    if (te < *t0 + settle_s) continue;
    const double w = cur.t_s > prev.t_s ? (te - prev.t_s) / (cur.t_s - prev.t_s) : 0.0;
    const double roll = prev.roll_rad + w * (cur.roll_rad - prev.roll_rad);
    const bool has_sigma = prev.sigma_rad.has_value() && cur.sigma_rad.has_value();
    const double sigma = has_sigma ? *prev.sigma_rad + w * (*cur.sigma_rad - *prev.sigma_rad) : 0.0;
    if (!captured) {
      out.half_interval_sum += 0.5 * (row.t_s - t_prev) * std::fabs(cur.roll_rad - prev.roll_rad) /
                               std::max(cur.t_s - prev.t_s, 1e-12);
      ++out.sampled_edges;
    }
    ++out.samples;
    visit({wrap_pi(roll - angle), sigma, has_sigma});
  }
  return std::nullopt;
}

}  // namespace

std::optional<io::Error> evaluate(const std::string& estimate_path, const std::string& log_path,
                                  const EvaluationOptions& options, Evaluation& r) {
  // Which reference: look at the log's header.
  bool truth = false;
  {
    io::SensorLogReader probe;
    if (auto e = probe.open(log_path)) return e;
    truth = probe.has_column(Channel::roll_true);
    if (options.reference == "encoder" || options.reference == "truth") {
      const bool want_truth = options.reference == "truth";
      if (!probe.has_column(want_truth ? Channel::roll_true : Channel::encoder)) {
        io::Error e;
        e.file = log_path;
        e.line = probe.line();
        e.column = 1;
        e.message = std::string("no ") + (want_truth ? "roll_true" : "encoder") + " column to evaluate against";
        return e;
      }
      truth = want_truth;
    }
    if (!truth && !probe.has_column(Channel::encoder)) {
      io::Error e;
      e.file = log_path;
      e.line = probe.line();
      e.column = 1;
      e.message = "no reference to evaluate against: the log has neither roll_true nor encoder";
      return e;
    }
  }
  r = Evaluation{};
  r.reference = truth ? "truth" : "encoder";
  r.settle_s = options.settle_s;

  const auto pass = [&](const Visitor& v, PassResult& p) {
    return truth ? truth_pass(estimate_path, log_path, r.settle_s, v, p)
                 : encoder_pass(estimate_path, log_path, r.settle_s, options.encoder_counts_per_rev,
                                v, p);
  };

  // Pass 1: the circular mean of the error.
  double sum_sin = 0, sum_cos = 0, raw_sq = 0, raw_max = 0;
  PassResult p1;
  const auto first_pass = [&] {
    sum_sin = sum_cos = raw_sq = raw_max = 0;
    p1 = PassResult{};
    return pass(
        [&](const Scored& s) {
          sum_sin += std::sin(s.error_rad);
          sum_cos += std::cos(s.error_rad);
          raw_sq += s.error_rad * s.error_rad;
          raw_max = std::max(raw_max, std::fabs(s.error_rad));
        },
        p1);
  };
  if (auto e = first_pass()) return e;
  if (p1.samples == 0 && options.settle_s > 0.0) {
    // A log shorter than the settling time: every row is scored, and the result says so.
    r.settle_s = 0.0;
    r.shorter_than_settle = true;
    if (auto e = first_pass()) return e;
  }
  r.samples = p1.samples;
  if (p1.samples == 0) {
    io::Error e;
    e.file = estimate_path;
    e.message = "nothing to score: no " + std::string(truth ? "row" : "encoder edge") +
                " after the settling time of " + std::to_string(options.settle_s) + " s";
    return e;
  }
  const double offset = std::atan2(sum_sin, sum_cos);

  // Pass 2: the error with the offset removed.
  double sq = 0, mx = 0, nees = 0;
  std::size_t nees_n = 0;
  PassResult p2;
  if (auto e = pass(
          [&](const Scored& s) {
            const double err = wrap_pi(s.error_rad - offset);
            sq += err * err;
            mx = std::max(mx, std::fabs(err));
            if (s.has_sigma && s.sigma_rad > 0) {
              nees += err * err / (s.sigma_rad * s.sigma_rad);
              ++nees_n;
            }
          },
          p2))
    return e;

  const double n = static_cast<double>(p1.samples);
  r.offset_deg = offset * kDeg;
  r.rms_deg = std::sqrt(sq / n) * kDeg;
  r.max_deg = mx * kDeg;
  r.raw_rms_deg = std::sqrt(raw_sq / n) * kDeg;
  r.raw_max_deg = raw_max * kDeg;
  if (nees_n > 0) r.roll_nees_mean = nees / static_cast<double>(nees_n);
  if (truth && p1.has_truth_errors) {
    r.final_gyro_bias = p1.last_bias;
    r.final_gyro_scale_error = p1.last_scale;
    r.gyro_bias_error = p1.last_bias - p1.true_bias;
    r.gyro_scale_error_error = p1.last_scale - p1.true_scale;
  }
  if (!truth) {
    r.encoder_missed = p1.missed;
    r.encoder_doubled = p1.doubled;
    r.encoder_anomalies = p1.missed + p1.doubled;
    r.encoder_unscored = p1.unscored;
    r.encoder_lost_rows = p1.lost_rows;
    if (p1.third_differences.size() >= 20) {
      auto& d = p1.third_differences;
      const auto mid = d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2);
      std::nth_element(d.begin(), mid, d.end());
      // median |x| = 0.6745 sigma for a normal x; var(d3) = 20 var(jitter).
      r.edge_jitter_s = static_cast<double>(*mid) / 0.6744897501960817 / std::sqrt(20.0);
    }
    if (p1.sampled_edges > 0)
      r.edge_uncertainty_deg = p1.half_interval_sum / static_cast<double>(p1.sampled_edges) * kDeg;
    else
      r.edge_uncertainty_deg = 0.0;
  }
  return std::nullopt;
}

}  // namespace spinroll::eval
