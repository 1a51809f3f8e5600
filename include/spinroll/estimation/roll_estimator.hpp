// The roll estimator: the filter core driven sample row by sample row (core/samples.hpp),
// with the correction sources attached; what `spinroll estimate` runs in the filter mode
// (through AnyEstimator, which holds it or a baseline in the configured scalar).
//
// The time line and the estimate rows are GyroTimeLine's; everything a source does and
// learns is in that source's module (sources/<source>/fusion.hpp), and what the sources
// decide together (the zero of roll) in one RollReference. A new correction source is a
// module and its call in process(). The baselines are estimators of their own
// (estimation/baselines.hpp), and AnyEstimator (estimation/any_estimator.hpp) is the one
// the settings ask for.
//
// Templated on the filter's scalar T: RollEstimator is the double one of the desktop tools;
// BasicRollEstimator<float> runs the same modules with the filter, its measurements and
// every per-sample step in float (time stamps stay double seconds; the fits and means over
// many samples stay double), to see what float does to a log before it goes into firmware
// (docs/architecture.md, "Scalar type").
#pragma once

#include "spinroll/core/estimate.hpp"
#include "spinroll/core/roll_filter.hpp"
#include "spinroll/core/samples.hpp"
#include "spinroll/estimation/estimator_counts.hpp"
#include "spinroll/estimation/segments.hpp"
#include "spinroll/estimation/settings.hpp"
#include "spinroll/estimation/time_line.hpp"
#include "spinroll/estimation/tuning.hpp"
#include "spinroll/sources/accelerometer/fusion.hpp"
#include "spinroll/sources/fusion.hpp"
#include "spinroll/sources/magnetometer/fusion.hpp"
#include "spinroll/sources/optical/fusion.hpp"

namespace spinroll {

template <typename T>
class BasicRollEstimator {
 public:
  BasicRollEstimator(const EstimatorSettings& settings, const Tuning& tuning);

  /// Feeds one row of samples in time order. Returns true and fills `out` when the row
  /// holds a gyro sample (one estimate per gyro sample, docs/formats.md section 3).
  bool process(const SampleRow& row, RollEstimate& out);

  [[nodiscard]] const RollFilter<T>& filter() const noexcept { return line_.filter(); }
  /// Tells `observer` (not owned, may be nullptr) of every change of the filter's state.
  void set_filter_observer(RollFilterObserver<T>* observer) noexcept {
    line_.filter().set_observer(observer);
  }
  /// The tuning it started from, with what the sources measured while filtering (a
  /// delay against the optical roll: the `*_refined` flags and `measured` sources).
  [[nodiscard]] Tuning tuning() const;
  /// The tuning it started from.
  [[nodiscard]] const Tuning& initial_tuning() const noexcept { return tuning_; }
  [[nodiscard]] EstimatorCounts counts() const;
  /// Every estimate from now on is at best inconsistent (GyroTimeLine::force_inconsistent).
  void force_inconsistent() noexcept { line_.force_inconsistent(); }

 private:
  Tuning tuning_;
  GyroTimeLine<T> line_;
  // The sources attached (by the settings) and their modules.
  bool magnetometer_{false}, optical_{false}, accelerometers_{false};
  MagnetometerFusion<T> mag_;
  OpticalFusion<T> light_;
  AccelerometerFusion<T> acc_;
  RollReference reference_;
  // What the body does (Tuning::mag_while_spinning): the magnetometer corrects the roll
  // only after a spinning block.
  RateBlocks blocks_;
  std::uint64_t mag_outside_spin_{0};
};

extern template class BasicRollEstimator<float>;
extern template class BasicRollEstimator<double>;

/// The estimator of the desktop tools.
using RollEstimator = BasicRollEstimator<double>;

}  // namespace spinroll
