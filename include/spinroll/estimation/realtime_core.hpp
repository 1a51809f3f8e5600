// The per-sample pieces of the estimator that run in real time, shared by the desktop
// estimator (BasicRollEstimator) and the firmware (firmware/, float): the magnetometer's
// innovation correlation, the re-acquisition after a lost lock and the gyro saturation
// hold (a roll measurement of another instant than the state's: core/measurements.hpp).
//
// Templated on the scalar T and on the time stamp type Time: `double` seconds on the
// desktop, a free-running 32-bit microsecond counter (MicrosecondStamp) on a board, where
// a float time would lose the milliseconds after a few minutes. Fixed size, no allocation.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "spinroll/core/angle.hpp"
#include "spinroll/core/diagnostics.hpp"
#include "spinroll/core/measurements.hpp"
#include "spinroll/core/roll_filter.hpp"
#include "spinroll/sources/gyro/saturation.hpp"

namespace spinroll {

/// A time stamp of a free-running microsecond counter. Differences are right across its
/// wrap-around (every 71.6 min) as long as they are shorter than that.
struct MicrosecondStamp {
  std::uint32_t us{0};
};

/// Seconds from `earlier` to `later`.
template <typename T>
[[nodiscard]] inline T elapsed_s(double later, double earlier) noexcept {
  return static_cast<T>(later - earlier);
}
template <typename T>
[[nodiscard]] inline T elapsed_s(MicrosecondStamp later, MicrosecondStamp earlier) noexcept {
  return static_cast<T>(static_cast<std::uint32_t>(later.us - earlier.us)) * T(1e-6);
}

/// How correlated the magnetometer's innovations are. White innovations average out over
/// a block: the block mean's variance is S / N. An error that holds over many samples (a
/// field that the motor's current turns, a zero slightly off) does not, and the filter,
/// averaging many samples, would take it for roll: the magnetometer's variance is scaled by
/// how far the block means exceed white noise's, so that its many samples count for what
/// they are worth together. A filter held by the magnetometer alone follows it, its
/// innovations stay white and the scale 1.
template <typename T>
class InnovationCorrelation {
 public:
  /// Innovations are averaged over blocks of this many samples; the blocks' mean square
  /// over this many blocks (exponentially) is compared with white noise's.
  static constexpr std::uint32_t kBlock = 64;
  static constexpr T kBlocks = T(32);
  static constexpr T kMaxScale = T(100);

  /// Adds the innovation of an attempted update (finite, with a positive variance).
  void add(const UpdateDiagnostics<T>& d) noexcept {
    block_sum_ += d.innovation;
    block_var_ += d.innovation_variance;
    if (++block_n_ < kBlock) return;
    const T n = static_cast<T>(block_n_);
    const T mean = block_sum_ / n;
    const T white = block_var_ / (n * n);  // the variance of a mean of n white samples
    block_sum_ = block_var_ = T(0);
    block_n_ = 0;
    const T w = T(1) / kBlocks;
    block_ratio_ += w * (mean * mean / white - block_ratio_);
    scale_ = std::clamp(block_ratio_, T(1), kMaxScale);
  }
  /// The factor of the measurement variance, in [1, kMaxScale].
  [[nodiscard]] T scale() const noexcept { return scale_; }

 private:
  T block_sum_{0}, block_var_{0}, block_ratio_{1}, scale_{1};
  std::uint32_t block_n_{0};
};

/// Re-acquisition of the roll from an absolute source after a lost lock (or a field turned
/// for good): the source has failed the gate for `after_s`, at least 10 samples, with a
/// steady disagreement (a disturbance makes the disagreement wander).
template <typename T, typename Time>
class Reacquisition {
 public:
  /// An accepted sample, or one not attempted: the run of rejections ends.
  void clear() noexcept { rejecting_ = false; }

  /// A gate rejection at `t` with innovation `innovation_rad` of a sample whose variance is
  /// `variance_rad2`; true when the roll should be re-acquired from that sample now.
  /// Out of line and optimised for size: a gate rejection is the exception.
  [[nodiscard, gnu::noinline, gnu::cold]] bool rejected(Time t, T innovation_rad, T variance_rad2,
                                                        T after_s) noexcept {
    if (!rejecting_) {
      rejecting_ = true;
      since_ = t;
      sin_ = cos_ = T(0);
      n_ = 0;
    }
    T sin_i, cos_i;
    sincos_of(innovation_rad, sin_i, cos_i);
    sin_ += sin_i;
    cos_ += cos_i;
    ++n_;
    if (elapsed_s<T>(t, since_) < after_s || n_ < 10) return false;
    // Circular spread of the disagreement over the run.
    const T resultant = std::hypot(sin_, cos_) / static_cast<T>(n_);
    const T spread = std::sqrt(std::max(T(0), T(-2) * std::log(std::max(resultant, T(1e-12)))));
    rejecting_ = false;
    return spread < std::max(T(0.05), T(5) * std::sqrt(variance_rad2));
  }

 private:
  Time since_{};
  T sin_{0}, cos_{0};
  std::uint64_t n_{0};
  bool rejecting_{false};
};

/// The gyro saturation hold (docs/model.md section 6): while the gyro is out of its range
/// the filter integrates a held raw rate going on with the acceleration the other sources
/// measure; the bias state takes up its difference from the true rate, with a random walk
/// wide enough to follow it. Back in range, the gyro errors of before are restored, grown by
/// their random walks over the saturation.
template <typename T, typename Time>
class SaturationHold {
 public:
  struct Settings {
    typename GyroSaturationDetector<T>::Settings detector{};
    /// The filter's settings outside a saturation.
    RollFilterSettings<T> filter{};
    /// The held rate's random walk, rad/s/sqrt(s), when configured; else sized from the
    /// rate's slope before the saturation.
    bool rate_rw_configured{false};
    T rate_rw{0};
  };

  /// Back in range for this long (and this many samples) ends a saturation.
  static constexpr T kInRangeS = T(0.005);
  static constexpr int kInRangeSamples = 3;
  /// The raw rate's slope before a saturation is smoothed over this long.
  static constexpr T kSlopeWindowS = T(0.05);
  /// Unless configured, the held rate's random walk lets the rate change by the slope seen
  /// before the saturation (or this floor) over this correlation time.
  static constexpr T kAccelerationFloor = T(5);  // rad/s^2
  static constexpr T kCorrelationS = T(0.05);
  /// While saturated the acceleration is the filter's rate derivative over this long.
  static constexpr T kSaturatedSlopeWindowS = T(0.2);

  SaturationHold() noexcept = default;
  explicit SaturationHold(const Settings& s) noexcept : s_(s), detector_(s.detector) {}

  /// The raw rate the filter integrates for the gyro sample `gyro_rad_s` at `t`, `dt_s`
  /// after the previous one: the sample, or while saturated the held rate (then
  /// `saturated` is set). Changes the filter's settings and errors on entering and leaving.
  [[nodiscard]] T input(RollFilter<T>& filter, Time t, T gyro_rad_s, T dt_s,
                        bool& saturated) noexcept {
    const bool out_of_range = detector_.saturated(gyro_rad_s);
    if (!active_) {
      if (!out_of_range) {
        if (have_prev_gyro_ && dt_s > T(0))
          gyro_slope_ += std::min(T(1), dt_s / kSlopeWindowS) *
                         ((gyro_rad_s - prev_gyro_) / dt_s - gyro_slope_);
        prev_gyro_ = gyro_rad_s;
        have_prev_gyro_ = true;
        return gyro_rad_s;
      }
      enter(filter, t);
    }
    if (out_of_range) {
      in_range_run_ = 0;
    } else if (in_range_run_++ == 0) {
      in_range_since_ = t;
    }
    if (in_range_run_ >= kInRangeSamples && elapsed_s<T>(t, in_range_since_) >= kInRangeS) {
      leave(filter, t);
      prev_gyro_ = gyro_rad_s;
      return gyro_rad_s;
    }
    saturated = true;
    // The rate's slope follows the filter's rate (smoothed well beyond the filter's own
    // time constant): the held rate then goes on with the acceleration the other sources
    // measure, and the random walk is sized to it.
    const T rate = filter.rate();
    if (dt_s > T(0)) {
      accel_ += std::min(T(1), dt_s / kSaturatedSlopeWindowS) *
                ((rate - saturated_rate_) / dt_s - accel_);
      hold_slope_ = accel_ * (T(1) + filter.errors().scale_error);
      if (!s_.rate_rw_configured) {
        auto fs = s_.filter;
        const T rw = (std::fabs(accel_) + kAccelerationFloor) * std::sqrt(kCorrelationS);
        fs.bias_rw_psd = rw * rw;
        filter.set_settings(fs);
      }
    }
    saturated_rate_ = rate;
    hold_gyro_ += hold_slope_ * dt_s;
    return hold_gyro_;
  }

  /// Saturated now (entered and not yet back in range).
  [[nodiscard]] bool active() const noexcept { return active_; }
  /// Saturation episodes so far.
  [[nodiscard]] std::uint64_t episodes() const noexcept { return episodes_; }

 private:
  // Entering and leaving a saturation: rare, out of line and optimised for size.
  [[gnu::noinline, gnu::cold]] void enter(RollFilter<T>& filter, Time t) noexcept {
    active_ = true;
    since_ = t;
    in_range_run_ = 0;
    ++episodes_;
    saved_errors_ = filter.errors();
    saved_covariance_ = filter.covariance().template bottomRightCorner<2, 2>();
    // Hold the last in-range sample, going on with its slope; the bias state takes up the
    // difference from the true rate, with a random walk wide enough to follow it.
    hold_gyro_ = filter.last_gyro();
    hold_slope_ = gyro_slope_;
    accel_ = gyro_slope_ / (T(1) + filter.errors().scale_error);
    saturated_rate_ = filter.rate();
    T rw = T(0);
    if (s_.rate_rw_configured) {
      rw = s_.rate_rw;
    } else {
      rw = (std::fabs(gyro_slope_) + kAccelerationFloor) * std::sqrt(kCorrelationS);
    }
    auto fs = s_.filter;
    fs.bias_rw_psd = rw * rw;
    filter.set_settings(fs);
  }

  [[gnu::noinline, gnu::cold]] void leave(RollFilter<T>& filter, Time t) noexcept {
    active_ = false;
    filter.set_settings(s_.filter);
    // The gyro errors as they were, grown by their random walks over the saturation.
    const T span = std::max(T(0), elapsed_s<T>(t, since_));
    Eigen::Matrix<T, 2, 2> P = saved_covariance_;
    P(0, 0) += s_.filter.scale_rw_psd * span;
    P(1, 1) += s_.filter.bias_rw_psd * span;
    filter.restore_errors(saved_errors_, P);
  }

  Settings s_{};
  GyroSaturationDetector<T> detector_{};
  bool active_{false};
  Time since_{}, in_range_since_{};
  int in_range_run_{0};
  std::uint64_t episodes_{0};
  GyroErrors<T> saved_errors_{};
  Eigen::Matrix<T, 2, 2> saved_covariance_{Eigen::Matrix<T, 2, 2>::Zero()};
  T hold_gyro_{0}, hold_slope_{0}, accel_{0}, saturated_rate_{0};
  T prev_gyro_{0}, gyro_slope_{0};
  bool have_prev_gyro_{false};
};

}  // namespace spinroll
