#include "spinroll/estimation/time_line.hpp"

#include <algorithm>
#include <cmath>

namespace spinroll {

template <typename T>
GyroTimeLine<T>::GyroTimeLine(const EstimatorSettings& settings, const Tuning& tuning,
                              bool saturation_hold)
    : initial_errors_{static_cast<T>(settings.gyro.initial_scale_error),
                      static_cast<T>(settings.gyro.initial_bias_rad_s)},
      filter_(settings_as<T>(tuning.filter)),
      gate_sigma_(static_cast<T>(settings.gate.sigma)),
      gyro_(settings, tuning, saturation_hold) {}

template <typename T>
typename GyroTimeLine<T>::Step GyroTimeLine<T>::advance(const SampleRow& row) {
  ++rows_;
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
    if (gyro_.predict(filter_, row.gyro(), static_cast<T>(dt))) pending_.sources |= kGyroSaturated;
    last_t_ = row.t_s;
    step_s_ = static_cast<T>(dt);
  }
  ahead_s_ = static_cast<T>(row.t_s - last_t_ + static_cast<double>(gyro_.delay_s()));
  return step;
}

template <typename T>
void GyroTimeLine<T>::estimate(const SampleRow& row, RollEstimate& out) {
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
  out.rate_rad_s = filter_.rate();
  out.gyro_bias_rad_s = e.bias_rad_s;
  out.gyro_scale_error = e.scale_error;
  const auto& P = filter_.covariance();
  out.gyro_bias_sigma_rad_s =
      std::sqrt(std::max(P(RollFilter<T>::kBias, RollFilter<T>::kBias), T(0)));
  out.gyro_scale_error_sigma =
      std::sqrt(std::max(P(RollFilter<T>::kScale, RollFilter<T>::kScale), T(0)));
  const T gyro_delay_s = gyro_.delay_s();
  if (gyro_delay_s != T(0)) {
    const T ahead = filter_.rate() * gyro_delay_s;
    out.roll_rad = wrap_pi(filter_.roll() + ahead);
    out.roll_unwrapped_rad = filter_.roll_unwrapped() + static_cast<double>(ahead);
    out.roll_sigma_rad = std::sqrt(filter_.roll_row_at(gyro_delay_s) * filter_.covariance() *
                                   filter_.roll_row_at(gyro_delay_s).transpose());
  } else {
    out.roll_rad = filter_.roll();
    out.roll_unwrapped_rad = filter_.roll_unwrapped();
    out.roll_sigma_rad = filter_.roll_sigma();
  }
}

template <typename T>
TimeLineCounts GyroTimeLine<T>::counts() const {
  TimeLineCounts c;
  static_cast<GyroCounts&>(c) = gyro_.counts();
  c.rows = rows_;
  c.gyro_rows = gyro_rows_;
  return c;
}

template class GyroTimeLine<float>;
template class GyroTimeLine<double>;

}  // namespace spinroll
