#include "spinroll/estimation/tuning.hpp"

#include <cmath>

#include "spinroll/core/angle.hpp"

namespace spinroll {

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

  if (m.gyro_per_magnetometer && std::fabs(*m.gyro_per_magnetometer - 1.0) > kGyroRatioTolerance)
    t.gyro_disagrees = true;

  // Per-sample variance sigma^2 at interval dt is a white-noise intensity sigma^2 dt.
  t.filter.gyro_noise_psd = t.gyro_sigma_rad_s * t.gyro_sigma_rad_s * t.gyro_dt_s;
  t.filter.scale_rw_psd = s.gyro.scale_rw * s.gyro.scale_rw;
  t.filter.bias_rw_psd = s.gyro.bias_rw_rad_s * s.gyro.bias_rw_rad_s;
  t.filter.initial_bias_sigma_rad_s = s.gyro.initial_bias_sigma_rad_s;
  t.filter.initial_scale_sigma = s.gyro.initial_scale_sigma;
  t.filter.initial_roll_sigma_rad = kPi<double>;
  return t;
}

}  // namespace spinroll
