#include "spinroll/eval/evaluate.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <optional>

#include "spinroll/core/angle.hpp"
#include "spinroll/core/circular_mean.hpp"
#include "spinroll/eval/encoder_edges.hpp"
#include "spinroll/eval/estimate_cursor.hpp"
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
  EncoderCountCheck encoder;
  std::optional<double> edge_jitter_s;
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
    visit({wrap_pi(s.roll_rad - row[Channel::roll_true]), s.sigma_rad.value_or(0.0),
           s.sigma_rad.has_value()});
  }
  return error;
}

/// Against the encoder: the estimate interpolated to each edge's time, the edges' counts
/// corrected for missed and doubled counts (eval/encoder_edges.hpp).
std::optional<io::Error> encoder_pass(const std::string& est_path, const std::string& log_path,
                                      double settle_s, int counts_per_rev, const Visitor& visit,
                                      PassResult& out) {
  EstimateCursor est;
  if (auto e = est.open(est_path)) return e;
  io::SensorLogReader log;
  if (auto e = log.open(log_path)) return e;
  EncoderEdgeFinder edges(counts_per_rev);
  io::LogRow row;
  std::optional<double> t0;
  std::optional<io::Error> error;
  for (;;) {
    const io::ReadStatus st = log.next(row);
    if (st == io::ReadStatus::error) return log.error();
    if (st == io::ReadStatus::end) break;
    if (!t0) t0 = row.t_s;
    const std::optional<EncoderEdge> edge = edges.add(row);
    if (!edge) continue;
    const std::optional<EstimateAt> at = est.at(edge->t_s, error);
    if (error) return error;
    if (!at) continue;  // outside the estimate
    if (edge->t_s < *t0 + settle_s) continue;
    if (!edge->captured) {
      out.half_interval_sum += edge->half_interval_s * std::fabs(at->row_roll_change_rad) /
                               std::max(at->row_interval_s, 1e-12);
      ++out.sampled_edges;
    }
    ++out.samples;
    visit({wrap_pi(at->roll_rad - edge->angle_rad), at->sigma_rad.value_or(0.0),
           at->sigma_rad.has_value()});
  }
  out.encoder = edges.check();
  out.edge_jitter_s = edges.edge_jitter_s();
  return std::nullopt;
}

}  // namespace

std::optional<std::string> EvaluationOptions::validate() const {
  if (!(settle_s >= 0.0) || !std::isfinite(settle_s))
    return "settle_s must be a finite number of seconds, 0 or more";
  if (encoder_counts_per_rev < 1 || encoder_counts_per_rev > 1'000'000'000)
    return "counts_per_rev must be 1 to 10^9";
  if (reference != "auto" && reference != "truth" && reference != "encoder")
    return "reference must be 'auto', 'truth' or 'encoder', not '" + reference.substr(0, 32) + "'";
  return std::nullopt;
}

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
        e.message = std::string("no ") + (want_truth ? "roll_true" : "encoder") +
                    " column to evaluate against";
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
  CircularMean mean;
  double raw_sq = 0, raw_max = 0;
  PassResult p1;
  const auto first_pass = [&] {
    mean = CircularMean{};
    raw_sq = raw_max = 0;
    p1 = PassResult{};
    return pass(
        [&](const Scored& s) {
          mean.add(s.error_rad);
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
  const double offset = mean.mean_rad();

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
    r.encoder_missed = p1.encoder.missed;
    r.encoder_doubled = p1.encoder.doubled;
    r.encoder_anomalies = p1.encoder.missed + p1.encoder.doubled;
    r.encoder_unscored = p1.encoder.unscored;
    r.encoder_lost_rows = p1.encoder.lost_rows;
    r.edge_jitter_s = p1.edge_jitter_s;
    if (p1.sampled_edges > 0)
      r.edge_uncertainty_deg = p1.half_interval_sum / static_cast<double>(p1.sampled_edges) * kDeg;
    else
      r.edge_uncertainty_deg = 0.0;
  }
  return std::nullopt;
}

}  // namespace spinroll::eval
