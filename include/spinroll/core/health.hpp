// What the estimator says of its own roll (the estimate's `health` column, docs/formats.md
// section 3): whether the roll and its sigma can be trusted at each row. It watches what
// every estimate already has: the roll's sigma, the time since the last absolute
// correction, and the corrections' normalised innovations over a window.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

#include "spinroll/core/angle.hpp"

namespace spinroll {

/// The estimate's health, worst last: a row takes the worst that applies.
enum class Health : std::uint8_t {
  ok,            ///< corrected recently, the corrections consistent with the roll's sigma
  coasting,      ///< no absolute correction for several of its intervals: the gyro carries it
  inconsistent,  ///< the corrections disagree with the roll more than its sigma allows
  lost,          ///< the roll is not known to better than a turn: re-acquiring
};

[[nodiscard]] constexpr std::string_view to_string(Health h) noexcept {
  switch (h) {
    case Health::ok:
      return "ok";
    case Health::coasting:
      return "coasting";
    case Health::inconsistent:
      return "inconsistent";
    case Health::lost:
      return "lost";
  }
  return "unknown";
}
inline constexpr std::size_t kHealthStates = 4;

/// The state a to_string() word names, or nothing.
[[nodiscard]] constexpr std::optional<Health> health_from_string(std::string_view word) noexcept {
  for (std::size_t i = 0; i < kHealthStates; ++i)
    if (to_string(static_cast<Health>(i)) == word) return static_cast<Health>(i);
  return std::nullopt;
}

/// Follows the absolute corrections of a run and grades each estimate. All in double
/// (a few operations a correction and a row), whatever the filter's scalar.
class HealthMonitor {
 public:
  /// The roll is lost when its 3-sigma reaches half a turn.
  static constexpr double kLostSigmaRad = kPi<double> / 3.0;
  /// The window of the innovation test, in updates (an exponential window).
  static constexpr double kWindowUpdates = 100.0;
  /// Coasting: no correction for this many mean correction intervals, and at least kCoastS.
  static constexpr double kCoastIntervals = 5.0;
  static constexpr double kCoastS = 0.5;
  /// Inconsistent: most of the window's corrections rejected.
  static constexpr double kMaxRejectedFraction = 0.5;

  /// The windowed mean NIS's upper bound. For independent innovations the window's mean
  /// of chi-square(1) samples has the variance 2 a / (2 - a) for its weight a = 1/100, and
  /// four of its sigmas above 1 would be 1.57; but a source's innovations are correlated
  /// from sample to sample (an optical resolver's once-a-revolution pattern, a residual
  /// calibration error of the magnetometer), and the mean of correlated samples wanders
  /// further: the bench scenario's optical innovations reach 2.5 with a mean of 1.05. A
  /// mean of 4 (innovations twice their predicted sigma) is inconsistent whatever the
  /// correlation.
  static constexpr double kNisUpperBound = 4.0;
  [[nodiscard]] static constexpr double nis_upper_bound() noexcept { return kNisUpperBound; }

  /// The absolute sources, each with a window of its own.
  static constexpr std::size_t kSources = 3;  // magnetometer, optical, accelerometers
  /// A source counts for the innovation test while it updated this recently, s.
  static constexpr double kActiveS = 1.0;

  /// An absolute source's update at `t_s` (accepted or not) and its NIS; `source` in
  /// [0, kSources).
  void update(std::size_t source, double t_s, double nis, bool accepted) noexcept {
    Window& w = windows_[std::min(source, kSources - 1)];
    const double a = std::max(1.0 / kWindowUpdates, 1.0 / static_cast<double>(++w.updates));
    // One wild innovation counts as a rejected one, not as a thousand consistent ones.
    w.nis_mean += a * (std::min(nis, 25.0) - w.nis_mean);
    w.rejected_mean += a * ((accepted ? 0.0 : 1.0) - w.rejected_mean);
    w.last_t = t_s;
    if (!accepted) return;
    if (corrected_) {
      const double dt = t_s - last_correction_t_;
      if (dt > 0.0) {
        const double b = std::max(1.0 / kWindowUpdates, 1.0 / static_cast<double>(++intervals_));
        interval_mean_ += b * (std::min(dt, 10.0) - interval_mean_);
      }
    }
    corrected_ = true;
    last_correction_t_ = t_s;
  }

  /// Something the innovations cannot show makes every estimate from now on untrustworthy
  /// (the gyro turns otherwise than the magnetometer: a unit or axis mistake; a stream's
  /// stamps are a host's arrival stamps that were not rebuilt): no estimate is better than
  /// inconsistent.
  void force_inconsistent() noexcept { disagree_ = true; }

  /// The health of the estimate at `t_s` with the roll's 1-sigma `roll_sigma_rad`.
  [[nodiscard]] Health health(double t_s, double roll_sigma_rad) const noexcept {
    if (!(roll_sigma_rad < kLostSigmaRad)) return Health::lost;
    if (disagree_) return Health::inconsistent;
    // Inconsistent when every source that updated lately disagrees with the roll: one that
    // agrees holds it (a misconfigured second source is rejected, and its own warning
    // says so).
    bool active = false, agreeing = false;
    for (const Window& w : windows_) {
      if (w.updates < static_cast<std::uint64_t>(kWindowUpdates / 4.0) ||
          !(t_s - w.last_t < kActiveS))
        continue;
      active = true;
      agreeing =
          agreeing || (w.nis_mean <= nis_upper_bound() && w.rejected_mean <= kMaxRejectedFraction);
    }
    if (active && !agreeing) return Health::inconsistent;
    const double coast = std::max(kCoastS, kCoastIntervals * interval_mean_);
    if (!corrected_ || t_s - last_correction_t_ > coast) return Health::coasting;
    return Health::ok;
  }

 private:
  struct Window {
    std::uint64_t updates{0};
    double nis_mean{1.0}, rejected_mean{0.0}, last_t{-1e300};
  };
  std::array<Window, kSources> windows_{};
  std::uint64_t intervals_{0};
  double interval_mean_{0.0};
  bool corrected_{false}, disagree_{false};
  double last_correction_t_{0.0};
};

}  // namespace spinroll
