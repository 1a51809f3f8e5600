#include "spinroll/estimation/roll_estimator.hpp"

#include "spinroll/sources/accelerometer.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>

namespace spinroll {

using io::Channel;

const char* to_string(TuningSource s) noexcept {
  switch (s) {
    case TuningSource::configured:
      return "configured";
    case TuningSource::measured:
      return "measured";
    case TuningSource::fallback:
      return "fallback";
  }
  return "unknown";
}

Tuning resolve_tuning(const EstimatorSettings& s, const NoiseLevels& m) {
  Tuning t;
  t.gyro_dt_s = m.gyro_dt_s.value_or(1e-3);
  if (s.gyro.noise_sigma_rad_s) {
    t.gyro_sigma_rad_s = *s.gyro.noise_sigma_rad_s;
    t.gyro_sigma_source = TuningSource::configured;
  } else if (s.gyro.arw_rad_s_sqrt_hz) {
    // A white rate noise of density N is a per-sample 1-sigma N / sqrt(dt): the filter's
    // intensity sigma^2 dt below is N^2 whatever the interval.
    t.gyro_sigma_rad_s = *s.gyro.arw_rad_s_sqrt_hz / std::sqrt(t.gyro_dt_s);
    t.gyro_sigma_source = TuningSource::configured;
  } else if (m.gyro_sigma_rad_s && *m.gyro_sigma_rad_s > 0.0) {
    t.gyro_sigma_rad_s = *m.gyro_sigma_rad_s;
    t.gyro_sigma_source = TuningSource::measured;
  } else {
    t.gyro_sigma_rad_s = 0.01;
  }
  if (s.gyro.delay_s) {
    t.gyro_delay_s = *s.gyro.delay_s;
    t.gyro_delay_source = TuningSource::configured;
  }

  t.mag_field_strength = m.mag_field_strength.value_or(1.0);
  if (s.magnetometer.noise_sigma) {
    t.mag_sigma = *s.magnetometer.noise_sigma;
    t.mag_sigma_source = TuningSource::configured;
  } else if (m.mag_angle_sigma_rad && *m.mag_angle_sigma_rad > 0.0) {
    t.mag_sigma = *m.mag_angle_sigma_rad * t.mag_field_strength;
    t.mag_sigma_source = TuningSource::measured;
  } else {
    t.mag_sigma = 0.01 * t.mag_field_strength;
  }

  for (std::size_t i = 0; i < 2; ++i) {
    if (s.optical.noise_sigma) {
      t.light_sigma[i] = *s.optical.noise_sigma;
      t.light_sigma_source = TuningSource::configured;
    } else if (m.light_sigma[i] && *m.light_sigma[i] > 0.0) {
      t.light_sigma[i] = *m.light_sigma[i];
      t.light_sigma_source = TuningSource::measured;
    }
  }

  if (s.accelerometer.noise_sigma_m_s2) {
    t.acc_sigma_m_s2 = *s.accelerometer.noise_sigma_m_s2;
    t.acc_sigma_source = TuningSource::configured;
  } else if (m.acc_sigma[0] && m.acc_sigma[1]) {
    t.acc_sigma_m_s2 =
        std::sqrt(0.5 * (*m.acc_sigma[0] * *m.acc_sigma[0] + *m.acc_sigma[1] * *m.acc_sigma[1]));
    t.acc_sigma_source = TuningSource::measured;
  }
  if (s.accelerometer.delay_s) {
    t.acc_delay_s = *s.accelerometer.delay_s;
    t.acc_delay_source = TuningSource::configured;
  }

  // Per-sample variance sigma^2 at interval dt is a white-noise intensity sigma^2 dt.
  t.filter.gyro_noise_psd = t.gyro_sigma_rad_s * t.gyro_sigma_rad_s * t.gyro_dt_s;
  t.filter.scale_rw_psd = s.gyro.scale_rw * s.gyro.scale_rw;
  t.filter.bias_rw_psd = s.gyro.bias_rw_rad_s * s.gyro.bias_rw_rad_s;
  t.filter.initial_bias_sigma_rad_s = s.gyro.initial_bias_sigma_rad_s;
  t.filter.initial_scale_sigma = s.gyro.initial_scale_sigma;
  t.filter.initial_roll_sigma_rad = kPi<double>;
  return t;
}

RollEstimator::RollEstimator(const EstimatorSettings& settings, const Tuning& tuning)
    : settings_(settings), tuning_(tuning), filter_(tuning.filter) {
  interval_mean_ = settings.gyro.output == GyroSettings::Output::interval_mean;
  // Delays not configured, nor measured before the run, are measured while it goes.
  measure_gyro_delay_ = tuning.gyro_delay_source == TuningSource::fallback;
  measure_acc_delay_ = tuning.acc_delay_source == TuningSource::fallback;
  gyro_delay_s_ = tuning.gyro_delay_s;
  MagnetometerSource<double>::Settings ms;
  ms.calibration = tuning.mag_calibration;
  ms.variance_scale = tuning.mag_variance_scale;
  ms.disturbance_fraction = settings.magnetometer.disturbance_fraction;
  ms.noise_sigma = tuning.mag_sigma;
  ms.field_strength = tuning.mag_field_strength;
  ms.min_field_fraction = settings.magnetometer.min_field_fraction;
  mag_ = MagnetometerSource<double>(ms);

  OpticalSettings os;
  os.max_offset_rad = settings.optical.max_offset_rad;
  constexpr double kDeg = kPi<double> / 180.0;
  for (std::size_t i = 0; i < 2; ++i) {
    detectors_[i] = OpticalEventDetector(os, tuning.light_sigma[i]);
    phi_rad_[i] = settings.geometry.light_sensor_angles_deg[i] * kDeg;
  }
  resolver_ = OpticalResolver(phi_rad_[0], phi_rad_[1]);
  if (settings.geometry.light_source_angle_deg)
    source_rad_ = *settings.geometry.light_source_angle_deg * kDeg;

  accelerometers_ = settings.accelerometer.enabled && settings.mode == EstimatorMode::filter &&
                    settings.geometry.accelerometer_radius_m > 0.0;
  GyroSaturationDetector<double>::Settings as;
  as.range_rad_s = settings.accelerometer.range_m_s2.value_or(0.0);  // the detector is unit-free
  as.noise_sigma_rad_s = tuning.acc_sigma_m_s2;
  acc_saturation_ = {GyroSaturationDetector<double>(as), GyroSaturationDetector<double>(as)};

  SaturationHold<double, double>::Settings hs;
  hs.detector.range_rad_s = settings.gyro.range_rad_s.value_or(0.0);
  hs.detector.detect_flat_tops = settings.gyro.detect_saturation;
  hs.detector.noise_sigma_rad_s = tuning.gyro_sigma_rad_s;
  hs.filter = tuning.filter;
  hs.rate_rw_configured = settings.gyro.saturated_rate_rw.has_value();
  hs.rate_rw = settings.gyro.saturated_rate_rw.value_or(0.0);
  saturation_ = SaturationHold<double, double>(hs);
}

bool RollEstimator::process(const io::LogRow& row, EstimateRow& out) {
  ++counts_.rows;
  const bool has_gyro = row.has(Channel::gyro_x);
  double dt = 0.0;

  if (!started_) {
    if (!has_gyro) {
      // Before the first gyro sample only an absolute roll can be kept for the start.
      if (settings_.magnetometer.enabled && row.has(Channel::mag_y) && row.has(Channel::mag_z)) {
        ++counts_.mag_samples;
        const auto m = mag_.measure(row[Channel::mag_y], row[Channel::mag_z]);
        if (m.status == MagSampleStatus::ok && tuning_.mag_usable) pending_mag_ = m.measurement;
      }
      return false;
    }
    const GyroErrors<double> e0{settings_.gyro.initial_scale_error,
                                settings_.gyro.initial_bias_rad_s};
    filter_.initialise(0.0, e0, row[Channel::gyro_x]);
    if (pending_mag_) {
      filter_.reset_roll(pending_mag_->roll_rad, pending_mag_->variance_rad2);
      absolute_set_ = true;
    }
    started_ = true;
    last_t_ = row.t_s;
  } else if (has_gyro) {
    // The state moves on gyro rows only; a correction on a row of its own is referred to
    // the state's instant (offset_s), so the gyro is never held over part of its interval.
    dt = row.t_s - last_t_;
    const double before = filter_.roll_unwrapped();
    bool saturated = false;
    const double gyro = gyro_input(row.t_s, row[Channel::gyro_x], dt, saturated);
    const double raw_before = filter_.last_gyro();
    if (interval_mean_ && !saturated)
      filter_.predict_interval_mean(gyro, dt);
    else
      filter_.predict(gyro, dt);
    if (dt > 0.0) raw_angle_ += (interval_mean_ ? gyro : 0.5 * (raw_before + gyro)) * dt;
    // The held rate is no gyro angle, and the filter behind a clipping gyro lags otherwise
    // than its delay: the fit is of the stretch before the first saturation (as the
    // magnetometer's is), or starts afresh after it when there was none.
    if (saturated) {
      if (tuning_.gyro_delay_refined) measure_gyro_delay_ = false;
      drift_started_ = false;
    }
    psi_ += filter_.roll_unwrapped() - before;
    if (saturated) {
      row_.sources |= io::kGyroSaturated;
      ++counts_.gyro_saturated;
    }
    last_t_ = row.t_s;
  }
  ahead_s_ = row.t_s - last_t_ + gyro_delay_s_;

  if (settings_.magnetometer.enabled && row.has(Channel::mag_y) && row.has(Channel::mag_z))
    handle_magnetometer(row, row_);
  if (settings_.optical.enabled && settings_.mode == EstimatorMode::filter &&
      (row.has(Channel::light_1) || row.has(Channel::light_2))) {
    // The resolver weighs a sample by the interval since the previous light sample.
    const double light_dt = have_light_t_ ? row.t_s - last_light_t_ : 0.0;
    last_light_t_ = row.t_s;
    have_light_t_ = true;
    handle_optical(row, light_dt, row_);
  }
  const bool accelerometers = accelerometers_;
  if (accelerometers && has_gyro && dt > 0.0) {
    // The rate's derivative, for the accelerometers' tangential term: the gyro's own change
    // (the updates' corrections of the rate are no acceleration), smoothed over ~20 ms.
    const double gyro = filter_.last_gyro();
    const double c = 1.0 / (1.0 + filter_.errors().scale_error);
    if (have_rate_dot_gyro_)
      rate_dot_ += std::min(1.0, dt / 0.02) * (c * (gyro - rate_dot_gyro_) / dt - rate_dot_);
    rate_dot_gyro_ = gyro;
    have_rate_dot_gyro_ = true;
  }
  if (accelerometers && row.has(Channel::acc_y) && row.has(Channel::acc_z))
    handle_accelerometer(row, row_);

  if (!has_gyro) return false;
  ++counts_.gyro_rows;
  // The row's estimate: the corrections since the last gyro row, and the state, which is
  // of the gyro's delay before the row's stamp, brought to the stamp by the rate.
  out.t_s = row.t_s;
  out.retimed = row.retimed;
  out.t_text = row.t_text;
  out.t_text_size = row.t_text_size;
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
      std::sqrt(std::max(P(RollFilter<double>::kBias, RollFilter<double>::kBias), 0.0));
  out.gyro_scale_error_sigma =
      std::sqrt(std::max(P(RollFilter<double>::kScale, RollFilter<double>::kScale), 0.0));
  if (settings_.mode == EstimatorMode::magnetometer_only) {
    out.roll_rad = mag_roll_.wrapped();
    out.roll_unwrapped_rad = mag_roll_.unwrapped();
    out.rate_rad_s = row[Channel::gyro_x];
    out.roll_sigma_rad = tuning_.mag_sigma / mag_.field_strength();
  } else if (gyro_delay_s_ != 0.0) {
    const double ahead = filter_.rate() * gyro_delay_s_;
    out.roll_rad = wrap_pi(filter_.roll() + ahead);
    out.roll_unwrapped_rad = filter_.roll_unwrapped() + ahead;
    out.roll_sigma_rad = std::sqrt(filter_.roll_row_at(gyro_delay_s_) * filter_.covariance() *
                                   filter_.roll_row_at(gyro_delay_s_).transpose());
  } else {
    out.roll_rad = filter_.roll();
    out.roll_unwrapped_rad = filter_.roll_unwrapped();
    out.roll_sigma_rad = filter_.roll_sigma();
  }
  return true;
}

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

void RollEstimator::track_gyro_delay(double t_s, double measured_rad, double variance_rad2,
                                     double raw_offset_s) {
  if (!measure_gyro_delay_ || saturation_.active()) return;
  const double angle = raw_angle_ + filter_.last_gyro() * raw_offset_s;
  const double r = wrap_pi(measured_rad - angle);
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
  const double drift = (filter_.rate() - filter_.last_gyro()) * (t_s - drift_last_t_);
  const double off = wrap_pi(r - (drift_trend_ + drift));
  if (std::fabs(off) > std::max(kDriftOutlierRad, 10.0 * std::sqrt(variance_rad2))) return;
  drift_trend_ += drift + std::min(1.0, std::fabs(t_s - drift_last_t_) / kDriftTrendS + 0.01) * off;
  drift_residual_ += drift + wrap_pi(r - (drift_residual_ + drift));
  optical_drift_.decay(std::exp(-std::fabs(t_s - drift_last_t_) / kDriftWindowS));
  drift_last_t_ = t_s;
  optical_drift_.add(t_s, angle, filter_.last_gyro(), drift_residual_);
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
  gyro_delay_s_ = settings_.optical.delay_s - f->delay_s;
  tuning_.gyro_delay_s = gyro_delay_s_;
  tuning_.gyro_delay_source = TuningSource::measured;
  tuning_.gyro_delay_refined = true;
  ++counts_.gyro_delay_refinements;
}

double RollEstimator::roll_at(double offset_s) const noexcept {
  return spinroll::roll_at(filter_, offset_s);
}

// The optical roll counts as present when it corrected the filter this recently, s.
constexpr double kOpticalRecentS = 0.05;
// The delay regression: its window, how often it is solved, what it needs.
constexpr double kDelayWindowS = 10.0;
constexpr double kDelayEveryS = 2.0;
constexpr double kDelayMinRateSpread = 2.0;  // rad/s, RMS spread of the rate in the window
constexpr double kDelaySignificance = 10.0;  // the slope in its standard errors

double RollEstimator::gyro_input(double t_s, double gyro_rad_s, double dt_s, bool& saturated) {
  if (settings_.mode != EstimatorMode::filter) return gyro_rad_s;
  const std::uint64_t episodes = saturation_.episodes();
  const double input = saturation_.input(filter_, t_s, gyro_rad_s, dt_s, saturated);
  counts_.saturations += saturation_.episodes() - episodes;
  return input;
}

UpdateDiagnostics<double> RollEstimator::delayed_roll_update(double measured_rad,
                                                             double variance_rad2, double delay_s) {
  return spinroll::delayed_roll_update(filter_, offset_s(delay_s), measured_rad, variance_rad2,
                                       settings_.gate.sigma);
}

void RollEstimator::handle_magnetometer(const io::LogRow& row, EstimateRow& out) {
  ++counts_.mag_samples;
  out.mag_sample = true;
  if (!tuning_.mag_usable) return;  // the calibration picture said: do not use it
  const auto sample = mag_.measure(row[Channel::mag_y], row[Channel::mag_z]);
  if (sample.status != MagSampleStatus::ok) {
    // A weak or disturbed field: the gyro, with the latest bias and scale factor,
    // carries the roll until the field is steady again.
    ++(sample.status == MagSampleStatus::weak ? counts_.mag_weak : counts_.mag_disturbed);
    reacquisition_.clear();
    if (sample.status == MagSampleStatus::disturbed) follow_disturbance(row);
    return;
  }
  disturbed_ = false;
  refine_calibration(row);
  RollMeasurement<double> m = sample.measurement;
  m.roll_rad = wrap_pi(m.roll_rad + mag_zero_rad_);
  if (aligning_ > 0) {
    // After a fresh calibration: the new zero is where the filter's roll is.
    const double d = wrap_pi(roll_at(offset_s(tuning_.mag_delay_s)) - m.roll_rad);
    align_.add(d);
    if (--aligning_ == 0) mag_zero_rad_ = wrap_pi(mag_zero_rad_ + align_.mean_rad());
    return;
  }
  switch (settings_.mode) {
    case EstimatorMode::gyro_only:
      if (!absolute_set_) {
        filter_.reset_roll(m.roll_rad, m.variance_rad2);
        absolute_set_ = true;
      }
      return;
    case EstimatorMode::magnetometer_only: {
      // The filter, reset to every sample, carries the gyro's prediction between
      // samples; that follows the magnetometer roll across revolutions.
      filter_.reset_roll(m.roll_rad, m.variance_rad2);
      mag_roll_ = filter_.roll_angle();
      return;
    }
    case EstimatorMode::filter:
      break;
  }
  if (accelerometers_)
    align_accelerometers(row.t_s,
                         wrap_pi(m.roll_rad - filter_.rate() * offset_s(tuning_.mag_delay_s)));
  if (row.t_s - last_optical_t_ < kOpticalRecentS)
    refine_delay(row.t_s, wrap_pi(roll_at(ahead_s_) - m.roll_rad), filter_.rate());
  out.mag = delayed_roll_update(m.roll_rad, m.variance_rad2 * mag_correlation_.scale(),
                                tuning_.mag_delay_s);
  if (std::isfinite(out.mag.innovation) && out.mag.innovation_variance > 0.0)
    mag_correlation_.add(out.mag);
  if (out.mag.accepted()) {
    ++counts_.mag_accepted;
    absolute_set_by_source_ = true;
    out.sources |= io::kSourceMagnetometer;
    reacquisition_.clear();
    return;
  }
  ++counts_.mag_rejected;
  if (out.mag.status != UpdateStatus::rejected_gate || !(settings_.gate.reacquire_after_s > 0.0))
    return;
  // Lost lock, or a field turned for good? Re-acquire when the magnetometer has disagreed
  // with the filter for a while, steadily (a disturbance makes the disagreement wander).
  if (reacquisition_.rejected(row.t_s, out.mag.innovation, m.variance_rad2,
                              settings_.gate.reacquire_after_s)) {
    // The sample's roll brought to the state's instant (its delay and its row's offset).
    filter_.reset_roll(wrap_pi(m.roll_rad - filter_.rate() * offset_s(tuning_.mag_delay_s)),
                       m.variance_rad2);
    ++counts_.reacquisitions;
  }
}

constexpr double kStandardGravity = 9.80665;  // m/s^2: the leak's scale (any site's g is near)

// The accelerometers' zero against another absolute source: averaged over this long,
// used after this many samples; an accelerometer sample this recent (s) is compared.
constexpr double kAccZeroWindowS = 30.0;
constexpr std::uint64_t kAccZeroSettleSamples = 500;
constexpr double kAccRecentS = 0.01;

void RollEstimator::align_accelerometers(double t_s, double measured_roll_rad) {
  // zero = roll - gravity roll = (measured - filter) - (gravity - filter), the latter from
  // the latest accelerometer sample used (the filter carries the roll between).
  if (!(t_s - acc_minus_t_ < kAccRecentS)) return;
  const double d = wrap_pi(wrap_pi(measured_roll_rad - filter_.roll()) - acc_minus_filter_);
  ++acc_zero_n_;
  const double w = std::max(std::min(1.0, (t_s - acc_zero_last_t_) / kAccZeroWindowS),
                            1.0 / static_cast<double>(acc_zero_n_));
  acc_zero_last_t_ = t_s;
  acc_zero_sin_ += w * (std::sin(d) - acc_zero_sin_);
  acc_zero_cos_ += w * (std::cos(d) - acc_zero_cos_);
  acc_zero_rad_ = std::atan2(acc_zero_sin_, acc_zero_cos_);
}

void RollEstimator::handle_accelerometer(const io::LogRow& row, EstimateRow& out) {
  ++counts_.acc_samples;
  // A clipped axis is no measurement (range limits; the detectors follow every sample).
  const bool clipped_y = acc_saturation_[0].saturated(row[Channel::acc_y]);
  const bool clipped_z = acc_saturation_[1].saturated(row[Channel::acc_z]);
  if (clipped_y || clipped_z) {
    ++counts_.acc_saturated;
    return;
  }
  // Called with a configured radius only (docs/formats.md section 4): without it the
  // centripetal term cannot be told from gravity.
  const double r = settings_.geometry.accelerometer_radius_m;
  // The samples are of t - delay: the rate then (the acceleration known from the gyro).
  const double rate = filter_.rate() + rate_dot_ * offset_s(tuning_.acc_delay_s);
  const double c = 1.0 / (1.0 + filter_.errors().scale_error);
  const auto& P = filter_.covariance();

  // Centripetal rate: over one revolution acc_y is fitted with a0 + a1 cos psi + a2 sin psi;
  // gravity goes into the harmonic, a0 is -omega^2 r (exactly, even when psi's revolution
  // is not quite the true one). Against the filter's mean omega^2 over the same revolution
  // that measures the rate error c (omega dk + db), H = [0, c omega, c].
  {
    if (!acc_rev_started_) {
      acc_rev_started_ = true;
      acc_rev_start_psi_ = psi_;
      acc_sum_w2_ = acc_sum_w_ = 0.0;
      acc_normal_.setZero();
      acc_rhs_.setZero();
      acc_rev_n_ = 0;
    }
    const double psi = ahead_s_ == 0.0 ? psi_ : psi_ + filter_.rate() * ahead_s_;
    const Eigen::Vector3d h(1.0, std::cos(psi), std::sin(psi));
    acc_normal_ += h * h.transpose();
    acc_rhs_ += h * row[Channel::acc_y];
    // The gyro value behind this rate: the revolution's mean rate is formed at its end
    // with the errors estimated then, so that it is what H = [0, c omega, c] describes.
    const double g = rate * (1.0 + filter_.errors().scale_error) + filter_.errors().bias_rad_s;
    acc_sum_w2_ += g * g;
    acc_sum_w_ += g;
    ++acc_rev_n_;
    if (std::fabs(psi_ - acc_rev_start_psi_) >= kTwoPi<double>) {
      const double n = static_cast<double>(acc_rev_n_);
      const Eigen::Matrix3d inv = acc_normal_.inverse();  // 3x3, well conditioned over a revolution
      const double a0 = (inv * acc_rhs_)(0);
      const double w2_acc = -a0 / r;
      const double b = filter_.errors().bias_rad_s;
      const double g_mean = acc_sum_w_ / n;
      const double w_mean = c * (g_mean - b);
      const double w2_filter = c * c * std::max(0.0, acc_sum_w2_ / n - 2.0 * b * g_mean + b * b);
      if (w2_acc > 0.0 && acc_rev_n_ >= 8 && std::fabs(w_mean) > 0.0 && inv.allFinite()) {
        const double w_acc = std::copysign(std::sqrt(w2_acc), w_mean);
        const double w_filter = std::copysign(std::sqrt(w2_filter), w_mean);
        // The fitted constant's noise, and the gravity leaking in, as a rate: psi is off the
        // true revolution by the rate's error, growing as (dw / w) psi over it, so the signal
        // holds g (dw / w) psi sin psi beyond the fitted terms; 1, cos and sin being
        // orthogonal over the revolution, a0 takes its mean, -g dw / w (docs/accelerometer.md).
        const double var_w = c * c * (w_mean * w_mean * P(1, 1) + 2.0 * w_mean * P(1, 2) + P(2, 2));
        const double stretch_rad = std::sqrt(std::max(0.0, var_w)) / std::fabs(w_mean);
        const double sigma_a0 =
            std::hypot(tuning_.acc_sigma_m_s2 * std::sqrt(std::max(inv(0, 0), 0.0)),
                       kStandardGravity * stretch_rad);
        const double sigma_w = sigma_a0 / (2.0 * std::fabs(w_acc) * r);
        // The filter's mean rate over the revolution holds the gyro's white noise, which is
        // not in the error state: its mean over the revolution's samples adds to R.
        const double gyro_mean_var =
            c * c * tuning_.gyro_sigma_rad_s * tuning_.gyro_sigma_rad_s / n;
        const RollFilter<double>::Row3 H(0.0, c * w_mean, c);
        const auto d = filter_.update(H, w_filter - w_acc, sigma_w * sigma_w + gyro_mean_var,
                                      settings_.gate.sigma);
        if (d.accepted()) ++counts_.acc_rate_updates;
      }
      acc_rev_started_ = false;
    }
  }

  // Gravity roll: the rigid-body terms removed with the filter's rate, whose uncertainty
  // adds 2 |omega| r sigma_rate to the radial axis.
  const double var_rate = c * c * (rate * rate * P(1, 1) + 2.0 * rate * P(1, 2) + P(2, 2));
  // The rate of this row holds the gyro sample's white noise too (not in the error state).
  const double var_rate_sample =
      var_rate + c * c * tuning_.gyro_sigma_rad_s * tuning_.gyro_sigma_rad_s;
  const double sigma_centripetal =
      2.0 * std::fabs(rate) * r * std::sqrt(std::max(0.0, var_rate_sample));
  const double sigma = std::hypot(tuning_.acc_sigma_m_s2, sigma_centripetal);
  const auto m = gravity_roll(row[Channel::acc_y], row[Channel::acc_z], rate, rate_dot_, r, sigma);
  if (!m) return;  // gravity does not stand clear of the noise (a vertical axis, or no rate yet)
  // The rate's error is common to all samples (not noise that averages out): the gravity
  // roll waits until it moves the radial axis less than the accelerometers' own noise.
  if (2.0 * std::fabs(rate) * r * std::sqrt(std::max(0.0, var_rate)) > tuning_.acc_sigma_m_s2)
    return;
  // Gravity is the zero ("up") unless another absolute source references the roll (the
  // magnetometer's zero is the field's direction, the optical one the light source's):
  // then the accelerometers' zero is measured against that source's own samples (see
  // align_accelerometers: not against the filter's roll, which the gravity roll itself
  // pulls), and the gravity roll is used once that has settled. When the other sources
  // drop out, the zero stays and gravity carries the roll.
  acc_minus_filter_ = wrap_pi(m->roll_rad - roll_at(offset_s(tuning_.acc_delay_s)));
  if (absolute_set_by_source_ && measure_acc_delay_) {
    // The gravity roll as of its stamp against the filter's roll there, which another
    // absolute source holds: -omega d_acc plus the zero, followed across the circle.
    const double res = wrap_pi(m->roll_rad - roll_at(ahead_s_));
    acc_residual_ = have_acc_residual_ ? acc_residual_ + wrap_pi(res - acc_residual_) : res;
    have_acc_residual_ = true;
    if (const auto e = acc_delay_tracker_.add(row.t_s, filter_.rate(), acc_residual_)) {
      tuning_.acc_delay_s = e->delay_s;
      tuning_.acc_delay_source = TuningSource::measured;
      ++counts_.acc_delay_refinements;
    }
  }
  acc_minus_t_ = row.t_s;
  if (absolute_set_by_source_) {
    if (acc_zero_n_ < kAccZeroSettleSamples) return;
  } else if (!acc_zero_rad_) {
    acc_zero_rad_ = 0.0;
  }
  const auto d = delayed_roll_update(wrap_pi(m->roll_rad + *acc_zero_rad_), m->variance_rad2,
                                     tuning_.acc_delay_s);
  if (d.accepted()) {
    ++counts_.acc_accepted;
    out.sources |= io::kSourceAccelerometer;
  } else {
    ++counts_.acc_rejected;
  }
}

void RollEstimator::refine_delay(double t_s, double residual_rad, double rate_rad_s) {
  // With the filter's roll held by the optical source (light sensors see the source
  // without an anti-alias filter), the magnetometer's residual against it is its delay
  // times the rate plus a constant: r = roll - roll_mag = w d + c. The slope of r on w
  // over a window measures d; the filter, pulled a little by the magnetometer itself,
  // makes each measurement fall short by that pull, and the next one, made with the
  // delay compensated, closes the gap (a fixed-point iteration).
  if (!delay_started_) {
    delay_started_ = true;
    delay_w0_ = rate_rad_s;
    delay_last_t_ = t_s;
    delay_next_t_ = t_s + kDelayEveryS;
  }
  const double decay = std::exp(-(t_s - delay_last_t_) / kDelayWindowS);
  delay_last_t_ = t_s;
  const double w = rate_rad_s - delay_w0_;
  delay_s0_ = decay * delay_s0_ + 1.0;
  delay_sw_ = decay * delay_sw_ + w;
  delay_sww_ = decay * delay_sww_ + w * w;
  delay_sr_ = decay * delay_sr_ + residual_rad;
  delay_swr_ = decay * delay_swr_ + w * residual_rad;
  delay_srr_ = decay * delay_srr_ + residual_rad * residual_rad;
  if (t_s < delay_next_t_) return;
  delay_next_t_ = t_s + kDelayEveryS;
  const double n = delay_s0_;
  if (!(n > 100.0)) return;
  const double mw = delay_sw_ / n, mr = delay_sr_ / n;
  const double vw = delay_sww_ / n - mw * mw;
  if (!settings_.magnetometer.delay_s && vw > kDelayMinRateSpread * kDelayMinRateSpread) {
    const double slope = (delay_swr_ / n - mw * mr) / vw;
    const double vr = std::max(0.0, delay_srr_ / n - mr * mr - slope * slope * vw);
    // The residuals are correlated over the filter's time constant; count one in ten.
    const double se = std::sqrt(vr / (0.1 * n * vw));
    if (std::fabs(slope) > kDelaySignificance * se && std::fabs(slope) < 0.05) {
      tuning_.mag_delay_s = slope;
      tuning_.mag_delay_sigma_s = se;
      tuning_.mag_delay_source = TuningSource::measured;
      tuning_.mag_delay_refined = true;
      ++counts_.mag_delay_refinements;
    }
  }
  // What is left at the mean rate is the magnetometer zero's offset from the optical
  // roll's. The light source is fixed where the field is not always (a motor's field
  // moves the magnetometer's zero with its current, a calibration refit moves it a
  // little): while the optical source corrects the filter the magnetometer follows its
  // zero, and adds what it knows of the roll between the optical corrections and of
  // the rate. The window's residuals move with the zero, so the next solution does not
  // count the same offset again.
  const double c = mr - tuning_.mag_delay_s * (mw + delay_w0_);
  mag_zero_rad_ = wrap_pi(mag_zero_rad_ + c);
  delay_srr_ += -2.0 * c * delay_sr_ + c * c * delay_s0_;
  delay_sr_ -= c * delay_s0_;
  delay_swr_ -= c * delay_sw_;
}

// One magnetometer sample in this many goes into the windowed refinement.
constexpr std::uint64_t kRefineStride = 8;

void RollEstimator::refine_calibration(const io::LogRow& row) {
  const auto& ms = settings_.magnetometer;
  if (ms.calibration != MagnetometerSettings::Calibration::automatic || !(ms.refine_every_s > 0.0))
    return;
  const auto& cal = mag_.settings().calibration;
  if (!refine_started_) {
    refine_started_ = true;
    const double det = cal.soft_iron[0] * cal.soft_iron[3] - cal.soft_iron[1] * cal.soft_iron[2];
    refinement_.set_normalisation(cal.offset[0], cal.offset[1], 1.0 / std::sqrt(std::fabs(det)));
    refine_last_t_ = row.t_s;
    refine_next_t_ = row.t_s + ms.refine_every_s;
  }
  // An exponential window of refine_window_s over the samples' times, of one sample in
  // kRefineStride: plenty for a fit, and a small cost per row.
  if (++refine_count_ % kRefineStride == 0) {
    refinement_.decay(std::exp(-(row.t_s - refine_last_t_) / ms.refine_window_s));
    refine_last_t_ = row.t_s;
    refinement_.add(row[Channel::mag_y], row[Channel::mag_z]);
  }
  if (row.t_s < refine_next_t_) return;
  refine_next_t_ = row.t_s + ms.refine_every_s;
  const auto fit = refinement_.fit();
  if (!fit.calibration || refinement_.coverage() < 0.9 || fit.calibration->axis_ratio() > 2.0)
    return;
  auto s = mag_.settings();
  s.calibration.offset = fit.calibration->offset;
  s.calibration.soft_iron = fit.calibration->soft_iron;
  s.field_strength = mag_.field_strength();
  mag_ = MagnetometerSource<double>(s);
  ++counts_.mag_refinements;
}

void RollEstimator::follow_disturbance(const io::LogRow& row) {
  const double after = settings_.magnetometer.recalibrate_after_s;
  if (!(after > 0.0)) return;
  const auto& cal = mag_.settings().calibration;
  if (!disturbed_) {
    disturbed_ = true;
    disturbed_since_ = row.t_s;
    // Normalise around the old centre with the old field strength (raw units).
    const double det = cal.soft_iron[0] * cal.soft_iron[3] - cal.soft_iron[1] * cal.soft_iron[2];
    recalibration_.set_normalisation(cal.offset[0], cal.offset[1], 1.0 / std::sqrt(std::fabs(det)));
  }
  // Keep the most recent samples only: the field may have settled after a transition.
  recalibration_.decay(1.0 - 1.0 / 4096.0);
  recalibration_.add(row[Channel::mag_y], row[Channel::mag_z]);
  if (row.t_s - disturbed_since_ < after) return;
  const auto fit = recalibration_.fit();
  if (!fit.calibration || recalibration_.coverage() < 0.9) return;
  // The field changed for good: calibrate afresh and align the new zero.
  auto ms = mag_.settings();
  ms.calibration.offset = fit.calibration->offset;
  ms.calibration.soft_iron = fit.calibration->soft_iron;
  ms.field_strength = 1.0;
  mag_ = MagnetometerSource<double>(ms);
  ++counts_.mag_recalibrations;
  refine_started_ = false;
  disturbed_ = false;
  aligning_ = 256;
  align_ = CircularMean{};
  mag_zero_rad_ = 0.0;
}

// The resolver's offsets and amplitudes average over this many seconds, and revolutions.
constexpr double kResolverWindowS = 5.0;
constexpr double kResolverWindowRevs = 100.0;

void RollEstimator::handle_optical(const io::LogRow& row, double dt_s, EstimateRow& out) {
  using Mode = OpticalSourceSettings::Mode;
  const Mode mode = settings_.optical.mode;
  const auto& use = settings_.optical.use_sensor;
  const bool both = use[0] && use[1] && row.has(Channel::light_1) && row.has(Channel::light_2);
  bool resolver_used = false;
  if (both && mode != Mode::events) {
    // Offsets and amplitudes average over ten revolutions, half a second at least.
    const double rate = std::fabs(filter_.rate());
    const double window_s =
        std::max(kResolverWindowS,
                 rate > 0.0 ? kResolverWindowRevs * kTwoPi<double> / rate : kResolverWindowS);
    const double weight = std::clamp(dt_s / window_s, 1e-6, 1.0);
    const auto r = resolver_.add(row[Channel::light_1], row[Channel::light_2], weight,
                                 tuning_.light_sigma[0], tuning_.light_sigma[1]);
    if (r && (resolver_.adequate() || mode == Mode::resolver)) {
      resolver_used = true;
      // The source angle is configured, or was fixed by the first event, or is fixed
      // now: the first resolver sample keeps the roll where it is (a standard angle).
      if (!optical_source_rad_)
        optical_source_rad_ =
            source_rad_ ? *source_rad_
                        : wrap_pi(roll_at(offset_s(settings_.optical.delay_s)) - r->theta);
      if (accelerometers_)
        align_accelerometers(row.t_s,
                             wrap_pi(r->theta + *optical_source_rad_ -
                                     filter_.rate() * offset_s(settings_.optical.delay_s)));
      out.optical = delayed_roll_update(wrap_pi(r->theta + *optical_source_rad_), r->variance,
                                        settings_.optical.delay_s);
      ++counts_.resolver_updates;
      track_gyro_delay(row.t_s, wrap_pi(r->theta + *optical_source_rad_), r->variance,
                       row.t_s - settings_.optical.delay_s - last_t_);
      if (out.optical.accepted()) {
        ++counts_.optical_accepted;
        out.sources |= io::kSourceOptical;
        last_optical_t_ = row.t_s;
        absolute_set_by_source_ = true;
      } else {
        ++counts_.optical_rejected;
      }
    }
  }
  // The event detectors follow the signals all the time, so that they are ready when
  // the resolver fails its adequacy test.
  // The gyro-only roll at the row's stamp, which the detectors locate the peaks on.
  const double psi = ahead_s_ == 0.0 ? psi_ : psi_ + filter_.rate() * ahead_s_;
  for (int i = 0; i < 2; ++i) {
    const Channel c = i == 0 ? Channel::light_1 : Channel::light_2;
    if (!use[static_cast<std::size_t>(i)] || !row.has(c)) continue;
    const auto event = detectors_[static_cast<std::size_t>(i)].add(psi, row[c]);
    if (!event) continue;
    ++counts_.optical_events;
    if (event->status != OpticalEventStatus::valid) {
      ++counts_.optical_rejected;
      continue;
    }
    if (!resolver_used && mode != Mode::resolver) apply_event(i, *event, out);
  }
}

void RollEstimator::apply_event(int sensor, const OpticalEvent& event, EstimateRow& out) {
  const auto k = static_cast<std::size_t>(sensor);
  // Corrections applied so far: the filter's roll is psi plus these.
  const double corrections = filter_.roll_unwrapped() - psi_;
  // A light sensor's delay d: the peak was seen d after it happened, when the roll had
  // moved on by rate d.
  const double d_optical = settings_.optical.delay_s;
  const double roll_at_peak = event.psi_peak - filter_.rate() * d_optical + corrections;
  // All sensors see one source: sensor k peaks where roll + phi_k = source angle. With
  // no configured source angle the first peak of any sensor fixes it (the paper's
  // standard angle: the gyro roll at that peak), and that first event is itself a
  // measurement with zero innovation, which makes the roll relative to it.
  if (!optical_source_rad_)
    optical_source_rad_ = source_rad_ ? *source_rad_ : roll_at_peak + phi_rad_[k];
  const double standard = *optical_source_rad_ - phi_rad_[k];
  // The roll error at the peak, taken back from the state's instant (or forward, for a
  // peak located after it, between gyro rows): d_alpha(peak) = d_alpha(state) -
  // c (omega dk + db) (t_state - t_peak).
  const double rate = filter_.rate();
  const double since_s = (rate != 0.0 ? (psi_ - event.psi_peak) / rate : 0.0) + d_optical;
  const double c = 1.0 / (1.0 + filter_.errors().scale_error);
  const double z = wrap_pi(roll_at_peak - standard);
  // The gyro noise between the peak and the state is not in the error state: add it to R.
  const double R = event.variance + tuning_.filter.gyro_noise_psd * c * c * std::fabs(since_s);
  out.optical = filter_.update(filter_.roll_row_at(-since_s), z, R, settings_.gate.sigma);
  track_gyro_delay(last_t_, standard, event.variance, -(since_s + gyro_delay_s_));
  if (out.optical.accepted()) {
    ++counts_.optical_accepted;
    out.sources |= io::kSourceOptical;
    last_optical_t_ = last_t_;
    absolute_set_by_source_ = true;
  } else {
    ++counts_.optical_rejected;
  }
}

}  // namespace spinroll
