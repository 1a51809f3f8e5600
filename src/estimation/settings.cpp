#include "spinroll/estimation/settings.hpp"

#include <cmath>

namespace spinroll {

std::optional<std::string> EstimatorSettings::validate() const {
  if (gyro.noise_sigma_rad_s && !(*gyro.noise_sigma_rad_s > 0.0))
    return "gyro.noise_sigma_rad_s must be positive";
  if (gyro.arw_rad_s_sqrt_hz && !(*gyro.arw_rad_s_sqrt_hz > 0.0))
    return "gyro.arw_rad_s_sqrt_hz must be positive";
  if (gyro.noise_sigma_rad_s && gyro.arw_rad_s_sqrt_hz)
    return "gyro.arw_rad_s_sqrt_hz and gyro.noise_sigma_rad_s are exclusive: give one";
  if (!(gyro.scale_rw >= 0.0)) return "gyro.scale_rw must be non-negative";
  if (!(gyro.bias_rw_rad_s >= 0.0)) return "gyro.bias_rw_rad_s must be non-negative";
  if (!(gyro.initial_bias_sigma_rad_s > 0.0))
    return "gyro.initial_bias_sigma_rad_s must be positive";
  if (!(gyro.initial_scale_sigma > 0.0)) return "gyro.initial_scale_sigma must be positive";
  if (!(gyro.initial_scale_error > -1.0)) return "gyro.initial_scale_error must be above -1";
  if (gyro.delay_s && !(std::fabs(*gyro.delay_s) <= kMaxDelayS))
    return "gyro.delay_s must lie within +-0.1 s";
  if (magnetometer.noise_sigma && !(*magnetometer.noise_sigma > 0.0))
    return "magnetometer.noise_sigma must be positive";
  const auto& a = magnetometer.soft_iron;
  const double det = a[0] * a[3] - a[1] * a[2];
  if (!(std::fabs(det) > 1e-12)) return "magnetometer.soft_iron must be invertible";
  if (!(gate.sigma >= 0.0)) return "gate.sigma must be non-negative";
  if (warmup.max_rows < 0 || warmup.gyro_samples < 0 || warmup.mag_samples < 0)
    return "warmup counts must be non-negative";
  if (geometry.encoder_counts_per_rev < 1) return "encoder.counts_per_rev must be positive";
  return std::nullopt;
}

}  // namespace spinroll
