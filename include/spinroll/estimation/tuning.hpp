// The tuning the estimator runs with: every noise level, delay and calibration, with
// where it came from (configured, measured before the run, or a fallback). It is resolved
// once, before filtering, and does not change while the filter runs: what a source learns
// while filtering (a delay, a zero) is that source's own state, reported with the tuning
// (RollEstimator::tuning()).
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "spinroll/calibration/ellipse_fit.hpp"
#include "spinroll/core/roll_filter.hpp"
#include "spinroll/estimation/noise_survey.hpp"
#include "spinroll/estimation/settings.hpp"
#include "spinroll/sources/magnetometer/model.hpp"

namespace spinroll {

/// Where a tuning value came from.
enum class TuningSource : std::uint8_t { configured, measured, fallback };
[[nodiscard]] const char* to_string(TuningSource s) noexcept;

/// The noise values the estimator runs with, after configuration and survey.
struct Tuning {
  double gyro_sigma_rad_s{0};
  TuningSource gyro_sigma_source{TuningSource::fallback};
  double gyro_dt_s{0};
  double mag_sigma{0};  ///< per component, log units after calibration
  TuningSource mag_sigma_source{TuningSource::fallback};
  double mag_field_strength{1};
  /// The magnetometer's calibration (fitted, configured or identity) and its picture.
  MagCalibration2D<double> mag_calibration{};
  std::optional<CalibrationPicture> mag_picture;
  bool mag_usable{true};  ///< false: the adequacy verdict is "not usable"
  /// The gyro turns otherwise than the magnetometer's roll (NoiseLevels::gyro_per_magnetometer
  /// more than kGyroRatioTolerance from 1: a unit or axis mistake): no estimate is `ok`.
  bool gyro_disagrees{false};
  /// The magnetometer's calibration holds only while the body spins (it was fitted on the
  /// spinning segments): its samples correct the roll only then (estimation/segments.hpp).
  bool mag_while_spinning{false};
  double mag_variance_scale{1};  ///< above 1 for a degraded calibration or a roll noise
                                 ///< the samples' noise does not show
  /// The magnetometer roll noise measured against the gyro, rad (0: not measured).
  double mag_roll_noise_rad{0};
  /// The gyro's own delay, s: configured, or measured as a magnetometer that leads the
  /// gyro (no sensor reports a rate before it happened: the gyro lags). The state is of
  /// this much before each gyro row's stamp, and the estimate is brought to the stamp.
  double gyro_delay_s{0};
  TuningSource gyro_delay_source{TuningSource::fallback};
  double mag_delay_s{0};                    ///< the magnetometer's delay against the gyro
  std::optional<double> mag_delay_sigma_s;  ///< its standard error, when measured
  TuningSource mag_delay_source{TuningSource::fallback};
  /// Refined while filtering against the optical roll (no anti-alias filter on the light
  /// sensors): the magnetometer's delay then refers to the true time line.
  bool mag_delay_refined{false};
  std::array<double, 2> light_sigma{0.0, 0.0};  ///< per-sample noise of light_1, light_2
  TuningSource light_sigma_source{TuningSource::fallback};
  /// The accelerometers' delay, s: configured, or measured against the roll another
  /// absolute source holds while filtering.
  double acc_delay_s{0};
  TuningSource acc_delay_source{TuningSource::fallback};
  /// The gyro's delay was measured against the light sensors' roll while filtering.
  bool gyro_delay_refined{false};
  double acc_sigma_m_s2{0.05};  ///< per-axis noise of the accelerometers
  TuningSource acc_sigma_source{TuningSource::fallback};
  RollFilterSettings<double> filter{};
};

/// How far the gyro's turning may differ from the magnetometer's (a fraction of it): beyond
/// any real gyro's scale-factor error.
inline constexpr double kGyroRatioTolerance = 0.3;

/// Resolves the tuning from the settings (first) and the measured noise levels.
[[nodiscard]] Tuning resolve_tuning(const EstimatorSettings& settings, const NoiseLevels& measured);

}  // namespace spinroll
