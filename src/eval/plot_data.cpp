#include "spinroll/eval/plot_data.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "spinroll/core/angle.hpp"
#include "spinroll/core/circular_mean.hpp"
#include "spinroll/eval/encoder_edges.hpp"
#include "spinroll/eval/estimate_cursor.hpp"
#include "spinroll/io/csv_reader.hpp"
#include "spinroll/io/estimate_reader.hpp"
#include "spinroll/io/number_format.hpp"
#include "spinroll/io/sensor_log.hpp"

namespace spinroll::eval {
namespace {

using io::Channel;
constexpr double kDeg = 180.0 / std::numbers::pi;
constexpr double kFallbackZoom_s = 0.1;
constexpr std::size_t kRateSubsample = 4096;
// The health band of a whole-run panel: the run in this many equal spans (about one a
// pixel column of a 1200 px figure).
constexpr std::size_t kHealthBins = 1000;

std::string seconds(double t_s) {
  std::string s;
  io::append_shortest(s, t_s);
  return s;
}

/// An even subsample of a stream in constant memory: keeps every k-th value, doubling k
/// (and dropping every other kept value) whenever the buffer is full.
class EvenSubsample {
 public:
  explicit EvenSubsample(std::size_t capacity) : capacity_(std::max<std::size_t>(capacity, 2)) {
    kept_.reserve(capacity_);
  }

  void add(double v) {
    const std::size_t i = seen_++;
    if (i % stride_ != 0) return;
    if (kept_.size() == capacity_) {
      // kept_[j] is value j * stride_; keep the even j.
      std::size_t w = 0;
      for (std::size_t r = 0; r < kept_.size(); r += 2) kept_[w++] = kept_[r];
      kept_.resize(w);
      stride_ *= 2;
      if (i % stride_ != 0) return;
    }
    kept_.push_back(v);
  }

  [[nodiscard]] std::optional<double> median() const {
    if (kept_.empty()) return std::nullopt;
    std::vector<double> v = kept_;
    const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    return *mid;
  }

 private:
  std::size_t capacity_;
  std::vector<double> kept_;
  std::size_t seen_{0};
  std::size_t stride_{1};
};

/// The first pass over a log: its time span, columns and spin rate.
struct LogSurvey {
  TimeWindow run;
  std::optional<double> median_rate_rad_s;
  std::size_t rows{0};
  std::size_t header_line{0};
  std::array<bool, io::kChannelCount> has{};
  std::vector<std::string> unknown_columns;

  [[nodiscard]] bool column(Channel c) const { return has[static_cast<std::size_t>(c)]; }
};

std::optional<io::Error> survey_log(const std::string& path, LogSurvey& s) {
  io::SensorLogReader log;
  if (auto e = log.open(path)) return e;
  s = LogSurvey{};
  s.header_line = log.line();
  s.unknown_columns = log.unknown_columns();
  for (std::size_t i = 0; i < io::kChannelCount; ++i)
    s.has[i] = log.has_column(static_cast<Channel>(i));
  // The truth when there is one; the gyro's scale-factor error is a few per cent at most.
  const Channel rate = s.column(Channel::rate_true) ? Channel::rate_true : Channel::gyro_x;
  EvenSubsample rates(kRateSubsample);
  io::LogRow row;
  for (;;) {
    const io::ReadStatus st = log.next(row);
    if (st == io::ReadStatus::error) return log.error();
    if (st == io::ReadStatus::end) break;
    if (s.rows++ == 0) s.run.begin_s = row.t_s;
    s.run.end_s = row.t_s;
    if (row.has(rate)) rates.add(std::fabs(row[rate]));
  }
  s.median_rate_rad_s = rates.median();
  return std::nullopt;
}

/// The estimate columns the figure uses.
using io::EstimateReader;
using io::EstimateSample;

/// The first pass over an estimate: its time span (and its validity as far as `t` goes).
std::optional<io::Error> survey_estimate(const std::string& path, TimeWindow& span) {
  EstimateReader est;
  if (auto e = est.open(path, {.unwrapped = false, .times_only = true})) return e;
  EstimateSample s;
  std::optional<io::Error> error;
  bool first = true;
  while (est.next(s, error)) {
    if (first) span.begin_s = s.t_s;
    first = false;
    span.end_s = s.t_s;
  }
  return error;
}

/// Sums for ErrorSummary.
class ErrorAccumulator {
 public:
  void add(double error_deg) {
    ++n_;
    sum_sq_ += error_deg * error_deg;
    max_abs_ = std::max(max_abs_, std::fabs(error_deg));
  }
  [[nodiscard]] ErrorSummary summary() const {
    ErrorSummary s;
    s.samples = n_;
    s.rms_deg = n_ > 0 ? std::sqrt(sum_sq_ / static_cast<double>(n_)) : 0.0;
    s.max_abs_deg = max_abs_;
    return s;
  }

 private:
  std::size_t n_{0};
  double sum_sq_{0};
  double max_abs_{0};
};

/// Walks an estimate and its log together in time order: `on_log` sees every log row,
/// `on_estimate` every estimate row with the log row of the same time stamp (or null).
/// With `require_match`, an estimate row without one is invalid data.
template <typename OnEstimate, typename OnLog>
std::optional<io::Error> merge_pass(const std::string& est_path, const std::string& log_path,
                                    bool require_match, OnEstimate&& on_estimate, OnLog&& on_log) {
  EstimateReader est;
  if (auto e = est.open(est_path, {.unwrapped = false, .times_only = false})) return e;
  io::SensorLogReader log;
  if (auto e = log.open(log_path)) return e;
  io::LogRow row;
  bool have_row = false;
  const auto advance = [&]() -> std::optional<io::Error> {
    const io::ReadStatus st = log.next(row);
    if (st == io::ReadStatus::error) return log.error();
    have_row = st == io::ReadStatus::row;
    return std::nullopt;
  };
  if (auto e = advance()) return e;
  EstimateSample s;
  std::optional<io::Error> error;
  while (est.next(s, error)) {
    while (have_row && row.t_s < s.t_s) {
      on_log(row);
      if (auto e = advance()) return e;
    }
    const bool matched = have_row && row.t_s == s.t_s;
    if (!matched && require_match)
      return est.error_here("estimate row at t = " + seconds(s.t_s) +
                            " s has no row with that time in " + log_path);
    on_estimate(s, matched ? &row : nullptr);
    if (matched) {
      on_log(row);
      if (auto e = advance()) return e;
    }
  }
  if (error) return error;
  while (have_row) {
    on_log(row);
    if (auto e = advance()) return e;
  }
  return std::nullopt;
}

TimeWindow join(const TimeWindow& a, const TimeWindow& b) {
  return {std::min(a.begin_s, b.begin_s), std::max(a.end_s, b.end_s)};
}

/// Walks the log's encoder edges (eval/encoder_edges.hpp, counts corrected as `spinroll
/// evaluate` corrects them) with each estimate interpolated to the edge's time:
/// `visit(k, edge, error_rad)` for estimate k, the error wrapped, for every edge inside
/// that estimate. `anomalies` counts the missed and doubled counts found.
template <typename Visit>
std::optional<io::Error> edge_pass(const std::vector<std::string>& estimates,
                                   const std::string& log_path, int counts_per_rev, Visit&& visit,
                                   std::size_t& anomalies) {
  std::vector<EstimateCursor> cursors(estimates.size());
  for (std::size_t k = 0; k < estimates.size(); ++k)
    if (auto e = cursors[k].open(estimates[k])) return e;
  io::SensorLogReader log;
  if (auto e = log.open(log_path)) return e;
  EncoderEdgeFinder edges(counts_per_rev);
  io::LogRow row;
  std::optional<io::Error> error;
  for (;;) {
    const io::ReadStatus st = log.next(row);
    if (st == io::ReadStatus::error) return log.error();
    if (st == io::ReadStatus::end) break;
    const std::optional<EncoderEdge> edge = edges.add(row);
    if (!edge) continue;
    for (std::size_t k = 0; k < cursors.size(); ++k) {
      const std::optional<EstimateAt> at = cursors[k].at(edge->t_s, error);
      if (error) return error;
      if (at) visit(k, *edge, wrap_pi(at->roll_rad - edge->angle_rad));
    }
  }
  anomalies = edges.check().missed + edges.check().doubled;
  return std::nullopt;
}

/// RMS and largest absolute error with a known offset removed.
class OffsetErrors {
 public:
  explicit OffsetErrors(double offset_rad = 0) : offset_rad_(offset_rad) {}
  /// The error with the offset removed, wrapped, in degrees (also added to the sums when
  /// `scored`).
  double add(double error_rad, bool scored) {
    const double e = wrap_pi(error_rad - offset_rad_);
    if (scored) {
      ++n_;
      sum_sq_ += e * e;
      max_ = std::max(max_, std::fabs(e));
    }
    return e * kDeg;
  }
  [[nodiscard]] ReferenceScore score() const {
    ReferenceScore s;
    s.samples = n_;
    s.offset_deg = offset_rad_ * kDeg;
    s.rms_deg = n_ > 0 ? std::sqrt(sum_sq_ / static_cast<double>(n_)) * kDeg : 0.0;
    s.max_deg = max_ * kDeg;
    return s;
  }

 private:
  double offset_rad_;
  std::size_t n_{0};
  double sum_sq_{0};
  double max_{0};
};

}  // namespace

EnvelopeDecimator::EnvelopeDecimator(TimeWindow window, std::size_t max_points) noexcept
    : window_(window),
      bins_(std::max<std::size_t>(max_points / 2, 1)),
      bins_per_s_(window.length_s() > 0 ? static_cast<double>(bins_) / window.length_s() : 0.0) {}

void EnvelopeDecimator::add(double t_s, double value) {
  if (!window_.contains(t_s)) return;
  const double position = (t_s - window_.begin_s) * bins_per_s_;
  const std::size_t bin =
      position >= static_cast<double>(bins_ - 1) ? bins_ - 1 : static_cast<std::size_t>(position);
  if (count_ > 0 && bin != bin_) flush_bin();
  if (count_ == 0) {
    bin_ = bin;
    min_t_ = max_t_ = t_s;
    min_v_ = max_v_ = value;
    count_ = 1;
    return;
  }
  ++count_;
  // The first smallest and the last largest: a bin of two samples keeps both.
  if (value < min_v_) {
    min_t_ = t_s;
    min_v_ = value;
  }
  if (value >= max_v_) {
    max_t_ = t_s;
    max_v_ = value;
  }
}

void EnvelopeDecimator::flush_bin() {
  if (count_ == 0) return;
  const auto push = [this](double t, double v) {
    out_.t_s.push_back(t);
    out_.value.push_back(v);
  };
  if (min_t_ == max_t_) {
    push(min_t_, min_v_);
  } else if (min_t_ < max_t_) {
    push(min_t_, min_v_);
    push(max_t_, max_v_);
  } else {
    push(max_t_, max_v_);
    push(min_t_, min_v_);
  }
  count_ = 0;
}

Series EnvelopeDecimator::finish() {
  flush_bin();
  Series s = std::move(out_);
  out_ = Series{};
  return s;
}

TimeWindow default_zoom(const TimeWindow& run, double start_s, std::optional<double> rate_rad_s,
                        double revolutions) {
  double begin = run.begin_s + start_s;
  if (!(begin < run.end_s)) begin = run.begin_s;
  double length = kFallbackZoom_s;
  if (rate_rad_s && std::isfinite(*rate_rad_s) && *rate_rad_s > 0 && revolutions > 0)
    length = revolutions * kTwoPi<double> / *rate_rad_s;
  return {begin, std::min(begin + length, run.end_s)};
}

std::optional<io::Error> read_signals_figure(const std::string& log_path,
                                             const PlotOptions& options, SignalsFigure& figure) {
  LogSurvey survey;
  if (auto e = survey_log(log_path, survey)) return e;
  figure = SignalsFigure{};
  figure.run = survey.run;
  figure.median_rate_rad_s = survey.median_rate_rad_s;
  figure.rows = survey.rows;
  figure.unknown_columns = survey.unknown_columns;
  figure.zoom = options.zoom ? *options.zoom
                             : default_zoom(survey.run, options.zoom_start_s,
                                            survey.median_rate_rad_s, options.zoom_revolutions);

  struct Feed {
    Channel channel;
    bool whole_run;
    Series SignalsFigure::*target;
  };
  static constexpr std::array<Feed, 10> kFeeds{{
      {Channel::gyro_x, true, &SignalsFigure::gyro_x_rad_s},
      {Channel::rate_true, true, &SignalsFigure::rate_true_rad_s},
      {Channel::mag_x, false, &SignalsFigure::mag_x},
      {Channel::mag_y, false, &SignalsFigure::mag_y},
      {Channel::mag_z, false, &SignalsFigure::mag_z},
      {Channel::acc_y, false, &SignalsFigure::acc_y_m_s2},
      {Channel::acc_z, false, &SignalsFigure::acc_z_m_s2},
      {Channel::light_1, false, &SignalsFigure::light_1},
      {Channel::light_2, false, &SignalsFigure::light_2},
      {Channel::encoder, false, &SignalsFigure::encoder_counts},
  }};
  if (std::none_of(kFeeds.begin(), kFeeds.end(),
                   [&](const Feed& f) { return survey.column(f.channel); })) {
    io::Error e;
    e.file = log_path;
    e.line = survey.header_line;
    e.message =
        "nothing to plot: the log has none of the columns gyro_x, rate_true, mag_x, "
        "mag_y, mag_z, acc_y, acc_z, light_1, light_2, encoder";
    return e;
  }

  std::vector<EnvelopeDecimator> decimators;
  decimators.reserve(kFeeds.size());
  for (const Feed& f : kFeeds)
    decimators.emplace_back(f.whole_run ? figure.run : figure.zoom,
                            f.whole_run ? options.max_points : options.max_zoom_points);

  io::SensorLogReader log;
  if (auto e = log.open(log_path)) return e;
  io::LogRow row;
  for (;;) {
    const io::ReadStatus st = log.next(row);
    if (st == io::ReadStatus::error) return log.error();
    if (st == io::ReadStatus::end) break;
    for (std::size_t i = 0; i < kFeeds.size(); ++i)
      if (row.has(kFeeds[i].channel)) decimators[i].add(row.t_s, row[kFeeds[i].channel]);
  }
  for (std::size_t i = 0; i < kFeeds.size(); ++i)
    figure.*(kFeeds[i].target) = decimators[i].finish();
  return std::nullopt;
}

HealthBands::HealthBands(const TimeWindow& run, std::size_t bins)
    : run_(run), worst_(std::max<std::size_t>(bins, 1), 0xff) {}

void HealthBands::add(double t_s, Health h) {
  const double length = run_.length_s();
  const double at = length > 0 ? (t_s - run_.begin_s) / length : 0.0;
  const auto n = worst_.size();
  const auto i = static_cast<std::size_t>(
      std::clamp(at * static_cast<double>(n), 0.0, static_cast<double>(n - 1)));
  const auto code = static_cast<std::uint8_t>(h);
  worst_[i] = worst_[i] == 0xff ? code : std::max(worst_[i], code);
}

std::vector<HealthSpan> HealthBands::finish() const {
  std::vector<HealthSpan> spans;
  const double width = run_.length_s() / static_cast<double>(worst_.size());
  for (std::size_t i = 0; i < worst_.size(); ++i) {
    const std::uint8_t w = worst_[i];
    if (w == 0xff || w == static_cast<std::uint8_t>(Health::ok)) continue;
    const double begin = run_.begin_s + width * static_cast<double>(i);
    const double end = begin + width;
    if (!spans.empty() && spans.back().state == static_cast<Health>(w) &&
        spans.back().end_s >= begin - 0.5 * width)
      spans.back().end_s = end;
    else
      spans.push_back({begin, end, static_cast<Health>(w)});
  }
  return spans;
}

std::optional<io::Error> read_estimate_figure(const std::string& estimate_path,
                                              const std::string& log_path,
                                              const std::string& baseline_path,
                                              const PlotOptions& options, EstimateFigure& figure) {
  // Pass 1: every input's time span and validity, before the longer passes.
  LogSurvey survey;
  if (auto e = survey_log(log_path, survey)) return e;
  TimeWindow estimate_span;
  if (auto e = survey_estimate(estimate_path, estimate_span)) return e;
  TimeWindow baseline_span;
  if (!baseline_path.empty())
    if (auto e = survey_estimate(baseline_path, baseline_span)) return e;

  figure = EstimateFigure{};
  figure.run = join(survey.run, estimate_span);
  figure.settle_time_s = survey.run.begin_s + options.settle_s;
  figure.median_rate_rad_s = survey.median_rate_rad_s;
  figure.has_truth = survey.column(Channel::roll_true);
  figure.has_baseline = !baseline_path.empty() && figure.has_truth;
  figure.unknown_columns = survey.unknown_columns;
  figure.zoom = options.zoom ? *options.zoom
                             : default_zoom(survey.run, options.settle_s, survey.median_rate_rad_s,
                                            options.zoom_revolutions);

  const auto run_curve = [&] { return EnvelopeDecimator(figure.run, options.max_points); };
  const auto zoom_curve = [&] { return EnvelopeDecimator(figure.zoom, options.max_zoom_points); };

  // Pass 2: the estimate and the log together.
  EnvelopeDecimator roll_true = zoom_curve(), roll_mag = zoom_curve(), roll = zoom_curve();
  EnvelopeDecimator error = run_curve(), sigma3 = run_curve();
  EnvelopeDecimator bias = run_curve(), bias_true = run_curve();
  EnvelopeDecimator scale = run_curve(), scale_true = run_curve();
  ErrorAccumulator error_sums;
  HealthBands health(figure.run, kHealthBins);
  const double settle_t = figure.settle_time_s;
  const bool truth = figure.has_truth;

  const auto on_estimate = [&](const EstimateSample& s, const io::LogRow* row) {
    roll.add(s.t_s, s.roll_rad * kDeg);
    if (s.health) health.add(s.t_s, *s.health);
    if (s.sigma_rad) {
      const double band_deg = 3.0 * *s.sigma_rad * kDeg;
      sigma3.add(s.t_s, band_deg);
      if (s.t_s >= settle_t)
        figure.roll_3sigma_max_deg = std::max(figure.roll_3sigma_max_deg, band_deg);
    }
    if (s.bias_rad_s) bias.add(s.t_s, *s.bias_rad_s);
    if (s.scale_error) scale.add(s.t_s, *s.scale_error);
    if (row != nullptr && row->has(Channel::roll_true)) {
      const double e_deg = wrap_pi(s.roll_rad - (*row)[Channel::roll_true]) * kDeg;
      error.add(s.t_s, e_deg);
      if (s.t_s >= settle_t) error_sums.add(e_deg);
    }
  };
  const auto on_log = [&](const io::LogRow& row) {
    if (row.has(Channel::roll_true))
      roll_true.add(row.t_s, wrap_pi(row[Channel::roll_true]) * kDeg);
    if (row.has(Channel::mag_y) && row.has(Channel::mag_z))
      roll_mag.add(row.t_s, std::atan2(-row[Channel::mag_z], row[Channel::mag_y]) * kDeg);
    if (row.has(Channel::gyro_bias_true)) bias_true.add(row.t_s, row[Channel::gyro_bias_true]);
    if (row.has(Channel::gyro_scale_error_true))
      scale_true.add(row.t_s, row[Channel::gyro_scale_error_true]);
  };
  if (auto e = merge_pass(estimate_path, log_path, truth, on_estimate, on_log)) return e;
  figure.roll_true_deg = roll_true.finish();
  figure.roll_mag_deg = roll_mag.finish();
  figure.roll_deg = roll.finish();
  figure.roll_error_deg = error.finish();
  figure.roll_3sigma_deg = sigma3.finish();
  figure.gyro_bias_rad_s = bias.finish();
  figure.gyro_bias_true_rad_s = bias_true.finish();
  figure.gyro_scale_error = scale.finish();
  figure.gyro_scale_error_true = scale_true.finish();
  figure.error = error_sums.summary();
  figure.unhealthy = health.finish();

  // Pass 3: the baseline's error.
  if (figure.has_baseline) {
    EnvelopeDecimator baseline_error = run_curve();
    ErrorAccumulator baseline_sums;
    const auto on_baseline = [&](const EstimateSample& s, const io::LogRow* row) {
      if (row == nullptr || !row->has(Channel::roll_true)) return;
      const double e_deg = wrap_pi(s.roll_rad - (*row)[Channel::roll_true]) * kDeg;
      baseline_error.add(s.t_s, e_deg);
      if (s.t_s >= settle_t) baseline_sums.add(e_deg);
    };
    if (auto e = merge_pass(baseline_path, log_path, true, on_baseline, [](const io::LogRow&) {}))
      return e;
    figure.baseline_roll_error_deg = baseline_error.finish();
    figure.baseline_error = baseline_sums.summary();
  }
  return std::nullopt;
}

std::optional<io::Error> read_complex_figure(const std::string& complex_path,
                                             const std::string& magnetometer_path,
                                             const std::string& log_path,
                                             const PlotOptions& options, ComplexFigure& figure) {
  return read_complex_figure(complex_path, magnetometer_path, std::string(), log_path, options,
                             figure);
}

std::optional<io::Error> read_complex_figure(const std::string& complex_path,
                                             const std::string& magnetometer_path,
                                             const std::string& smoothed_path,
                                             const std::string& log_path,
                                             const PlotOptions& options, ComplexFigure& figure) {
  // Pass 1: every input's time span and validity, and the references the log has.
  LogSurvey survey;
  if (auto e = survey_log(log_path, survey)) return e;
  std::vector<std::string> estimates{complex_path};
  if (!magnetometer_path.empty()) estimates.push_back(magnetometer_path);
  if (!smoothed_path.empty()) estimates.push_back(smoothed_path);
  TimeWindow span = survey.run;
  for (const std::string& path : estimates) {
    TimeWindow s;
    if (auto e = survey_estimate(path, s)) return e;
    span = join(span, s);
  }
  figure = ComplexFigure{};
  figure.run = span;
  figure.settle_time_s = survey.run.begin_s + options.settle_s;
  figure.median_rate_rad_s = survey.median_rate_rad_s;
  figure.has_truth = survey.column(Channel::roll_true);
  figure.has_encoder = survey.column(Channel::encoder);
  figure.unknown_columns = survey.unknown_columns;
  if (!figure.has_truth && !figure.has_encoder) {
    io::Error e;
    e.file = log_path;
    e.line = survey.header_line;
    e.column = 1;
    e.message = "no reference to compare with: the log has neither roll_true nor encoder";
    return e;
  }
  figure.zoom = options.zoom ? *options.zoom
                             : default_zoom(survey.run, options.settle_s, survey.median_rate_rad_s,
                                            options.zoom_revolutions);
  const double settle_t = figure.settle_time_s;
  const std::size_t n = estimates.size();

  // Pass 2: each estimate's offsets against the truth and the encoder.
  std::vector<CircularMean> truth_mean(n), edge_mean(n);
  if (figure.has_truth) {
    for (std::size_t k = 0; k < n; ++k) {
      const auto on_estimate = [&](const EstimateSample& s, const io::LogRow* row) {
        if (row != nullptr && row->has(Channel::roll_true) && s.t_s >= settle_t)
          truth_mean[k].add(wrap_pi(s.roll_rad - (*row)[Channel::roll_true]));
      };
      if (auto e = merge_pass(estimates[k], log_path, true, on_estimate, [](const io::LogRow&) {}))
        return e;
    }
  }
  std::size_t anomalies = 0;
  if (figure.has_encoder) {
    const auto on_edge = [&](std::size_t k, const EncoderEdge& edge, double error_rad) {
      if (edge.t_s >= settle_t) edge_mean[k].add(error_rad);
    };
    if (auto e = edge_pass(estimates, log_path, options.encoder_counts_per_rev, on_edge, anomalies))
      return e;
  }

  // Pass 3: the curves, with the offsets removed.
  std::vector<ComplexCurves> curves(n);
  const auto run_curve = [&] { return EnvelopeDecimator(figure.run, options.max_points); };
  const auto zoom_curve = [&] { return EnvelopeDecimator(figure.zoom, options.max_zoom_points); };
  const double truth_shift = truth_mean[0].mean_rad();
  const double edge_shift = edge_mean[0].mean_rad();
  for (std::size_t k = 0; k < n; ++k) {
    EnvelopeDecimator roll = zoom_curve(), error = run_curve(), roll_true = zoom_curve();
    OffsetErrors sums(truth_mean[k].mean_rad());
    const auto on_estimate = [&](const EstimateSample& s, const io::LogRow* row) {
      roll.add(s.t_s, s.roll_rad * kDeg);
      if (row != nullptr && row->has(Channel::roll_true))
        error.add(s.t_s,
                  sums.add(wrap_pi(s.roll_rad - (*row)[Channel::roll_true]), s.t_s >= settle_t));
    };
    const auto on_log = [&](const io::LogRow& row) {
      if (k == 0 && row.has(Channel::roll_true))
        roll_true.add(row.t_s, wrap_pi(row[Channel::roll_true] + truth_shift) * kDeg);
    };
    if (auto e = merge_pass(estimates[k], log_path, figure.has_truth, on_estimate, on_log))
      return e;
    curves[k].roll_deg = roll.finish();
    curves[k].truth_error_deg = error.finish();
    if (figure.has_truth) curves[k].truth = sums.score();
    if (k == 0) figure.roll_true_deg = roll_true.finish();
  }
  if (figure.has_encoder) {
    std::vector<EnvelopeDecimator> errors;
    std::vector<OffsetErrors> sums;
    for (std::size_t k = 0; k < n; ++k) {
      errors.push_back(run_curve());
      sums.emplace_back(edge_mean[k].mean_rad());
    }
    EnvelopeDecimator reference = zoom_curve();
    const auto on_edge = [&](std::size_t k, const EncoderEdge& edge, double error_rad) {
      errors[k].add(edge.t_s, sums[k].add(error_rad, edge.t_s >= settle_t));
      if (k != 0) return;
      ++figure.encoder_edges;
      reference.add(edge.t_s, wrap_pi(edge.angle_rad + edge_shift) * kDeg);
    };
    if (auto e = edge_pass(estimates, log_path, options.encoder_counts_per_rev, on_edge, anomalies))
      return e;
    for (std::size_t k = 0; k < n; ++k) {
      curves[k].edge_error_deg = errors[k].finish();
      curves[k].encoder = sums[k].score();
    }
    figure.encoder_deg = reference.finish();
    figure.encoder_anomalies = anomalies;
  }
  figure.complex = std::move(curves[0]);
  if (!magnetometer_path.empty()) figure.magnetometer = std::move(curves[1]);
  if (!smoothed_path.empty()) figure.smoothed = std::move(curves[n - 1]);
  return std::nullopt;
}

}  // namespace spinroll::eval
