// The gyro's part of the estimator: the prediction of every gyro row, with the hold of a
// saturated gyro (sources/gyro/saturation.hpp), the roll propagated by the gyro alone, and
// the gyro's own delay measured against the light sensors' roll while filtering.
#pragma once

#include <cstdint>

#include "spinroll/core/roll_filter.hpp"
#include "spinroll/estimation/delay_regression.hpp"
#include "spinroll/estimation/realtime_core.hpp"
#include "spinroll/estimation/settings.hpp"
#include "spinroll/estimation/tuning.hpp"
#include "spinroll/sources/fusion.hpp"

namespace spinroll {

struct GyroCounts {
  std::uint64_t gyro_saturated{0};          ///< gyro rows out of range (not used)
  std::uint64_t saturations{0};             ///< episodes of saturation
  std::uint64_t gyro_delay_refinements{0};  ///< delays measured against the optical roll
};

/// On the filter's scalar T; the raw gyro angle and the delay fit, sums over the whole
/// run, in double.
template <typename T>
class GyroFusion {
 public:
  using Counts = GyroCounts;

  GyroFusion() = default;
  /// `saturation_hold`: a saturated gyro is held, its rate carried by the other sources
  /// (the filter); without it the gyro's samples are integrated as they are (the baselines).
  GyroFusion(const EstimatorSettings& settings, const Tuning& tuning, bool saturation_hold);

  /// Moves the filter over `dt_s` to the gyro row `sample`. Returns true when the gyro is
  /// saturated: the filter then integrates a held rate that the other sources correct.
  bool predict(RollFilter<T>& filter, const GyroSample& sample, T dt_s);

  /// Fits the gyro's delay against an optical roll `measured_rad` (gated or not: the fit
  /// is of the raw gyro angle, not of the filter) of the instant `raw_offset_s` from the
  /// last gyro row's stamp.
  void track_delay(const RollFilter<T>& filter, double t_s, T measured_rad, T variance_rad2,
                   T raw_offset_s);

  /// The gyro's delay: the state is of this much before each gyro row's stamp.
  [[nodiscard]] T delay_s() const noexcept { return delay_s_; }
  /// The roll propagated by the gyro alone (no corrections), at the state's instant.
  [[nodiscard]] const EventAngle<T>& psi_rad() const noexcept { return psi_; }
  [[nodiscard]] const Counts& counts() const noexcept { return counts_; }
  /// What was learnt while filtering, written over the tuning it started from.
  void report(Tuning& tuning) const;

 private:
  T optical_delay_s_{0};
  bool interval_mean_{false};
  bool hold_{false};  // the saturation hold is attached
  SaturationHold<T, double> saturation_;
  T delay_s_{0};
  bool measure_delay_{false};
  bool delay_refined_{false};
  double raw_angle_{0};  // the raw gyro integrated (no error removed), as the filter does
  EventAngle<T> psi_{};  // the roll propagated by the gyro alone, without corrections
  // The delay fit against the light sensors' roll.
  DelayRegression optical_drift_;
  double drift_residual_{0}, drift_trend_{0}, drift_start_t_{0}, drift_last_t_{0}, drift_next_t_{0};
  double drift_best_sigma_s_{1e300};  // the most precise fit's standard error so far
  bool drift_started_{false};
  Counts counts_{};
};

extern template class GyroFusion<float>;
extern template class GyroFusion<double>;

}  // namespace spinroll
