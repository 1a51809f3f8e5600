// The magnetometer's part of the estimator: its samples as roll corrections
// (sources/magnetometer/model.hpp), with what keeps them right over a long run: the correlation
// of its innovations, re-acquisition after a lost lock, a fresh calibration after a lasting
// change of the field, the calibration refined on the way, and its delay and zero followed
// against the optical roll while the light sensors hold the filter (docs/magnetometer.md).
#pragma once

#include <cstdint>
#include <optional>

#include "spinroll/calibration/ellipse_fit.hpp"
#include "spinroll/core/angle.hpp"
#include "spinroll/core/circular_mean.hpp"
#include "spinroll/estimation/delay_tracker.hpp"
#include "spinroll/estimation/realtime_core.hpp"
#include "spinroll/estimation/settings.hpp"
#include "spinroll/estimation/tuning.hpp"
#include "spinroll/sources/fusion.hpp"
#include "spinroll/sources/magnetometer/model.hpp"

namespace spinroll {

/// What the samples do to the filter: correct it (the estimator), set its roll once
/// (the gyro-only baseline) or set it to every sample (the magnetometer-only baseline).
enum class MagnetometerRole : std::uint8_t { correct, first_fix, every_sample };

struct MagnetometerCounts {
  std::uint64_t mag_samples{0};
  std::uint64_t mag_accepted{0};
  std::uint64_t mag_rejected{0};
  std::uint64_t mag_weak{0};
  std::uint64_t mag_disturbed{0};  ///< samples flagged by the field-strength check
  std::uint64_t mag_stuck{0};      ///< samples that repeat the ones before exactly (not used)
  std::uint64_t mag_outside_spin{
      0};  ///< samples while the body did not spin, with a calibration
           ///< that holds only in spins (not used; estimation/segments.hpp)
  std::uint64_t mag_recalibrations{0};  ///< lasting field changes calibrated afresh
  std::uint64_t mag_refinements{0};     ///< windowed refits of the calibration taken
  std::uint64_t reacquisitions{0};
  std::uint64_t mag_delay_refinements{0};  ///< delays measured against the optical roll
};

/// On the filter's scalar T; the fits (calibration, delay) and the zero's circular mean,
/// over many samples, in double.
template <typename T>
class MagnetometerFusion {
 public:
  using Role = MagnetometerRole;
  using Counts = MagnetometerCounts;

  MagnetometerFusion() = default;
  MagnetometerFusion(const EstimatorSettings& settings, const Tuning& tuning, Role role);

  /// A sample before the first gyro row: only an absolute roll for the start is kept.
  void before_start(const MagSample& sample);
  /// The first gyro row: the roll kept, if any, starts the filter's.
  void start(RollFilter<T>& filter);
  /// One sample on the estimator's time line.
  SourceUpdate<T> update(const MagSample& sample, const FusionView<T>& view,
                         RollReference& reference);

  /// The magnetometer-only baseline's roll and its standard deviation.
  [[nodiscard]] const UnwrappedAngle<T>& baseline_roll() const noexcept { return roll_; }
  [[nodiscard]] T baseline_sigma_rad() const noexcept {
    return noise_sigma_ / mag_.field_strength();
  }
  [[nodiscard]] const Counts& counts() const noexcept { return counts_; }
  /// What was learnt while filtering, written over the tuning it started from.
  void report(Tuning& tuning) const;

 private:
  /// During a disturbance: collects the new field, and calibrates afresh when it lasts.
  void follow_disturbance(const MagSample& sample);
  /// Keeps refining an automatic calibration on undisturbed samples.
  void refine_calibration(const MagSample& sample);
  /// Measures the delay against the optical roll while both are used.
  void refine_delay(double t_s, T residual_rad, T rate_rad_s);

  MagnetometerSettings settings_{};
  T reacquire_after_s_{0};
  Role role_{Role::correct};
  bool usable_{true};  // the calibration picture's verdict
  T noise_sigma_{0};
  MagnetometerSource<T> mag_;
  std::optional<RollMeasurement<T>> pending_;  // a sample seen before the first gyro
  bool absolute_set_{false};
  // The delay, as tuned or as measured against the optical roll.
  T delay_s_{0};
  std::optional<double> delay_sigma_s_;
  bool delay_refined_{false};
  // A lasting disturbance: its start, the new field's samples, and after a fresh
  // calibration the alignment of the new zero (mean disagreement over some samples).
  bool disturbed_{false};
  double disturbed_since_{0};
  EllipseFitter recalibration_;
  T zero_rad_{0};
  EllipseFitter refinement_;
  double refine_last_t_{0}, refine_next_t_{0};
  bool refine_started_{false};
  std::uint64_t refine_count_{0};
  int aligning_{0};
  CircularMean align_;  // of the filter's roll minus the magnetometer's, after a recalibration
  // Re-acquisition: a run of consecutive gate rejections of undisturbed samples.
  Reacquisition<T, double> reacquisition_;
  // The delay against the optical roll: the residual's regression on the rate.
  DelayTracker delay_tracker_;
  // The innovations' block means against white noise's.
  InnovationCorrelation<T> correlation_;
  // A stuck magnetometer: the same sample again and again while the body turns is no
  // measurement (a quantised one at rest repeats its samples rightly).
  static constexpr int kStuckRun = 4;
  static constexpr double kStuckTurnRad = 0.1;
  double last_y_{0}, last_z_{0}, repeat_since_t_{0};
  int repeats_{0};
  // The magnetometer-only baseline's roll.
  UnwrappedAngle<T> roll_{};
  Counts counts_{};
};

extern template class MagnetometerFusion<float>;
extern template class MagnetometerFusion<double>;

}  // namespace spinroll
