/* spinroll firmware: the roll estimator's real-time part for a microcontroller.
 *
 * Life cycle (docs/firmware.md):
 *   spinroll_fw_config cfg; spinroll_fw_default_config(&cfg); ... fill in the board's values;
 *   spinroll_fw_t fw; spinroll_fw_init(&fw, &cfg);
 *   per gyro sample:          spinroll_fw_gyro(&fw, t_us, gyro_rad_s);
 *   per magnetometer sample:  spinroll_fw_mag(&fw, t_us, mag_y, mag_z);
 *   per light-sensor pair:    spinroll_fw_light(&fw, t_us, light_1, light_2);
 *   per accelerometer pair:   spinroll_fw_accelerometer(&fw, t_us, acc_y, acc_z);
 *   whenever wanted:          spinroll_fw_get_estimate(&fw, &est);
 *
 * Time stamps are a free-running 32-bit microsecond counter (wrapping every 71.6 min); a
 * correction sample carries its own stamp, at or after the latest gyro sample's. The
 * library is float only, uses no heap, no exceptions, no I/O, and keeps all of its state in
 * the caller's spinroll_fw_t. Not reentrant on one spinroll_fw_t: call it from one context
 * (or guard it).
 */
#ifndef SPINROLL_FW_H
#define SPINROLL_FW_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The configuration: noise levels, calibration, geometry and delays of the board's
 * sensors, as `spinroll estimate -v` reports them for a log of the board (or as configured
 * in docs/formats.md section 4). Only float and int32_t members: the same layout on every
 * 32- and 64-bit little-endian target, so a host can write it for the target. */
typedef struct spinroll_fw_config {
  /* gyro (docs/model.md section 1) */
  float gyro_sigma_rad_s;   /* per-sample white noise, rad/s */
  float gyro_dt_s;          /* nominal sample interval, s (the noise intensity is sigma^2 dt) */
  float gyro_scale_rw;      /* scale-factor random walk, 1/sqrt(s) */
  float gyro_bias_rw_rad_s; /* zero-bias random walk, rad/s/sqrt(s) */
  float initial_bias_rad_s; /* prior estimates and their 1-sigma */
  float initial_scale_error;
  float initial_bias_sigma_rad_s;
  float initial_scale_sigma;
  float gyro_delay_s;         /* the gyro's own delay (low-pass group delay, latency), s */
  float gyro_range_rad_s;     /* measurement range, rad/s; 0: none (flat tops only) */
  float saturated_rate_rw;    /* held rate's random walk while saturated; <= 0: automatic */
  int32_t gyro_interval_mean; /* 1: a sample is the mean rate since the previous one */
  int32_t detect_saturation;  /* 1: recognise flat tops as saturation */

  /* magnetometer (docs/model.md eqs. (11)-(13)): m_cal = soft_iron * (m_raw - offset) */
  int32_t mag_enabled;
  float mag_offset[2];            /* [y, z], raw units */
  float mag_soft_iron[4];         /* row-major 2x2 */
  float mag_noise_sigma;          /* per component after calibration */
  float mag_field_strength;       /* transverse field after calibration */
  float mag_min_field_fraction;   /* weaker samples are not used */
  float mag_disturbance_fraction; /* a strength change this large (relative) is a disturbance */
  float mag_variance_scale;       /* above 1 for a degraded calibration */
  float mag_delay_s;              /* the magnetometer's delay against the gyro, s */

  /* light sensors (docs/optical.md): the resolver of two sinusoidal signals, and the
   * events (the peak of each revolution's pulse of any shape, one sensor is enough) */
  int32_t optical_enabled;
  int32_t optical_mode;       /* SPINROLL_FW_OPTICAL_*: automatic, resolver or events */
  float light_max_offset_rad; /* events: largest distance of a peak from its prediction */
  float light_noise_sigma[2]; /* per-sample noise of light_1, light_2 */
  float light_sensor_angle_rad[2];
  int32_t light_source_configured;
  float light_source_rad; /* the light source's angle, when configured */
  float light_delay_s;

  /* accelerometers (docs/accelerometer.md): two transverse axes at acc_radius_m from the
   * spin axis, the gravity roll and the centripetal rate */
  int32_t acc_enabled;
  float acc_radius_m;         /* > 0 (without it the centripetal term cannot be removed) */
  float acc_noise_sigma_m_s2; /* per-axis white noise */
  float acc_delay_s;          /* the accelerometers' delay against the gyro, s */
  float acc_range_m_s2;       /* measurement range; 0: none (flat tops only) */

  /* gate */
  float gate_sigma;        /* chi-square gate in standard deviations; 0: off */
  float reacquire_after_s; /* steady gate rejections this long re-acquire the roll */
} spinroll_fw_config;

/* The estimate at the latest gyro sample's stamp. */
typedef struct spinroll_fw_estimate {
  float roll_rad; /* wrapped to (-pi, pi] */
  float roll_sigma_rad;
  int32_t revolutions; /* whole turns: continuous roll = revolutions * 2 pi + roll_rad */
  float rate_rad_s;    /* corrected spin rate (gyro - b) / (1 + k) */
  float gyro_bias_rad_s;
  float gyro_scale_error;
  float gyro_bias_sigma_rad_s;
  float gyro_scale_error_sigma;
  uint32_t sources; /* bits since the previous call: 1 magnetometer, 2 optical, 4 accelerometer,
                       8 gyro saturated */
} spinroll_fw_estimate;

/* spinroll_fw_config.optical_mode, as the desktop's optical.mode: automatic uses the
 * resolver while its adequacy test holds and the events otherwise; resolver uses it even when
 * the test fails; events never uses the resolver. */
enum {
  SPINROLL_FW_OPTICAL_AUTOMATIC = 0,
  SPINROLL_FW_OPTICAL_RESOLVER = 1,
  SPINROLL_FW_OPTICAL_EVENTS = 2
};

/* Update results, as the desktop's UpdateStatus. */
enum {
  SPINROLL_FW_ACCEPTED = 0,
  SPINROLL_FW_REJECTED_GATE = 1,
  SPINROLL_FW_REJECTED_NON_FINITE = 2,
  SPINROLL_FW_REJECTED_VARIANCE = 3,
  SPINROLL_FW_SKIPPED = 4
};

/* The state: opaque, of fixed size, owned by the caller (a static object, say). Aligned for
 * the fixed-size Eigen objects inside (16 bytes). */
#define SPINROLL_FW_STATE_BYTES 1312
#ifdef __cplusplus
#define SPINROLL_FW_ALIGNED alignas(16)
#else
#define SPINROLL_FW_ALIGNED _Alignas(16)
#endif
typedef struct spinroll_fw_t {
  SPINROLL_FW_ALIGNED unsigned char bytes[SPINROLL_FW_STATE_BYTES];
} spinroll_fw_t;

/* The documented defaults (docs/formats.md section 4), for a board to change. */
void spinroll_fw_default_config(spinroll_fw_config* cfg);
/* 0 on success; -1 when a value is out of its domain (the state is then not usable). */
int spinroll_fw_init(spinroll_fw_t* fw, const spinroll_fw_config* cfg);
void spinroll_fw_gyro(spinroll_fw_t* fw, uint32_t t_us, float gyro_rad_s);
/* The update's result (SPINROLL_FW_*). */
int spinroll_fw_mag(spinroll_fw_t* fw, uint32_t t_us, float mag_y, float mag_z);
/* A sensor not sampled at t_us is NaN (the events need one sensor, the resolver both); the
 * result of the last update the samples made (a resolver sample, or an event whose window
 * they closed), SPINROLL_FW_SKIPPED when none. */
int spinroll_fw_light(spinroll_fw_t* fw, uint32_t t_us, float light_1, float light_2);
/* A pair of transverse accelerometer samples, m/s^2: the gravity roll's result
 * (SPINROLL_FW_SKIPPED when none was attempted: clipped, gravity not clear of the noise, the
 * zero not yet aligned with another absolute source, accelerometers disabled). */
int spinroll_fw_accelerometer(spinroll_fw_t* fw, uint32_t t_us, float acc_y, float acc_z);
void spinroll_fw_get_estimate(spinroll_fw_t* fw, spinroll_fw_estimate* est);

#ifdef __cplusplus
}
#endif

#endif /* SPINROLL_FW_H */
