// A sensor's delay measured while filtering: its roll, taken as of its time stamp (no
// delay compensated), minus a reference roll that holds the true time line goes with the
// rate as r = -omega d + const, where d is the sensor's delay. The slope of r on the rate
// over an exponential window measures d; the filter, pulled a little by the sensor itself,
// makes each measurement fall short by that pull, and the next one, made with the delay
// compensated, closes the gap (a fixed-point iteration). See docs/filter.md, "Delays".
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>

namespace spinroll {

class DelayTracker {
 public:
  struct Settings {
    double window_s = 10.0;        ///< exponential window of the regression
    double every_s = 2.0;          ///< how often it is solved
    double min_rate_spread = 2.0;  ///< rad/s, RMS spread of the rate in the window
    double significance = 10.0;    ///< the slope in its standard errors
    double max_delay_s = 0.05;     ///< a larger slope is no delay
    /// The residuals are correlated over the filter's time constant: this fraction of
    /// them counts as independent in the standard error.
    double independent_fraction = 0.1;
    double min_samples = 100.0;
  };
  struct Estimate {
    double delay_s{0};  ///< the sensor's delay
    double sigma_s{0};  ///< its standard error
  };

  DelayTracker() = default;
  explicit DelayTracker(const Settings& settings) : s_(settings) {}

  /// One residual `residual_rad` (sensor minus reference, rad) at the rate `rate_rad_s`;
  /// every `every_s` the delay when it is significant, nothing otherwise.
  std::optional<Estimate> add(double t_s, double rate_rad_s, double residual_rad) noexcept {
    if (!add_sample(t_s, rate_rad_s, residual_rad)) return std::nullopt;
    return delay();
  }

  /// add() in its two steps, for a sensor that also follows its zero: the residual into
  /// the window, true when the window is due to be solved (every `every_s`, with enough
  /// samples in it) ...
  bool add_sample(double t_s, double rate_rad_s, double residual_rad) noexcept {
    if (!std::isfinite(rate_rad_s) || !std::isfinite(residual_rad)) return false;
    if (!started_) {
      started_ = true;
      w0_ = rate_rad_s;
      last_t_ = t_s;
      next_t_ = t_s + s_.every_s;
    }
    const double decay = std::exp(-std::fabs(t_s - last_t_) / s_.window_s);
    last_t_ = t_s;
    const double w = rate_rad_s - w0_;
    s0_ = decay * s0_ + 1.0;
    sw_ = decay * sw_ + w;
    sww_ = decay * sww_ + w * w;
    sr_ = decay * sr_ + residual_rad;
    swr_ = decay * swr_ + w * residual_rad;
    srr_ = decay * srr_ + residual_rad * residual_rad;
    if (t_s < next_t_) return false;
    next_t_ = t_s + s_.every_s;
    return s0_ > s_.min_samples;
  }

  /// ... and the window's delay, when the rate spreads enough and the slope is significant.
  [[nodiscard]] std::optional<Estimate> delay() const noexcept {
    const double mw = sw_ / s0_, mr = sr_ / s0_;
    const double vw = sww_ / s0_ - mw * mw;
    if (!(vw > s_.min_rate_spread * s_.min_rate_spread)) return std::nullopt;
    const double slope = (swr_ / s0_ - mw * mr) / vw;
    const double vr = std::max(0.0, srr_ / s0_ - mr * mr - slope * slope * vw);
    const double se = std::sqrt(vr / (s_.independent_fraction * s0_ * vw));
    if (!(std::fabs(slope) > s_.significance * se) || !(std::fabs(slope) < s_.max_delay_s))
      return std::nullopt;
    return Estimate{-slope, se};
  }

  /// The window's mean residual, and its mean rate.
  [[nodiscard]] double mean_residual() const noexcept { return sr_ / s0_; }
  [[nodiscard]] double mean_rate() const noexcept { return sw_ / s0_ + w0_; }

  /// Takes `c` off every residual in the window (the sensor's zero moved by c).
  void shift_residuals(double c) noexcept {
    srr_ += -2.0 * c * sr_ + c * c * s0_;
    sr_ -= c * s0_;
    swr_ -= c * sw_;
  }

 private:
  Settings s_{};
  bool started_{false};
  double w0_{0}, last_t_{0}, next_t_{0};
  double s0_{0}, sw_{0}, sww_{0}, sr_{0}, swr_{0}, srr_{0};
};

}  // namespace spinroll
