#include "spinroll/estimation/roll_estimator.hpp"

#include <algorithm>
#include <cmath>

namespace spinroll {

namespace {

MagnetometerRole magnetometer_role(EstimatorMode mode) {
  switch (mode) {
    case EstimatorMode::gyro_only:
      return MagnetometerRole::first_fix;
    case EstimatorMode::magnetometer_only:
      return MagnetometerRole::every_sample;
    case EstimatorMode::filter:
      break;
  }
  return MagnetometerRole::correct;
}

// The estimate's diagnostics are double whatever the filter's scalar.
template <typename T>
UpdateDiagnostics<double> widened(const UpdateDiagnostics<T>& d) noexcept {
  return {d.innovation, d.innovation_variance, d.test_ratio, d.status};
}

}  // namespace

template <typename T>
BasicRollEstimator<T>::BasicRollEstimator(const EstimatorSettings& settings, const Tuning& tuning)
    : settings_(settings),
      tuning_(tuning),
      filter_(settings_as<T>(tuning.filter)),
      gate_sigma_(static_cast<T>(settings.gate.sigma)),
      magnetometer_(settings.magnetometer.enabled),
      // The baselines use the gyro and the magnetometer alone.
      optical_(settings.optical.enabled && settings.mode == EstimatorMode::filter),
      // With a configured radius only (docs/formats.md section 4): without it the
      // centripetal term cannot be told from gravity.
      accelerometers_(settings.accelerometer.enabled && settings.mode == EstimatorMode::filter &&
                      settings.geometry.accelerometer_radius_m > 0.0),
      gyro_(settings, tuning),
      mag_(settings, tuning, magnetometer_role(settings.mode)),
      light_(settings, tuning),
      acc_(settings, tuning),
      reference_(accelerometers_) {}

template <typename T>
bool BasicRollEstimator<T>::process(const SampleRow& row, RollEstimate& out) {
  ++rows_;
  const bool has_gyro = row.has_gyro;
  const bool has_mag = magnetometer_ && row.has_mag;
  double dt = 0.0;

  if (!started_) {
    if (!has_gyro) {
      // Before the first gyro sample only an absolute roll can be kept for the start.
      if (has_mag) mag_.before_start(row.mag());
      return false;
    }
    const GyroErrors<T> e0{static_cast<T>(settings_.gyro.initial_scale_error),
                           static_cast<T>(settings_.gyro.initial_bias_rad_s)};
    filter_.initialise(T(0), e0, static_cast<T>(row.gyro_rad_s));
    mag_.start(filter_);
    started_ = true;
    last_t_ = row.t_s;
  } else if (has_gyro) {
    // The state moves on gyro rows only; a correction on a row of its own is referred to
    // the state's instant (offset_s), so the gyro is never held over part of its interval.
    dt = row.t_s - last_t_;
    if (gyro_.predict(filter_, row.gyro(), static_cast<T>(dt))) row_.sources |= kGyroSaturated;
    last_t_ = row.t_s;
  }
  ahead_s_ = static_cast<T>(row.t_s - last_t_ + static_cast<double>(gyro_.delay_s()));
  const FusionView<T> view{filter_, row.t_s, last_t_, ahead_s_, gyro_.psi_rad(), gate_sigma_};

  if (has_mag) {
    row_.mag_sample = true;
    const SourceUpdate<T> u = mag_.update(row.mag(), view, reference_);
    if (u.diagnostics) row_.mag = widened(*u.diagnostics);
    if (u.corrected) row_.sources |= kSourceMagnetometer;
  }
  if (optical_ && row.has_any_light()) {
    const SourceUpdate<T> u = light_.update(row.light_sample(), view, reference_, gyro_);
    if (u.diagnostics) row_.optical = widened(*u.diagnostics);
    if (u.corrected) row_.sources |= kSourceOptical;
  }
  if (accelerometers_ && has_gyro && dt > 0.0) acc_.gyro_step(filter_, static_cast<T>(dt));
  if (accelerometers_ && row.has_acc) {
    const SourceUpdate<T> u = acc_.update(row.acc(), view, reference_);
    if (u.corrected) row_.sources |= kSourceAccelerometer;
  }

  if (!has_gyro) return false;
  ++gyro_rows_;
  // The row's estimate: the corrections since the last gyro row, and the state, which is
  // of the gyro's delay before the row's stamp, brought to the stamp by the rate.
  out.t_s = row.t_s;
  out.sources = row_.sources;
  out.mag_sample = row_.mag_sample;
  out.mag = row_.mag;
  out.optical = row_.optical;
  row_.sources = 0;
  row_.mag_sample = false;
  row_.mag = {};
  row_.optical = {};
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
  if (settings_.mode == EstimatorMode::magnetometer_only) {
    out.roll_rad = mag_.baseline_roll().wrapped();
    out.roll_unwrapped_rad = mag_.baseline_roll().unwrapped();
    out.rate_rad_s = row.gyro_rad_s;
    out.roll_sigma_rad = mag_.baseline_sigma_rad();
  } else if (gyro_delay_s != T(0)) {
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
  return true;
}

template <typename T>
Tuning BasicRollEstimator<T>::tuning() const {
  Tuning t = tuning_;
  gyro_.report(t);
  mag_.report(t);
  acc_.report(t);
  return t;
}

template <typename T>
EstimatorCounts BasicRollEstimator<T>::counts() const {
  EstimatorCounts c;
  static_cast<MagnetometerCounts&>(c) = mag_.counts();
  static_cast<OpticalCounts&>(c) = light_.counts();
  static_cast<AccelerometerCounts&>(c) = acc_.counts();
  static_cast<GyroCounts&>(c) = gyro_.counts();
  c.rows = rows_;
  c.gyro_rows = gyro_rows_;
  return c;
}

template class BasicRollEstimator<float>;
template class BasicRollEstimator<double>;

}  // namespace spinroll
