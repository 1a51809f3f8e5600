// The roll estimator: the filter core driven row by row by a sensor log, with the
// correction sources attached. It is the streaming engine behind `spinroll estimate`.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "spinroll/calibration/ellipse_fit.hpp"
#include "spinroll/core/circular_mean.hpp"
#include "spinroll/core/diagnostics.hpp"
#include "spinroll/core/roll_filter.hpp"
#include "spinroll/estimation/delay_regression.hpp"
#include "spinroll/estimation/delay_tracker.hpp"
#include "spinroll/estimation/noise_survey.hpp"
#include "spinroll/estimation/realtime_core.hpp"
#include "spinroll/estimation/settings.hpp"
#include "spinroll/io/estimate_file.hpp"
#include "spinroll/io/sensor_log.hpp"
#include "spinroll/sources/gyro_saturation.hpp"
#include "spinroll/sources/magnetometer.hpp"
#include "spinroll/sources/optical.hpp"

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
  bool mag_usable{true};         ///< false: the adequacy verdict is "not usable"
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

/// Resolves the tuning from the settings (first) and the measured noise levels.
[[nodiscard]] Tuning resolve_tuning(const EstimatorSettings& settings, const NoiseLevels& measured);

struct EstimatorCounts {
  std::uint64_t rows{0};
  std::uint64_t gyro_rows{0};
  std::uint64_t mag_samples{0};
  std::uint64_t mag_accepted{0};
  std::uint64_t mag_rejected{0};
  std::uint64_t mag_weak{0};
  std::uint64_t mag_disturbed{0};       ///< samples flagged by the field-strength check
  std::uint64_t mag_recalibrations{0};  ///< lasting field changes calibrated afresh
  std::uint64_t mag_refinements{0};     ///< windowed refits of the calibration taken
  std::uint64_t reacquisitions{0};
  std::uint64_t optical_events{0};    ///< events located (valid or not)
  std::uint64_t optical_rejected{0};  ///< events invalid or gated out
  std::uint64_t optical_accepted{0};  ///< updates from events and the resolver
  std::uint64_t resolver_updates{0};
  std::uint64_t acc_samples{0};
  std::uint64_t acc_accepted{0};
  std::uint64_t acc_rejected{0};
  std::uint64_t acc_rate_updates{0};  ///< centripetal rate measurements accepted
  std::uint64_t acc_saturated{0};     ///< samples out of the accelerometers' range (not used)
  std::uint64_t gyro_saturated{0};    ///< gyro rows out of range (not used)
  std::uint64_t saturations{0};       ///< episodes of saturation
  /// Delays measured while filtering: the magnetometer's and the gyro's against the
  /// optical roll, the accelerometers' against the filter's.
  std::uint64_t mag_delay_refinements{0};
  std::uint64_t gyro_delay_refinements{0};
  std::uint64_t acc_delay_refinements{0};
};

using io::EstimateRow;

class RollEstimator {
 public:
  RollEstimator(const EstimatorSettings& settings, const Tuning& tuning);

  /// Feeds one log row in time order. Returns true and fills `out` when the row holds
  /// a gyro sample (one estimate row per gyro row, docs/formats.md section 3).
  bool process(const io::LogRow& row, EstimateRow& out);

  [[nodiscard]] const RollFilter<double>& filter() const noexcept { return filter_; }
  /// Tells `observer` (not owned, may be nullptr) of every change of the filter's state.
  void set_filter_observer(RollFilterObserver<double>* observer) noexcept {
    filter_.set_observer(observer);
  }
  [[nodiscard]] const Tuning& tuning() const noexcept { return tuning_; }
  [[nodiscard]] const EstimatorCounts& counts() const noexcept { return counts_; }

 private:
  /// The raw rate the filter integrates: the gyro's sample, or while the gyro is
  /// saturated a held rate that the other sources correct (through the bias state).
  double gyro_input(double t_s, double gyro_rad_s, double dt_s, bool& saturated);
  /// A roll measurement of the current row by a sensor with the delay `delay_s`: it
  /// measured the roll at offset_s(delay_s) from the state's instant.
  UpdateDiagnostics<double> delayed_roll_update(double measured_rad, double variance_rad2,
                                                double delay_s);
  /// The instant a sample of the current row with the delay `delay_s` measured, relative
  /// to the state's instant (the last gyro row's, less the gyro's own delay).
  [[nodiscard]] double offset_s(double delay_s) const noexcept { return ahead_s_ - delay_s; }
  /// Measures the gyro's delay against an optical roll `measured_rad` (gated or not: the
  /// fit is of the raw gyro angle, not of the filter) of the instant `raw_offset_s` from
  /// the last gyro row's stamp.
  void track_gyro_delay(double t_s, double measured_rad, double variance_rad2, double raw_offset_s);
  /// The filter's roll at `offset_s` from the state's instant, wrapped.
  [[nodiscard]] double roll_at(double offset_s) const noexcept;
  void handle_magnetometer(const io::LogRow& row, EstimateRow& out);
  /// During a disturbance: collects the new field, and calibrates afresh when it lasts.
  void follow_disturbance(const io::LogRow& row);
  /// Keeps refining an automatic calibration on undisturbed samples.
  void refine_calibration(const io::LogRow& row);
  /// Measures the magnetometer's delay against the optical roll while both are used.
  void refine_delay(double t_s, double residual_rad, double rate_rad_s);
  void handle_optical(const io::LogRow& row, double dt_s, EstimateRow& out);
  void handle_accelerometer(const io::LogRow& row, EstimateRow& out);
  /// Measures the accelerometers' zero against another absolute source's sample.
  void align_accelerometers(double t_s, double measured_roll_rad);
  void apply_event(int sensor, const OpticalEvent& event, EstimateRow& out);

  EstimatorSettings settings_;
  Tuning tuning_;
  RollFilter<double> filter_;
  MagnetometerSource<double> mag_;
  EstimatorCounts counts_{};
  bool started_{false};
  // The state's time line: the time stamp of the last gyro row, the gyro's own delay (the
  // state is of that much before it), and how far the current row's stamp lies after the
  // state's instant. Corrections between gyro rows are referred to the state's instant by
  // the rate; the state moves on gyro rows only.
  double last_t_{0};
  double gyro_delay_s_{0};
  double ahead_s_{0};
  bool interval_mean_{false};
  // The estimate row being assembled: the corrections of the rows since the last gyro row.
  EstimateRow row_{};
  double last_light_t_{0};
  bool have_light_t_{false};
  // The gyro's delay against the light sensors' roll, the accelerometers' against the
  // filter's when another absolute source holds it (unless configured).
  DelayRegression optical_drift_;
  double raw_angle_{0};  // the raw gyro integrated (no error removed), as the filter does
  double drift_residual_{0}, drift_trend_{0}, drift_start_t_{0}, drift_last_t_{0}, drift_next_t_{0};
  double drift_best_sigma_s_{1e300};  // the most precise fit's standard error so far
  bool drift_started_{false};
  DelayTracker acc_delay_tracker_;
  bool measure_gyro_delay_{false}, measure_acc_delay_{false};
  double acc_residual_{0};
  bool have_acc_residual_{false};
  std::optional<RollMeasurement<double>> pending_mag_;  // a sample seen before the first gyro
  bool absolute_set_{false};
  // A lasting disturbance: its start, the new field's samples, and after a fresh
  // calibration the alignment of the new zero (mean disagreement over some samples).
  bool disturbed_{false};
  double disturbed_since_{0};
  EllipseFitter recalibration_;
  double mag_zero_rad_{0};
  EllipseFitter refinement_;
  double refine_last_t_{0}, refine_next_t_{0};
  bool refine_started_{false};
  std::uint64_t refine_count_{0};
  int aligning_{0};
  CircularMean align_;  // of the filter's roll minus the magnetometer's, after a recalibration
  // Re-acquisition: a run of consecutive gate rejections of undisturbed samples.
  Reacquisition<double, double> reacquisition_;
  // gyro saturation: the errors before it (restored after), the held raw rate
  SaturationHold<double, double> saturation_;
  // magnetometer delay against the optical roll: exponentially weighted sums of the
  // magnetometer's residual r on the rate w (centred at w0)
  double last_optical_t_{-1e300};
  double delay_w0_{0}, delay_s0_{0}, delay_sw_{0}, delay_sww_{0}, delay_sr_{0}, delay_swr_{0},
      delay_srr_{0};
  double delay_last_t_{0}, delay_next_t_{0};
  bool delay_started_{false};
  // the magnetometer innovations' block means against white noise's
  InnovationCorrelation<double> mag_correlation_;
  // magnetometer-only baseline
  UnwrappedAngle<double> mag_roll_{};
  // optical
  double psi_{0};  // the roll propagated by the gyro alone, without corrections
  std::array<OpticalEventDetector, 2> detectors_{};
  OpticalResolver resolver_{0.0, 1.5707963267948966};
  // The source angle that events and resolver refer to: configured, or fixed by the
  // first optical measurement (the roll is then relative to it).
  std::optional<double> optical_source_rad_;
  std::array<double, 2> phi_rad_{0.0, 1.5707963267948966};
  std::optional<double> source_rad_;
  // accelerometer: the rate's derivative (smoothed) and the zero relative to the roll
  double rate_dot_gyro_{0}, rate_dot_{0};  // the previous gyro value, the rate derivative
  bool have_rate_dot_gyro_{false};
  std::optional<double> acc_zero_rad_;
  bool accelerometers_{false};  // used: enabled, filter mode, a configured radius
  std::array<GyroSaturationDetector<double>, 2> acc_saturation_{};  // acc_y, acc_z
  double acc_zero_sin_{0}, acc_zero_cos_{0}, acc_zero_last_t_{0};
  double acc_minus_filter_{0}, acc_minus_t_{-1e300};  // the latest gravity roll minus the filter's
  std::uint64_t acc_zero_n_{0};
  bool absolute_set_by_source_{false};  // a magnetometer or optical correction was applied
  // the centripetal rate: sums over one revolution of psi
  double acc_rev_start_psi_{0}, acc_sum_w2_{0}, acc_sum_w_{0};  // sums of the gyro values
  Eigen::Matrix3d acc_normal_{Eigen::Matrix3d::Zero()};  // [1, cos psi, sin psi] normal equations
  Eigen::Vector3d acc_rhs_{Eigen::Vector3d::Zero()};
  std::uint64_t acc_rev_n_{0};
  bool acc_rev_started_{false};
};

}  // namespace spinroll
