// Settings of the roll estimator: the contract's geometry keys (docs/formats.md section 4)
// and spinroll's own keys. Every noise level is optional: when it is not given, the
// estimator measures it from the log (see noise_survey.hpp).
#pragma once

#include <array>
#include <optional>
#include <string>

#include "spinroll/io/sensor_log.hpp"
#include "spinroll/timing/restamp.hpp"

namespace spinroll {

/// The largest delay of a sensor against the gyro, s, configured or measured.
inline constexpr double kMaxDelayS = 0.1;

/// The scalar the estimator computes in (docs/architecture.md, "Scalar type"): double, or
/// float as a board would, to see what single precision does to a log.
enum class EstimatorScalar : std::uint8_t { double_precision, single_precision };

enum class EstimatorMode {
  filter,             ///< the Kalman filter with every enabled correction source
  gyro_only,          ///< raw gyro integration (baseline); an absolute source only sets the start
  magnetometer_only,  ///< the magnetometer roll alone, held between samples (baseline)
};

struct GyroSettings {
  /// What a gyro sample is: the rate at its time stamp ("rate"), or the mean rate over the
  /// interval since the previous sample ("interval_mean": a delta-angle output divided by
  /// the interval, the usual MEMS case; integrated exactly, it does not lag).
  enum class Output { rate, interval_mean };
  Output output = Output::rate;
  /// The gyro's own delay, s: the group delay of its digital low-pass and its latency. A
  /// sample then reports the rate `delay_s` before its time stamp. Measured against the
  /// magnetometer when absent (a magnetometer that leads the gyro means the gyro lags).
  std::optional<double> delay_s;
  /// Per-sample white-noise 1-sigma, rad/s. Measured from the log when absent.
  std::optional<double> noise_sigma_rad_s;
  /// Or the same noise as an angle random walk N, rad/s/sqrt(Hz) (a datasheet's noise
  /// density): the per-sample 1-sigma is N / sqrt(dt) at the gyro interval dt.
  std::optional<double> arw_rad_s_sqrt_hz;
  /// Scale-factor random walk, 1/sqrt(s) (continuous-time 1-sigma density).
  double scale_rw = 1e-6;
  /// Zero-bias random walk (rate random walk), rad/s/sqrt(s).
  double bias_rw_rad_s = 1e-5;
  /// Prior estimates and their 1-sigma uncertainties.
  double initial_bias_rad_s = 0.0;
  double initial_scale_error = 0.0;
  double initial_bias_sigma_rad_s = 0.35;  // 20 deg/s: consumer MEMS parts
  double initial_scale_sigma = 0.2;        // 20 %
  /// The gyro's measurement range, rad/s: a sample within 0.1 % of it is saturated.
  std::optional<double> range_rad_s;
  /// Saturation is also recognised from the log: flat tops at the largest magnitude.
  bool detect_saturation = true;
  /// While the gyro is saturated the rate follows a random walk of this density,
  /// rad/s/sqrt(s), corrected by the other sources. Sized from the rate's changes before
  /// the saturation when absent.
  std::optional<double> saturated_rate_rw;
};

struct MagnetometerSettings {
  bool enabled = true;
  /// "auto": fit a 2-D calibration (ellipse to unit circle) to the first rows of the log;
  /// "fixed": use `offset` and `soft_iron` as given (from `spinroll calibrate`, say);
  /// "none": the samples are calibrated already. Fixed when `offset` or `soft_iron` is set.
  enum class Calibration { automatic, fixed, none };
  Calibration calibration = Calibration::automatic;
  /// The transverse field expected at the site, log units (for the adequacy test).
  std::optional<double> expected_strength;
  /// A sample whose field strength departs this much (relative) from the usual one is
  /// taken as disturbed and not used (or 6 noise sigmas, when that is more).
  double disturbance_fraction = 0.1;
  /// A disturbance that lasts this long (s) is taken as a lasting change of the field: the
  /// magnetometer is calibrated afresh on the new field and its zero aligned with the
  /// filter's roll, so the roll stays continuous. 0 disables it.
  double recalibrate_after_s = 10.0;
  /// "auto" calibration keeps refining: every `refine_every_s` the calibration is fitted
  /// again on the undisturbed samples of the last `refine_window_s` (exponential window)
  /// and taken when that fit's picture is adequate. 0 disables the refinement.
  double refine_every_s = 10.0;
  double refine_window_s = 30.0;
  /// The magnetometer's delay against the gyro, s (latency plus the phase lag of its
  /// anti-alias filter). Measured on the first rows when absent (and taken when it is
  /// significant); a sample then measures the roll `delay_s` before its time stamp.
  std::optional<double> delay_s;
  /// Per-component white-noise 1-sigma in the log's unit. Measured when absent.
  std::optional<double> noise_sigma;
  /// Hard-iron offset [y, z] and soft-iron map (row-major 2x2) applied as
  /// m_cal = soft_iron * (m_raw - offset). Identity for a calibrated magnetometer.
  std::array<double, 2> offset{0.0, 0.0};
  std::array<double, 4> soft_iron{1.0, 0.0, 0.0, 1.0};
  /// Samples whose transverse field is below this fraction of the mean are not used.
  double min_field_fraction = 0.25;
};

struct OpticalSourceSettings {
  bool enabled = true;
  /// "auto": the resolver while two sinusoidal sensors pass its adequacy test, the
  /// once-per-revolution events otherwise; "events" or "resolver" to force one.
  enum class Mode { automatic, events, resolver };
  Mode mode = Mode::automatic;
  /// Per-sample white noise of the light signals, log units. Measured when absent.
  std::optional<double> noise_sigma;
  /// Largest distance of an event from the gyro's prediction, rad.
  double max_offset_rad = 0.6;
  /// Which light columns to use: light_1, light_2.
  std::array<bool, 2> use_sensor{true, true};
  /// The light sensors' delay against the gyro, s (latency of their sampling chain).
  double delay_s = 0.0;
};

struct AccelerometerSourceSettings {
  bool enabled = true;
  /// Per-axis white noise, m/s^2. Measured when absent.
  std::optional<double> noise_sigma_m_s2;
  /// The accelerometers' delay, s (latency plus anti-alias lag). Measured while filtering
  /// when absent, against the roll another absolute source holds.
  std::optional<double> delay_s;
  /// Measurement range, m/s^2: a sample within 0.1 % of it on either axis is saturated and
  /// not used. Flat tops (the same value at the largest magnitude, far above the noise,
  /// several samples in a row) are recognised without it.
  std::optional<double> range_m_s2;
};

struct GateSettings {
  /// Chi-square gate in standard deviations (0 disables the gate).
  double sigma = 5.0;
  /// After this long (s) of consecutive gate rejections of an absolute roll source, with
  /// an undisturbed field and a steady disagreement, the filter re-acquires the roll from
  /// it (a filter that lost lock would otherwise stay lost).
  double reacquire_after_s = 1.0;
};

struct WarmupSettings {
  /// The estimator measures noise levels on the first rows of the log before it
  /// filters them: until it has this many gyro and magnetometer samples ...
  int gyro_samples = 8192;
  int mag_samples = 2048;
  /// ... or this many rows at most (bounded memory).
  int max_rows = 100000;
};

/// Geometry of docs/formats.md section 4.
struct Geometry {
  double accelerometer_radius_m = 0.0;
  std::array<double, 2> light_sensor_angles_deg{0.0, 90.0};
  std::optional<double> light_source_angle_deg;
  int encoder_counts_per_rev = 24;
};

struct EstimatorSettings {
  EstimatorMode mode = EstimatorMode::filter;
  EstimatorScalar scalar = EstimatorScalar::double_precision;
  GyroSettings gyro;
  MagnetometerSettings magnetometer;
  OpticalSourceSettings optical;
  AccelerometerSourceSettings accelerometer;
  GateSettings gate;
  WarmupSettings warmup;
  Geometry geometry;
  io::LogLimits limits;  ///< plausibility limits of the log's values
  /// Sample instants rebuilt from host arrival stamps (docs/timing.md): by default of the
  /// streams whose stamps come in bursts.
  timing::RestampSettings timing;

  /// A message naming the first invalid key, nothing when all values are valid.
  [[nodiscard]] std::optional<std::string> validate() const;
};

}  // namespace spinroll
