#include "spinroll/estimation/time_line.hpp"

#include <algorithm>
#include <cmath>

namespace spinroll {
namespace {

// A gyro interval longer than this many nominal intervals (and kMinGapS) is a gap.
constexpr double kGapIntervals = 4.0;
constexpr double kMinGapS = 0.02;
// The angular acceleration: of the corrected rate low-passed over kRateLowpassS, its RMS
// over kAccelerationWindowS; bounded by kAccelerationSigmas of it plus a floor.
constexpr double kRateLowpassS = 0.05;
constexpr double kAccelerationWindowS = 2.0;
constexpr double kAccelerationSigmas = 3.0;
constexpr double kMinAccelerationRad_s2 = 1.0;

}  // namespace

template <typename T>
GyroTimeLine<T>::GyroTimeLine(const EstimatorSettings& settings, const Tuning& tuning,
                              bool saturation_hold)
    : initial_errors_{static_cast<T>(settings.gyro.initial_scale_error),
                      static_cast<T>(settings.gyro.initial_bias_rad_s)},
      filter_(settings_as<T>(tuning.filter)),
      gate_sigma_(static_cast<T>(settings.gate.sigma)),
      gyro_(settings, tuning, saturation_hold),
      gap_s_(std::max(kGapIntervals * tuning.gyro_dt_s, kMinGapS)) {
  if (tuning.gyro_disagrees) health_.force_inconsistent();
}

template <typename T>
void GyroTimeLine<T>::gyro_gap(double dt, double rate_change) {
  // The trapezoid is exact for a rate that changed linearly; a change at an unknown
  // instant of the gap leaves up to |dw| dt / 2 (uniform: its sigma is that over sqrt 3),
  // and a rate that went up and came back as much as the acceleration allows, a dt^2 / 8.
  const double s =
      std::fabs(rate_change) * dt / (2.0 * std::sqrt(3.0)) + acceleration_bound() * dt * dt / 8.0;
  filter_.add_roll_variance(static_cast<T>(s * s));
  ++gaps_;
}

template <typename T>
void GyroTimeLine<T>::follow_acceleration(double dt, double rate) {
  if (!rate_lp_started_) {
    rate_lp_ = rate;
    rate_lp_started_ = true;
    return;
  }
  const double before = rate_lp_;
  rate_lp_ += std::min(1.0, dt / kRateLowpassS) * (rate - rate_lp_);
  const double a = (rate_lp_ - before) / dt;
  accel2_ += std::min(1.0, dt / kAccelerationWindowS) * (a * a - accel2_);
}

template <typename T>
double GyroTimeLine<T>::acceleration_bound() const noexcept {
  return kAccelerationSigmas * std::sqrt(accel2_) + kMinAccelerationRad_s2;
}

template <typename T>
TimeLineCounts GyroTimeLine<T>::counts() const {
  TimeLineCounts c;
  static_cast<GyroCounts&>(c) = gyro_.counts();
  c.rows = rows_;
  c.gyro_rows = gyro_rows_;
  c.gyro_gaps = gaps_;
  c.health_rows = health_rows_;
  c.health_first_t_s = health_first_t_s_;
  c.unhealthy_scored = unhealthy_scored_;
  c.first_unhealthy_scored_t_s = first_unhealthy_scored_t_s_;
  return c;
}

template class GyroTimeLine<float>;
template class GyroTimeLine<double>;

}  // namespace spinroll
