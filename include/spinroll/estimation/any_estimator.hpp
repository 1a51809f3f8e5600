// The estimator the settings ask for: the filter (BasicRollEstimator) or a baseline
// (estimation/baselines.hpp) by `mode`, in double or float by `scalar`. The drivers that
// run a whole log (estimate_log, StreamEstimator) hold one.
#pragma once

#include <variant>

#include "spinroll/core/estimate.hpp"
#include "spinroll/core/samples.hpp"
#include "spinroll/estimation/baselines.hpp"
#include "spinroll/estimation/estimate_log.hpp"
#include "spinroll/estimation/roll_estimator.hpp"

namespace spinroll {

class AnyEstimator {
 public:
  AnyEstimator(const EstimatorSettings& settings, const Tuning& tuning);

  /// As BasicRollEstimator::process.
  bool process(const SampleRow& row, RollEstimate& out) {
    return std::visit([&](auto& e) { return e.process(row, out); }, estimator_);
  }
  /// Tells `observer` (not owned) of every change of the double filter's state; false,
  /// and nothing told, when the estimator computes in float.
  bool set_filter_observer(RollFilterObserver<double>* observer) noexcept;

  [[nodiscard]] Tuning tuning() const;
  /// The counts and the final state in `summary`.
  void summarise(EstimateSummary& summary) const;
  /// Every estimate from now on is at best inconsistent (GyroTimeLine::force_inconsistent).
  void force_inconsistent() noexcept {
    std::visit([](auto& e) { e.force_inconsistent(); }, estimator_);
  }

 private:
  std::variant<RollEstimator, BasicRollEstimator<float>, GyroOnlyEstimator<double>,
               GyroOnlyEstimator<float>, MagnetometerOnlyEstimator<double>,
               MagnetometerOnlyEstimator<float>>
      estimator_;
};

}  // namespace spinroll
