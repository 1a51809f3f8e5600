// The C API of spinroll_fw.h over RealtimeEstimator<float, MicrosecondStamp>, the real-time
// part the desktop estimator is built from (include/spinroll/estimation/realtime_*.hpp).
#include "spinroll_fw.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <new>

#include "spinroll/estimation/realtime_estimator.hpp"

namespace {

using spinroll::MicrosecondStamp;
// The optical events and the accelerometers are built in unless the build leaves them out
// (firmware/CMakeLists.txt: SPINROLL_FW_EVENTS, SPINROLL_FW_ACCELEROMETERS).
#ifndef SPINROLL_FW_EVENTS
#define SPINROLL_FW_EVENTS 1
#endif
#ifndef SPINROLL_FW_ACCELEROMETERS
#define SPINROLL_FW_ACCELEROMETERS 1
#endif
using Estimator = spinroll::RealtimeEstimator<float, MicrosecondStamp, SPINROLL_FW_EVENTS != 0,
                                              SPINROLL_FW_ACCELEROMETERS != 0>;

static_assert(sizeof(Estimator) <= SPINROLL_FW_STATE_BYTES, "SPINROLL_FW_STATE_BYTES is too small");
static_assert(alignof(Estimator) <= alignof(spinroll_fw_t), "the state's alignment is too small");
// Only 4-byte members and no padding: a host writes the configuration for the target.
static_assert(sizeof(spinroll_fw_config) == 43 * 4,
              "spinroll_fw_config has padding or other members");

Estimator& estimator(spinroll_fw_t* fw) noexcept {
  return *std::launder(reinterpret_cast<Estimator*>(fw->bytes));
}

int status_code(spinroll::UpdateStatus s) noexcept {
  switch (s) {
    case spinroll::UpdateStatus::accepted:
      return SPINROLL_FW_ACCEPTED;
    case spinroll::UpdateStatus::rejected_gate:
      return SPINROLL_FW_REJECTED_GATE;
    case spinroll::UpdateStatus::rejected_non_finite:
      return SPINROLL_FW_REJECTED_NON_FINITE;
    case spinroll::UpdateStatus::rejected_variance:
      return SPINROLL_FW_REJECTED_VARIANCE;
    case spinroll::UpdateStatus::skipped:
      return SPINROLL_FW_SKIPPED;
  }
  return SPINROLL_FW_SKIPPED;
}

bool finite_nonnegative(float v) noexcept {
  return std::isfinite(v) && v >= 0.0f;
}
bool finite_positive(float v) noexcept {
  return std::isfinite(v) && v > 0.0f;
}

}  // namespace

extern "C" {

// Start-up calls: optimised for size.
[[gnu::cold]] void spinroll_fw_default_config(spinroll_fw_config* cfg) {
  *cfg = spinroll_fw_config{};
  cfg->gyro_sigma_rad_s = 0.01f;
  cfg->gyro_dt_s = 1e-3f;
  cfg->gyro_scale_rw = 1e-6f;
  cfg->gyro_bias_rw_rad_s = 1e-5f;
  cfg->initial_bias_sigma_rad_s = 0.05f;
  cfg->initial_scale_sigma = 0.1f;
  cfg->detect_saturation = 1;
  cfg->mag_enabled = 1;
  cfg->mag_soft_iron[0] = cfg->mag_soft_iron[3] = 1.0f;
  cfg->mag_noise_sigma = 0.01f;
  cfg->mag_field_strength = 1.0f;
  cfg->mag_min_field_fraction = 0.25f;
  cfg->mag_disturbance_fraction = 0.1f;
  cfg->mag_variance_scale = 1.0f;
  cfg->optical_enabled = 1;
  cfg->optical_mode = SPINROLL_FW_OPTICAL_AUTOMATIC;
  cfg->light_max_offset_rad = 0.6f;
  cfg->light_sensor_angle_rad[1] = 1.57079632679f;
  cfg->acc_noise_sigma_m_s2 = 0.05f;
  cfg->gate_sigma = 5.0f;
  cfg->reacquire_after_s = 1.0f;
}

[[gnu::cold]] int spinroll_fw_init(spinroll_fw_t* fw, const spinroll_fw_config* c) {
  if (fw == nullptr || c == nullptr) return -1;
  if (!finite_positive(c->gyro_sigma_rad_s) || !finite_positive(c->gyro_dt_s) ||
      !finite_nonnegative(c->gyro_scale_rw) || !finite_nonnegative(c->gyro_bias_rw_rad_s) ||
      !std::isfinite(c->initial_bias_rad_s) || !(c->initial_scale_error > -0.9f) ||
      !std::isfinite(c->initial_scale_error) || !std::isfinite(c->gyro_delay_s) ||
      !finite_nonnegative(c->gyro_range_rad_s) || !std::isfinite(c->saturated_rate_rw) ||
      !finite_positive(c->mag_noise_sigma) || !finite_positive(c->mag_field_strength) ||
      !finite_nonnegative(c->mag_min_field_fraction) ||
      !finite_positive(c->mag_disturbance_fraction) || !finite_positive(c->mag_variance_scale) ||
      !std::isfinite(c->mag_delay_s) || !finite_nonnegative(c->light_noise_sigma[0]) ||
      !finite_nonnegative(c->light_noise_sigma[1]) ||
      !std::isfinite(c->light_sensor_angle_rad[0]) ||
      !std::isfinite(c->light_sensor_angle_rad[1]) || !std::isfinite(c->light_source_rad) ||
      !std::isfinite(c->light_delay_s) || !finite_positive(c->light_max_offset_rad) ||
      !finite_nonnegative(c->gate_sigma) || !std::isfinite(c->reacquire_after_s) ||
      (c->acc_enabled &&
       (!finite_positive(c->acc_radius_m) || !finite_positive(c->acc_noise_sigma_m_s2) ||
        !std::isfinite(c->acc_delay_s) || !finite_nonnegative(c->acc_range_m_s2))))
    return -1;
  for (const float v : c->mag_offset)
    if (!std::isfinite(v)) return -1;
  for (const float v : c->mag_soft_iron)
    if (!std::isfinite(v)) return -1;
  // Two sensors at the same angle cannot resolve the roll.
  if (c->optical_enabled && c->optical_mode != SPINROLL_FW_OPTICAL_EVENTS &&
      !(std::fabs(spinroll::sin_of(spinroll::wrap_pi(c->light_sensor_angle_rad[0] -
                                                     c->light_sensor_angle_rad[1]))) > 1e-3f))
    return -1;

  spinroll::RealtimeSettings<float> s;
  // Per-sample variance sigma^2 at interval dt is a white-noise intensity sigma^2 dt.
  s.filter.gyro_noise_psd = c->gyro_sigma_rad_s * c->gyro_sigma_rad_s * c->gyro_dt_s;
  s.filter.scale_rw_psd = c->gyro_scale_rw * c->gyro_scale_rw;
  s.filter.bias_rw_psd = c->gyro_bias_rw_rad_s * c->gyro_bias_rw_rad_s;
  s.filter.initial_bias_sigma_rad_s = c->initial_bias_sigma_rad_s;
  s.filter.initial_scale_sigma = c->initial_scale_sigma;
  s.filter.initial_roll_sigma_rad = spinroll::kPi<float>;
  if (s.filter.validate()) return -1;
  s.initial_errors = {c->initial_scale_error, c->initial_bias_rad_s};
  s.interval_mean = c->gyro_interval_mean != 0;
  s.gyro_delay_s = c->gyro_delay_s;
  s.gyro_range_rad_s = c->gyro_range_rad_s;
  s.detect_saturation = c->detect_saturation != 0;
  s.gyro_sigma_rad_s = c->gyro_sigma_rad_s;
  s.saturated_rate_rw_configured = c->saturated_rate_rw > 0.0f;
  s.saturated_rate_rw = c->saturated_rate_rw;

  s.magnetometer = c->mag_enabled != 0;
  s.mag.calibration.offset = {c->mag_offset[0], c->mag_offset[1]};
  s.mag.calibration.soft_iron = {c->mag_soft_iron[0], c->mag_soft_iron[1], c->mag_soft_iron[2],
                                 c->mag_soft_iron[3]};
  s.mag.noise_sigma = c->mag_noise_sigma;
  s.mag.field_strength = c->mag_field_strength;
  s.mag.min_field_fraction = c->mag_min_field_fraction;
  s.mag.disturbance_fraction = c->mag_disturbance_fraction;
  s.mag.variance_scale = c->mag_variance_scale;
  s.mag_delay_s = c->mag_delay_s;

  s.optical = c->optical_enabled != 0;
  using Mode = spinroll::RealtimeSettings<float>::OpticalMode;
  switch (c->optical_mode) {
    case SPINROLL_FW_OPTICAL_AUTOMATIC:
      s.optical_mode = Mode::automatic;
      break;
    case SPINROLL_FW_OPTICAL_RESOLVER:
      s.optical_mode = Mode::resolver;
      break;
    case SPINROLL_FW_OPTICAL_EVENTS:
      s.optical_mode = Mode::events;
      break;
    default:
      return -1;
  }
  s.event_max_offset_rad = c->light_max_offset_rad;
  for (int i = 0; i < 2; ++i) {
    s.light_sigma[i] = c->light_noise_sigma[i];
    s.light_sensor_angle_rad[i] = spinroll::wrap_pi(c->light_sensor_angle_rad[i]);
  }
  s.light_source_configured = c->light_source_configured != 0;
  s.light_source_rad = c->light_source_rad;
  s.light_delay_s = c->light_delay_s;
  s.accelerometers = c->acc_enabled != 0;
  s.acc_radius_m = c->acc_radius_m;
  s.acc_sigma_m_s2 = c->acc_noise_sigma_m_s2;
  s.acc_delay_s = c->acc_delay_s;
  s.acc_range_m_s2 = c->acc_range_m_s2;
  s.gate_sigma = c->gate_sigma;
  s.reacquire_after_s = c->reacquire_after_s;

  ::new (static_cast<void*>(fw->bytes)) Estimator(s);
  return 0;
}

void spinroll_fw_gyro(spinroll_fw_t* fw, uint32_t t_us, float gyro_rad_s) {
  estimator(fw).gyro(MicrosecondStamp{t_us}, gyro_rad_s);
}

int spinroll_fw_mag(spinroll_fw_t* fw, uint32_t t_us, float mag_y, float mag_z) {
  return status_code(estimator(fw).magnetometer(MicrosecondStamp{t_us}, mag_y, mag_z).status);
}

int spinroll_fw_light(spinroll_fw_t* fw, uint32_t t_us, float light_1, float light_2) {
  return status_code(estimator(fw).light(MicrosecondStamp{t_us}, light_1, light_2).status);
}

int spinroll_fw_accelerometer(spinroll_fw_t* fw, uint32_t t_us, float acc_y, float acc_z) {
  return status_code(estimator(fw).accelerometer(MicrosecondStamp{t_us}, acc_y, acc_z).status);
}

void spinroll_fw_get_estimate(spinroll_fw_t* fw, spinroll_fw_estimate* est) {
  Estimator& e = estimator(fw);
  const auto r = e.estimate();
  est->roll_rad = r.roll_rad;
  est->roll_sigma_rad = r.roll_sigma_rad;
  constexpr std::int64_t kMax = std::numeric_limits<std::int32_t>::max();
  est->revolutions = static_cast<std::int32_t>(r.revolutions > kMax    ? kMax
                                               : r.revolutions < -kMax ? -kMax
                                                                       : r.revolutions);
  est->rate_rad_s = r.rate_rad_s;
  est->gyro_bias_rad_s = r.bias_rad_s;
  est->gyro_scale_error = r.scale_error;
  est->gyro_bias_sigma_rad_s = r.bias_sigma_rad_s;
  est->gyro_scale_error_sigma = r.scale_error_sigma;
  est->sources = e.take_sources();
}

}  // extern "C"
