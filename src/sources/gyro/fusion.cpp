#include "spinroll/sources/gyro/fusion.hpp"

#include <algorithm>
#include <cmath>

namespace spinroll {
namespace {

// The gyro's delay against the light sensors' roll: fitted on [1, t, psi, g] as the
// magnetometer's is before filtering (delay_regression.hpp), with the raw gyro angle psi,
// over an exponential window. The light sensors see the source without an anti-alias
// filter, so their roll holds the true time line; a fit that puts them before the gyro
// measures the gyro's lag.
constexpr double kDriftWindowS = 30.0;
constexpr double kDriftEveryS = 2.0;
constexpr double kDriftSignificance = 10.0;  // the delay in its standard errors
constexpr double kDriftTrendS = 0.2;         // the residual's recent trend, s
constexpr double kDriftOutlierRad = 0.1;     // a sample this far off it is not used
constexpr double kDriftGapS = 0.5;           // a longer gap starts the fit afresh
constexpr double kDriftMinStretchS = 10.0;   // a fit over a shorter stretch is not taken

}  // namespace

template <typename T>
GyroFusion<T>::GyroFusion(const EstimatorSettings& settings, const Tuning& tuning,
                          bool saturation_hold)
    : optical_delay_s_(static_cast<T>(settings.optical.delay_s)),
      interval_mean_(settings.gyro.output == GyroSettings::Output::interval_mean),
      hold_(saturation_hold),
      delay_s_(static_cast<T>(tuning.gyro_delay_s)),
      // A delay not configured, nor measured before the run, is measured while it goes.
      measure_delay_(tuning.gyro_delay_source == TuningSource::fallback) {
  typename SaturationHold<T, double>::Settings hs;
  hs.detector.range_rad_s = static_cast<T>(settings.gyro.range_rad_s.value_or(0.0));
  hs.detector.detect_flat_tops = settings.gyro.detect_saturation;
  hs.detector.noise_sigma_rad_s = static_cast<T>(tuning.gyro_sigma_rad_s);
  hs.filter = settings_as<T>(tuning.filter);
  hs.rate_rw_configured = settings.gyro.saturated_rate_rw.has_value();
  hs.rate_rw = static_cast<T>(settings.gyro.saturated_rate_rw.value_or(0.0));
  saturation_ = SaturationHold<T, double>(hs);
}

template <typename T>
bool GyroFusion<T>::predict(RollFilter<T>& filter, const GyroSample& sample, T dt_s) {
  const EventAngle<T> before = event_roll(filter);
  bool saturated = false;
  T gyro = static_cast<T>(sample.rate_rad_s);
  if (hold_) {
    // The raw rate the filter integrates: the gyro's sample, or while the gyro is
    // saturated a held rate that the other sources correct (through the bias state).
    const std::uint64_t episodes = saturation_.episodes();
    gyro = saturation_.input(filter, sample.t_s, gyro, dt_s, saturated);
    counts_.saturations += saturation_.episodes() - episodes;
  }
  const T raw_before = filter.last_gyro();
  if (interval_mean_ && !saturated)
    filter.predict_interval_mean(gyro, dt_s);
  else
    filter.predict(gyro, dt_s);
  if (dt_s > T(0))
    raw_angle_ +=
        static_cast<double>((interval_mean_ ? gyro : T(0.5) * (raw_before + gyro)) * dt_s);
  // The held rate is no gyro angle, and the filter behind a clipping gyro lags otherwise
  // than its delay: the fit is of the stretch before the first saturation (as the
  // magnetometer's is), or starts afresh after it when there was none.
  if (saturated) {
    if (delay_refined_) measure_delay_ = false;
    drift_started_ = false;
  }
  psi_ = angle_plus(psi_, angle_minus(event_roll(filter), before));
  if (saturated) ++counts_.gyro_saturated;
  return saturated;
}

template <typename T>
void GyroFusion<T>::track_delay(const RollFilter<T>& filter, double t_s, T measured_rad,
                                T variance_rad2, T raw_offset_s) {
  if (!measure_delay_ || saturation_.active()) return;
  const double angle =
      raw_angle_ + static_cast<double>(filter.last_gyro()) * static_cast<double>(raw_offset_s);
  const double r = wrap_pi(static_cast<double>(measured_rad) - angle);
  // After a gap (the source hidden) the residual's revolutions are not known: start afresh.
  if (drift_started_ && !(std::fabs(t_s - drift_last_t_) < kDriftGapS)) drift_started_ = false;
  if (!drift_started_) {
    drift_started_ = true;
    drift_residual_ = r;
    drift_trend_ = r;
    drift_start_t_ = t_s;
    drift_last_t_ = t_s;
    drift_next_t_ = t_s + kDriftEveryS;
    optical_drift_.reset(t_s, angle);
  }
  // The residual drifts with the gyro's errors as the filter knows them; a sample far off
  // its recent trend is glare or a wrong peak, not a measure.
  const double drift =
      static_cast<double>(filter.rate() - filter.last_gyro()) * (t_s - drift_last_t_);
  const double off = wrap_pi(r - (drift_trend_ + drift));
  if (std::fabs(off) >
      std::max(kDriftOutlierRad, 10.0 * std::sqrt(static_cast<double>(variance_rad2))))
    return;
  drift_trend_ += drift + std::min(1.0, std::fabs(t_s - drift_last_t_) / kDriftTrendS + 0.01) * off;
  drift_residual_ += drift + wrap_pi(r - (drift_residual_ + drift));
  optical_drift_.decay(std::exp(-std::fabs(t_s - drift_last_t_) / kDriftWindowS));
  drift_last_t_ = t_s;
  optical_drift_.add(t_s, angle, static_cast<double>(filter.last_gyro()), drift_residual_);
  if (t_s < drift_next_t_) return;
  drift_next_t_ = t_s + kDriftEveryS;
  // A fit over a short stretch (just after the start or a gap) is not taken, and of the
  // others the most precise so far.
  if (t_s - drift_start_t_ < kDriftMinStretchS) return;
  const auto f = optical_drift_.fit();
  if (!f || !(std::fabs(f->delay_s) > kDriftSignificance * f->sigma_s) ||
      !(std::fabs(f->delay_s) < 0.05))
    return;
  if (!(f->sigma_s < drift_best_sigma_s_)) return;
  drift_best_sigma_s_ = f->sigma_s;
  delay_s_ = static_cast<T>(static_cast<double>(optical_delay_s_) - f->delay_s);
  delay_refined_ = true;
  ++counts_.gyro_delay_refinements;
}

template <typename T>
void GyroFusion<T>::report(Tuning& tuning) const {
  if (!delay_refined_) return;
  tuning.gyro_delay_s = static_cast<double>(delay_s_);
  tuning.gyro_delay_source = TuningSource::measured;
  tuning.gyro_delay_refined = true;
}

template class GyroFusion<float>;
template class GyroFusion<double>;

}  // namespace spinroll
