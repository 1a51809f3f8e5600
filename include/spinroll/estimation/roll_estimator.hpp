// The roll estimator: the filter core driven row by row by a sensor log, with the
// correction sources attached. It is the streaming engine behind `spinroll estimate`.
//
// It keeps the state's time line and assembles the estimate rows; everything a source
// does and learns is in that source's module (sources/<source>/fusion.hpp), and what the
// sources decide together (the zero of roll) in one RollReference. A new correction source
// is a module and its call in process().
//
// Templated on the filter's scalar T: RollEstimator is the double one of the desktop tools;
// BasicRollEstimator<float> runs the same modules with the filter, its measurements and
// every per-sample step in float (time stamps stay double seconds; the fits and means over
// many samples stay double), to see what float does to a log before it goes into firmware
// (docs/architecture.md, "Scalar type").
#pragma once

#include <cstdint>

#include "spinroll/core/diagnostics.hpp"
#include "spinroll/core/estimate.hpp"
#include "spinroll/core/roll_filter.hpp"
#include "spinroll/core/samples.hpp"
#include "spinroll/estimation/settings.hpp"
#include "spinroll/estimation/tuning.hpp"
#include "spinroll/sources/accelerometer/fusion.hpp"
#include "spinroll/sources/fusion.hpp"
#include "spinroll/sources/gyro/fusion.hpp"
#include "spinroll/sources/magnetometer/fusion.hpp"
#include "spinroll/sources/optical/fusion.hpp"

namespace spinroll {

/// What the estimator did: its rows, and each source module's counts (the module's
/// Counts hold their meaning).
struct EstimatorCounts : MagnetometerCounts, OpticalCounts, AccelerometerCounts, GyroCounts {
  std::uint64_t rows{0};
  std::uint64_t gyro_rows{0};
};

template <typename T>
class BasicRollEstimator {
 public:
  BasicRollEstimator(const EstimatorSettings& settings, const Tuning& tuning);

  /// Feeds one row of samples in time order. Returns true and fills `out` when the row
  /// holds a gyro sample (one estimate per gyro sample, docs/formats.md section 3).
  bool process(const SampleRow& row, RollEstimate& out);

  [[nodiscard]] const RollFilter<T>& filter() const noexcept { return filter_; }
  /// Tells `observer` (not owned, may be nullptr) of every change of the filter's state.
  void set_filter_observer(RollFilterObserver<T>* observer) noexcept {
    filter_.set_observer(observer);
  }
  /// The tuning it started from, with what the sources measured while filtering (a
  /// delay against the optical roll: the `*_refined` flags and `measured` sources).
  [[nodiscard]] Tuning tuning() const;
  /// The tuning it started from.
  [[nodiscard]] const Tuning& initial_tuning() const noexcept { return tuning_; }
  [[nodiscard]] EstimatorCounts counts() const;

 private:
  EstimatorSettings settings_;
  Tuning tuning_;
  RollFilter<T> filter_;
  T gate_sigma_{0};
  // The sources attached (by the settings and the mode: the baselines use the gyro and
  // the magnetometer only) and their modules.
  bool magnetometer_{false}, optical_{false}, accelerometers_{false};
  GyroFusion<T> gyro_;
  MagnetometerFusion<T> mag_;
  OpticalFusion<T> light_;
  AccelerometerFusion<T> acc_;
  RollReference reference_;
  std::uint64_t rows_{0}, gyro_rows_{0};
  bool started_{false};
  // The state's time line: the time stamp of the last gyro row, and how far the current
  // row's stamp lies after the state's instant (which is the gyro's delay before it).
  // Corrections between gyro rows are referred to the state's instant by the rate; the
  // state moves on gyro rows only.
  double last_t_{0};
  T ahead_s_{0};
  // The estimate row being assembled: the corrections of the rows since the last gyro row.
  RollEstimate row_{};
};

extern template class BasicRollEstimator<float>;
extern template class BasicRollEstimator<double>;

/// The estimator of the desktop tools.
using RollEstimator = BasicRollEstimator<double>;

}  // namespace spinroll
