#include "spinroll/campaign/run.hpp"

#include <Eigen/Cholesky>
#include <charconv>
#include <cmath>
#include <deque>
#include <memory>
#include <numbers>

#include "spinroll/core/angle.hpp"
#include "spinroll/core/circular_mean.hpp"
#include "spinroll/estimation/estimate_log.hpp"
#include "spinroll/io/number_format.hpp"

namespace spinroll::campaign {
namespace {

using io::Channel;
constexpr double kDeg = 180.0 / std::numbers::pi;

/// `v` as the sensor log's text holds it: rounded to `decimals` decimals (the log writer's
/// fixed format) and read back. n / 10^d of an integer n below 2^53 is the correctly rounded
/// double of the decimal text, as a reader's parse is; beyond that the text is made and read.
double as_logged(double v, int decimals) {
  static constexpr double kPow10[] = {1.0, 1e1, 1e2, 1e3,  1e4,  1e5, 1e6,
                                      1e7, 1e8, 1e9, 1e10, 1e11, 1e12};
  const double scaled = v * kPow10[decimals];
  if (!std::isfinite(scaled) || std::fabs(scaled) >= 9.0e18) return v;  // written exactly
  const std::int64_t n = std::llround(scaled);
  if (std::llabs(n) < (std::int64_t{1} << 53)) return static_cast<double>(n) / kPow10[decimals];
  char buf[io::kMaxNumberChars];
  char* end = io::format_fixed(buf, v, decimals);
  double back = v;
  (void)std::from_chars(buf, end, back);
  return back;
}

struct Truth {
  double t_s;
  double roll_rad;
  double bias_rad_s;
  double scale_error;
  bool has_errors;
};

/// The scenario's rows, simulated on demand: what the estimator reads (the truth columns
/// taken off, as a log reader does) and, kept aside for scoring, each gyro row's truth.
/// Rewinding starts a fresh simulator with the same seed: the same rows again.
class SimulatedLog final : public RowSource {
 public:
  SimulatedLog(const sim::Scenario& s, const sim::ReferenceFields& f, std::uint64_t seed)
      : scenario_(s), fields_(f), seed_(seed) {
    start();
    for (const Channel c : sim_->columns()) columns_ |= 1u << static_cast<unsigned>(c);
    for (const Channel c : {Channel::roll_true, Channel::rate_true, Channel::gyro_bias_true,
                            Channel::gyro_scale_error_true})
      truth_mask_ |= 1u << static_cast<unsigned>(c);
  }

  io::ReadStatus next(io::LogRow& row) override {
    if (!sim_->next(row)) return io::ReadStatus::end;
    if (!first_t_) first_t_ = row.t_s;
    for (std::size_t i = 0; i < io::kChannelCount; ++i) {
      if (!((row.mask >> i) & 1u)) continue;
      const auto c = static_cast<Channel>(i);
      double& v = row.value[i];
      v = c == Channel::encoder ? std::round(v) : as_logged(v, c == Channel::roll_true ? 12 : 9);
    }
    if (row.has(Channel::gyro_x)) {
      const bool errors =
          row.has(Channel::gyro_bias_true) && row.has(Channel::gyro_scale_error_true);
      truth_.push_back({row.t_s, row[Channel::roll_true],
                        errors ? row[Channel::gyro_bias_true] : 0.0,
                        errors ? row[Channel::gyro_scale_error_true] : 0.0, errors});
    }
    row.mask &= ~truth_mask_;
    return io::ReadStatus::row;
  }
  bool has_magnetometer() const override {
    const std::uint32_t mag = (1u << static_cast<unsigned>(Channel::mag_y)) |
                              (1u << static_cast<unsigned>(Channel::mag_z));
    return (columns_ & mag) == mag;
  }
  bool can_rewind() const override { return true; }
  bool rewind() override {
    start();
    return true;
  }

  /// The truth of the estimate row at `t_s` (the gyro rows' truth is kept in order).
  const Truth* truth_at(double t_s) {
    while (!truth_.empty() && truth_.front().t_s < t_s) truth_.pop_front();
    if (truth_.empty() || truth_.front().t_s != t_s) return nullptr;
    current_ = truth_.front();
    truth_.pop_front();
    return &current_;
  }
  [[nodiscard]] double first_t() const noexcept { return first_t_.value_or(0.0); }

 private:
  void start() {
    sim_ = std::make_unique<sim::Simulator>(scenario_, seed_, fields_);
    truth_.clear();
    first_t_.reset();
  }

  const sim::Scenario& scenario_;
  const sim::ReferenceFields& fields_;
  std::uint64_t seed_;
  std::unique_ptr<sim::Simulator> sim_;
  std::uint32_t columns_{0};
  std::uint32_t truth_mask_{0};
  std::deque<Truth> truth_;
  Truth current_{};
  std::optional<double> first_t_;
};

struct Scored {
  double error_rad;
  double sigma_rad;
};

/// Scores each estimate row against its truth as `spinroll evaluate` does (rows from the
/// first time stamp plus the settling time on), and picks the rows nearest the instants.
class Scorer final : public EstimateSink {
 public:
  Scorer(SimulatedLog& log, const RunOptions& o) : log_(log), options_(o) {}

  void row(const EstimateRow& e) override {
    const Truth* truth = log_.truth_at(e.t_s);
    if (truth == nullptr) {
      if (!error_) error_ = "an estimate row at t = " + std::to_string(e.t_s) + " s has no truth";
      return;
    }
    last_ = e;
    last_truth_ = *truth;
    have_last_ = true;
    const double start = log_.first_t() + options_.settle_s;
    const double err = wrap_pi(e.roll_unwrapped_rad - truth->roll_rad);
    double nis_here = kNaN;
    if (e.mag.accepted()) nis_here = e.mag.nis();
    if (!(e.t_s < start)) {
      scored_.push_back({err, e.roll_sigma_rad});
      if (e.mag.accepted()) nis_sum_ += e.mag.nis(), ++nis_n_;
      if (e.optical.accepted()) nis_sum_ += e.optical.nis(), ++nis_n_;
    }
    // The instants: the row nearest each one (this row or the one before).
    const Instant here{e.t_s, err, e.roll_sigma_rad, nis_here};
    if (!next_instant_) next_instant_ = start;
    while (e.t_s >= *next_instant_) {
      const bool take_prev = have_prev_ && (*next_instant_ - prev_.t_s) < (e.t_s - *next_instant_);
      const Instant& pick = take_prev ? prev_ : here;
      if (instants_.empty() || instants_.back().t_s != pick.t_s) instants_.push_back(pick);
      ++instant_k_;
      *next_instant_ = start + static_cast<double>(instant_k_) * options_.nees_interval_s;
    }
    if (have_prev_) step_s_ = e.t_s - prev_.t_s;
    prev_ = here;
    have_prev_ = true;
  }

  /// The last instant when the log ends within half a row of it.
  void finish() {
    if (have_prev_ && next_instant_ && *next_instant_ - prev_.t_s <= 0.5 * step_s_ &&
        (instants_.empty() || instants_.back().t_s != prev_.t_s))
      instants_.push_back(prev_);
  }

  SimulatedLog& log_;
  const RunOptions& options_;
  std::optional<std::string> error_;
  std::vector<Scored> scored_;
  std::vector<Instant> instants_;
  double nis_sum_{0};
  std::size_t nis_n_{0};
  EstimateRow last_{};
  Truth last_truth_{};
  bool have_last_{false};

 private:
  std::optional<double> next_instant_;
  std::size_t instant_k_{0};
  Instant prev_{};
  bool have_prev_{false};
  double step_s_{0};
};

}  // namespace

RunResult run_one(const sim::Scenario& scenario, const sim::ReferenceFields& fields,
                  std::uint64_t seed, const EstimatorSettings& settings,
                  const RunOptions& options) {
  RunResult r;
  SimulatedLog log(scenario, fields, seed);
  Scorer scorer(log, options);
  EstimateSummary summary;
  if (auto e = estimate_rows(log, settings, scorer, summary)) {
    r.message = e->to_string();
    return r;
  }
  scorer.finish();
  if (scorer.error_) {
    r.message = *scorer.error_;
    return r;
  }
  r.counts = summary.counts;
  r.samples = scorer.scored_.size();
  if (r.samples == 0 || !scorer.have_last_) {
    r.message = "nothing to score: no row after the settling time";
    return r;
  }

  // As evaluate(): the circular mean of the error, then the error with it removed.
  CircularMean mean;
  double raw_sq = 0;
  for (const Scored& s : scorer.scored_) {
    mean.add(s.error_rad);
    raw_sq += s.error_rad * s.error_rad;
  }
  const double offset = mean.mean_rad();
  double sq = 0, mx = 0, nees = 0;
  std::size_t nees_n = 0;
  for (const Scored& s : scorer.scored_) {
    const double err = wrap_pi(s.error_rad - offset);
    sq += err * err;
    mx = std::max(mx, std::fabs(err));
    if (s.sigma_rad > 0) {
      nees += err * err / (s.sigma_rad * s.sigma_rad);
      ++nees_n;
    }
  }
  const double n = static_cast<double>(r.samples);
  r.offset_deg = offset * kDeg;
  r.rms_deg = std::sqrt(sq / n) * kDeg;
  r.max_deg = mx * kDeg;
  r.raw_rms_deg = std::sqrt(raw_sq / n) * kDeg;
  if (nees_n > 0) r.roll_nees_mean = nees / static_cast<double>(nees_n);
  if (scorer.nis_n_ > 0) r.nis_mean = scorer.nis_sum_ / static_cast<double>(scorer.nis_n_);

  const EstimateRow& last = scorer.last_;
  const Truth& truth = scorer.last_truth_;
  if (truth.has_errors) {
    r.gyro_bias_error = last.gyro_bias_rad_s - truth.bias_rad_s;
    r.gyro_scale_error_error = last.gyro_scale_error - truth.scale_error;
  }
  // The final state's error with the filter's own final estimates (those the final
  // covariance belongs to; the last row's are from before that row's updates).
  if (truth.has_errors)
    r.final_error = {wrap_pi(last.roll_unwrapped_rad - truth.roll_rad),
                     summary.final_errors.scale_error - truth.scale_error,
                     summary.final_errors.bias_rad_s - truth.bias_rad_s};
  r.final_covariance = summary.final_covariance;
  r.final_roll_sigma_rad = summary.final_roll_sigma_rad;
  Eigen::Vector3d e = r.final_error;
  e(0) = wrap_pi(e(0) - offset);
  if (e.allFinite()) r.final_nees = e.dot(r.final_covariance.ldlt().solve(e));

  r.instants = std::move(scorer.instants_);
  r.nees_series.reserve(r.instants.size());
  for (const Instant& i : r.instants) {
    const double err = wrap_pi(i.error_rad - offset);
    r.nees_series.push_back(i.sigma_rad > 0 ? err * err / (i.sigma_rad * i.sigma_rad) : kNaN);
  }

  const bool finite = std::isfinite(r.rms_deg) && std::isfinite(r.max_deg) &&
                      (!truth.has_errors || (std::isfinite(r.gyro_bias_error) &&
                                             std::isfinite(r.gyro_scale_error_error)));
  r.status = (!finite || r.max_deg > options.diverged_deg) ? RunStatus::diverged : RunStatus::ok;
  return r;
}

}  // namespace spinroll::campaign
