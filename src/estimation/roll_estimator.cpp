#include "spinroll/estimation/roll_estimator.hpp"

#include <cmath>

namespace spinroll {

using io::Channel;

const char* to_string(TuningSource s) noexcept {
  switch (s) {
    case TuningSource::configured: return "configured";
    case TuningSource::measured: return "measured";
    case TuningSource::fallback: return "fallback";
  }
  return "unknown";
}

Tuning resolve_tuning(const EstimatorSettings& s, const NoiseLevels& m) {
  Tuning t;
  if (s.gyro.noise_sigma_rad_s) {
    t.gyro_sigma_rad_s = *s.gyro.noise_sigma_rad_s;
    t.gyro_sigma_source = TuningSource::configured;
  } else if (m.gyro_sigma_rad_s && *m.gyro_sigma_rad_s > 0.0) {
    t.gyro_sigma_rad_s = *m.gyro_sigma_rad_s;
    t.gyro_sigma_source = TuningSource::measured;
  } else {
    t.gyro_sigma_rad_s = 0.01;
  }
  t.gyro_dt_s = m.gyro_dt_s.value_or(1e-3);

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
  MagnetometerSource<double>::Settings ms;
  ms.calibration.offset = settings.magnetometer.offset;
  ms.calibration.soft_iron = settings.magnetometer.soft_iron;
  ms.noise_sigma = tuning.mag_sigma;
  ms.field_strength = tuning.mag_field_strength;
  ms.min_field_fraction = settings.magnetometer.min_field_fraction;
  mag_ = MagnetometerSource<double>(ms);
}

bool RollEstimator::process(const io::LogRow& row, EstimateRow& out) {
  ++counts_.rows;
  const bool has_gyro = row.has(Channel::gyro_x);
  out = EstimateRow{};
  out.t_s = row.t_s;

  if (!started_) {
    if (!has_gyro) {
      // Before the first gyro sample only an absolute roll can be kept for the start.
      if (settings_.magnetometer.enabled && row.has(Channel::mag_y) && row.has(Channel::mag_z)) {
        ++counts_.mag_samples;
        if (auto m = mag_.measure(row[Channel::mag_y], row[Channel::mag_z])) pending_mag_ = m;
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
  } else {
    const double dt = row.t_s - last_t_;
    filter_.predict(has_gyro ? row[Channel::gyro_x] : filter_.last_gyro(), dt);
  }
  last_t_ = row.t_s;

  if (settings_.magnetometer.enabled && row.has(Channel::mag_y) && row.has(Channel::mag_z))
    handle_magnetometer(row, out);

  if (!has_gyro) return false;
  ++counts_.gyro_rows;
  const auto& e = filter_.errors();
  out.rate_rad_s = filter_.rate();
  out.gyro_bias_rad_s = e.bias_rad_s;
  out.gyro_scale_error = e.scale_error;
  if (settings_.mode == EstimatorMode::magnetometer_only) {
    out.roll_rad = mag_roll_.wrapped();
    out.roll_unwrapped_rad = mag_roll_.unwrapped();
    out.rate_rad_s = row[Channel::gyro_x];
    out.roll_sigma_rad = tuning_.mag_sigma / mag_.field_strength();
  } else {
    out.roll_rad = filter_.roll();
    out.roll_unwrapped_rad = filter_.roll_unwrapped();
    out.roll_sigma_rad = filter_.roll_sigma();
  }
  return true;
}

void RollEstimator::handle_magnetometer(const io::LogRow& row, EstimateRow& out) {
  ++counts_.mag_samples;
  out.mag_sample = true;
  const auto m = mag_.measure(row[Channel::mag_y], row[Channel::mag_z]);
  if (!m) {
    ++counts_.mag_weak;
    return;
  }
  switch (settings_.mode) {
    case EstimatorMode::gyro_only:
      if (!absolute_set_) {
        filter_.reset_roll(m->roll_rad, m->variance_rad2);
        absolute_set_ = true;
      }
      return;
    case EstimatorMode::magnetometer_only: {
      // The filter, reset to every sample, carries the gyro's prediction between
      // samples; that follows the magnetometer roll across revolutions.
      filter_.reset_roll(m->roll_rad, m->variance_rad2);
      mag_roll_ = filter_.roll_angle();
      return;
    }
    case EstimatorMode::filter:
      break;
  }
  out.mag = filter_.update_roll(m->roll_rad, m->variance_rad2, settings_.gate.sigma);
  if (out.mag.accepted()) {
    ++counts_.mag_accepted;
    consecutive_rejections_ = 0;
    return;
  }
  ++counts_.mag_rejected;
  if (out.mag.status == UpdateStatus::rejected_gate &&
      ++consecutive_rejections_ >= settings_.gate.reacquire_after && settings_.gate.reacquire_after > 0) {
    filter_.reset_roll(m->roll_rad, m->variance_rad2);
    consecutive_rejections_ = 0;
    ++counts_.reacquisitions;
  }
}

}  // namespace spinroll
