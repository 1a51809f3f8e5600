// The baselines the filter is measured against (docs/formats.md section 3.4), estimators of
// their own on the same time line and modules as the filter (BasicRollEstimator), so that
// their numbers come from the same code:
// - GyroOnlyEstimator: the gyro integrated with its prior errors, no correction; the
//   magnetometer's first usable sample sets the roll once (the start the filter would have).
// - MagnetometerOnlyEstimator: the magnetometer's roll of each sample, held between
//   samples; the filter, reset to every sample and predicting between them with the gyro,
//   follows it across revolutions. Its calibration and disturbance handling are the
//   magnetometer module's.
#pragma once

#include "spinroll/core/estimate.hpp"
#include "spinroll/core/roll_filter.hpp"
#include "spinroll/core/samples.hpp"
#include "spinroll/estimation/estimator_counts.hpp"
#include "spinroll/estimation/settings.hpp"
#include "spinroll/estimation/time_line.hpp"
#include "spinroll/estimation/tuning.hpp"
#include "spinroll/sources/fusion.hpp"
#include "spinroll/sources/magnetometer/fusion.hpp"

namespace spinroll {

/// `kEverySample`: the magnetometer sets the roll at every sample (the magnetometer-only
/// baseline), or at its first usable one (the gyro-only baseline).
template <typename T, bool kEverySample>
class BasicBaselineEstimator {
 public:
  BasicBaselineEstimator(const EstimatorSettings& settings, const Tuning& tuning);

  /// As BasicRollEstimator::process.
  bool process(const SampleRow& row, RollEstimate& out);

  [[nodiscard]] const RollFilter<T>& filter() const noexcept { return line_.filter(); }
  void set_filter_observer(RollFilterObserver<T>* observer) noexcept {
    line_.filter().set_observer(observer);
  }
  [[nodiscard]] Tuning tuning() const;
  [[nodiscard]] const Tuning& initial_tuning() const noexcept { return tuning_; }
  [[nodiscard]] EstimatorCounts counts() const;
  /// Every estimate from now on is at best inconsistent (GyroTimeLine::force_inconsistent).
  void force_inconsistent() noexcept { line_.force_inconsistent(); }

 private:
  Tuning tuning_;
  GyroTimeLine<T> line_;
  bool magnetometer_{false};
  MagnetometerFusion<T> mag_;
  RollReference reference_;  // no source to share a zero with: the module's interface
};

template <typename T>
using GyroOnlyEstimator = BasicBaselineEstimator<T, false>;
template <typename T>
using MagnetometerOnlyEstimator = BasicBaselineEstimator<T, true>;

extern template class BasicBaselineEstimator<float, false>;
extern template class BasicBaselineEstimator<double, false>;
extern template class BasicBaselineEstimator<float, true>;
extern template class BasicBaselineEstimator<double, true>;

}  // namespace spinroll
