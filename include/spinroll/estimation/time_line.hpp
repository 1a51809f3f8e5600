// The state's time line that every estimator of a log shares (the filter and the
// baselines): the filter moves on gyro rows only (GyroFusion, with the saturation hold
// when attached); a correction on a row of its own is referred to the state's instant
// through the row's FusionView, and each gyro row's estimate is the state brought forward
// to the row's stamp, with the corrections made since the last gyro row.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "spinroll/core/estimate.hpp"
#include "spinroll/core/health.hpp"
#include "spinroll/core/roll_filter.hpp"
#include "spinroll/core/samples.hpp"
#include "spinroll/estimation/settings.hpp"
#include "spinroll/estimation/tuning.hpp"
#include "spinroll/sources/fusion.hpp"
#include "spinroll/sources/gyro/fusion.hpp"

namespace spinroll {

/// The counts every estimator has: its rows, and the gyro module's.
struct TimeLineCounts : GyroCounts {
  std::uint64_t rows{0};
  std::uint64_t gyro_rows{0};
  std::uint64_t gyro_gaps{0};  ///< gyro intervals long enough to be gaps (rate unknown over them)
  /// The gyro rows in each health state (core/health.hpp), and the first stamp of each.
  std::array<std::uint64_t, kHealthStates> health_rows{};
  std::array<double, kHealthStates> health_first_t_s{};
  /// The scored rows not `ok` (what `estimate --strict` refuses: after the first `ok` row,
  /// or after the first 10 s whatever came before), and the first stamp of them.
  std::uint64_t unhealthy_scored{0};
  double first_unhealthy_scored_t_s{0};
};

/// The estimate's diagnostics are double whatever the filter's scalar.
template <typename T>
[[nodiscard]] UpdateDiagnostics<double> widened(const UpdateDiagnostics<T>& d) noexcept {
  return {static_cast<double>(d.innovation), static_cast<double>(d.innovation_variance),
          static_cast<double>(d.test_ratio), d.status};
}

template <typename T>
class GyroTimeLine {
 public:
  /// What advance() did with a row.
  enum class Step : std::uint8_t {
    waiting,  ///< before the first gyro row: nothing moves
    started,  ///< the first gyro row: the filter starts with the prior gyro errors
    moved,    ///< a later row: on a gyro row the filter predicted to it
  };

  /// `saturation_hold`: a saturated gyro is held (the filter's mode; the baselines
  /// integrate what the gyro gives).
  GyroTimeLine(const EstimatorSettings& settings, const Tuning& tuning, bool saturation_hold);

  /// Moves the time line to `row` (rows in time order). In the header, as estimate(): once
  /// a row each, inlined into the estimators.
  Step advance(const SampleRow& row) {
    ++rows_;
    t_row_ = row.t_s;
    step_s_ = T(0);
    Step step = Step::moved;
    if (!started_) {
      // Before the first gyro sample only an absolute roll can be kept for the start.
      if (!row.has_gyro) return Step::waiting;
      filter_.initialise(T(0), initial_errors_, static_cast<T>(row.gyro_rad_s));
      started_ = true;
      last_t_ = row.t_s;
      step = Step::started;
    } else if (row.has_gyro) {
      // The state moves on gyro rows only; a correction on a row of its own is referred to
      // the state's instant (offset_s), so the gyro is never held over part of its interval.
      const double dt = row.t_s - last_t_;
      const double rate_before = static_cast<double>(filter_.rate());
      if (gyro_.predict(filter_, row.gyro(), static_cast<T>(dt)))
        pending_.sources |= kGyroSaturated;
      const double rate_after = static_cast<double>(filter_.rate());
      if (dt > gap_s_)
        gyro_gap(dt, rate_after - rate_before);
      else if (dt > 0.0)
        follow_acceleration(dt, rate_after);
      last_t_ = row.t_s;
      step_s_ = static_cast<T>(dt);
    }
    ahead_s_ = static_cast<T>(row.t_s - last_t_ + static_cast<double>(gyro_.delay_s()));
    return step;
  }
  /// The filter as the sources see it at the row advance() moved to.
  [[nodiscard]] FusionView<T> view(const SampleRow& row) noexcept {
    FusionView<T> v{filter_, row.t_s, last_t_, ahead_s_, gyro_.psi_rad(), gate_sigma_};
    v.after_gyro_gap = gaps_ > 0;
    // A correction far after the last gyro row (inside a gyro gap): the rate may have
    // changed since, by up to the acceleration's bound, over the offset from the state.
    if (row.t_s - last_t_ > gap_s_) {
      const double a = static_cast<double>(ahead_s_);
      const double s = acceleration_bound() * a * a / 2.0;
      v.extrapolation_variance = static_cast<T>(s * s);
    }
    return v;
  }
  /// The interval the filter predicted over at this row, s (0 on rows without a gyro
  /// sample and on the first).
  [[nodiscard]] T step_s() const noexcept { return step_s_; }

  /// A source's update at this row: its bit in the estimate's `sources` when it corrected
  /// the filter, its diagnostics in the estimate's `column` (nullptr: none kept).
  void record(const SourceUpdate<T>& u, std::uint8_t bit,
              UpdateDiagnostics<double> RollEstimate::*column = nullptr) noexcept {
    if (u.diagnostics) {
      const auto d = widened(*u.diagnostics);
      if (column != nullptr) pending_.*column = d;
      if (d.status == UpdateStatus::accepted || d.status == UpdateStatus::rejected_gate)
        health_.update(bit == kSourceMagnetometer ? 0
                       : bit == kSourceOptical    ? 1
                                                  : 2,
                       t_row_, d.nis(), d.accepted());
    }
    if (u.corrected) pending_.sources |= bit;
  }
  /// A magnetometer sample was seen at this row (the estimate's diagnostics say so).
  void magnetometer_sample() noexcept { pending_.mag_sample = true; }

  /// The estimate of the gyro row `row`: the state, of the gyro's delay before the row's
  /// stamp, brought to the stamp by the rate, with the corrections since the last gyro row.
  void estimate(const SampleRow& row, RollEstimate& out) {
    ++gyro_rows_;
    out.t_s = row.t_s;
    out.sources = pending_.sources;
    out.mag_sample = pending_.mag_sample;
    out.mag = pending_.mag;
    out.optical = pending_.optical;
    pending_.sources = 0;
    pending_.mag_sample = false;
    pending_.mag = {};
    pending_.optical = {};
    const auto& e = filter_.errors();
    out.rate_rad_s = static_cast<double>(filter_.rate());
    out.gyro_bias_rad_s = static_cast<double>(e.bias_rad_s);
    out.gyro_scale_error = static_cast<double>(e.scale_error);
    const auto& P = filter_.covariance();
    out.gyro_bias_sigma_rad_s = static_cast<double>(
        std::sqrt(std::max(P(RollFilter<T>::kBias, RollFilter<T>::kBias), T(0))));
    out.gyro_scale_error_sigma = static_cast<double>(
        std::sqrt(std::max(P(RollFilter<T>::kScale, RollFilter<T>::kScale), T(0))));
    const T gyro_delay_s = gyro_.delay_s();
    if (gyro_delay_s != T(0)) {
      const T ahead = filter_.rate() * gyro_delay_s;
      out.roll_rad = static_cast<double>(wrap_pi(filter_.roll() + ahead));
      out.roll_unwrapped_rad = filter_.roll_unwrapped() + static_cast<double>(ahead);
      out.roll_sigma_rad =
          static_cast<double>(std::sqrt(filter_.roll_row_at(gyro_delay_s) * filter_.covariance() *
                                        filter_.roll_row_at(gyro_delay_s).transpose()));
    } else {
      out.roll_rad = static_cast<double>(filter_.roll());
      out.roll_unwrapped_rad = filter_.roll_unwrapped();
      out.roll_sigma_rad = static_cast<double>(filter_.roll_sigma());
    }
    out.health = health_.health(row.t_s, out.roll_sigma_rad);
    const auto h = static_cast<std::size_t>(out.health);
    if (health_rows_[h]++ == 0) health_first_t_s_[h] = row.t_s;
    // Scored: the rows after the first ok one, and all after the start-up time whatever
    // they are (an estimator never ok is not excused).
    if (!started_scoring_) first_t_s_ = row.t_s;
    started_scoring_ = true;
    if (out.health == Health::ok)
      been_ok_ = true;
    else if ((been_ok_ || row.t_s - first_t_s_ >= kStartupS) && unhealthy_scored_++ == 0)
      first_unhealthy_scored_t_s_ = row.t_s;
  }
  /// Every estimate from now on is at best inconsistent (HealthMonitor::force_inconsistent).
  void force_inconsistent() noexcept { health_.force_inconsistent(); }

  [[nodiscard]] RollFilter<T>& filter() noexcept { return filter_; }
  [[nodiscard]] const RollFilter<T>& filter() const noexcept { return filter_; }
  [[nodiscard]] GyroFusion<T>& gyro() noexcept { return gyro_; }
  [[nodiscard]] const GyroFusion<T>& gyro() const noexcept { return gyro_; }
  [[nodiscard]] TimeLineCounts counts() const;

 private:
  GyroErrors<T> initial_errors_{};
  RollFilter<T> filter_;
  T gate_sigma_{0};
  GyroFusion<T> gyro_;
  std::uint64_t rows_{0}, gyro_rows_{0};
  bool started_{false};
  // The last gyro row's stamp, and how far the current row's stamp lies after the state's
  // instant (which is the gyro's delay before it).
  double last_t_{0};
  T ahead_s_{0};
  T step_s_{0};
  // The estimate being assembled: the corrections of the rows since the last gyro row.
  RollEstimate pending_{};

  // Gyro gaps: an interval longer than gap_s_ is predicted across with the roll variance
  // the rate's unknown course over it deserves (docs/filter.md, "Gaps"), bounded by the
  // spin's angular acceleration as the corrected rate has shown it (low-passed).
  void gyro_gap(double dt, double rate_change);
  void follow_acceleration(double dt, double rate);
  [[nodiscard]] double acceleration_bound() const noexcept;
  double gap_s_{0};
  double rate_lp_{0}, accel2_{0};
  bool rate_lp_started_{false};
  std::uint64_t gaps_{0};
  // The estimates' health, and the rows in each state.
  HealthMonitor health_;
  double t_row_{0};
  std::array<std::uint64_t, kHealthStates> health_rows_{};
  std::array<double, kHealthStates> health_first_t_s_{};
  // The estimate's start-up: rows not ok before the first ok one are not scored if they
  // lie within this long of the first gyro row (the settling time evaluate scores after).
  static constexpr double kStartupS = 10.0;
  bool been_ok_{false}, started_scoring_{false};
  double first_t_s_{0};
  std::uint64_t unhealthy_scored_{0};
  double first_unhealthy_scored_t_s_{0};
};

/// advance() with the magnetometer's part in the start (`mag`, a MagnetometerFusion):
/// before the first gyro row a sample of it is kept for the start (false: nothing more to
/// do with the row), at the first gyro row the filter starts at its roll.
template <typename T, typename Magnetometer>
bool advance_from_magnetometer(GyroTimeLine<T>& line, Magnetometer& mag, const SampleRow& row,
                               bool has_mag) {
  switch (line.advance(row)) {
    case GyroTimeLine<T>::Step::waiting:
      // Before the first gyro sample only an absolute roll can be kept for the start.
      if (has_mag) mag.before_start(row.mag());
      return false;
    case GyroTimeLine<T>::Step::started:
      mag.start(line.filter());
      break;
    case GyroTimeLine<T>::Step::moved:
      break;
  }
  return true;
}

extern template class GyroTimeLine<float>;
extern template class GyroTimeLine<double>;

}  // namespace spinroll
