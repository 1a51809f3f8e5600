#include "spinroll/estimation/any_estimator.hpp"

#include <type_traits>

namespace spinroll {
namespace {

// The estimator of `mode` in the scalar T.
template <typename T, typename Variant>
Variant make(const EstimatorSettings& settings, const Tuning& tuning) {
  switch (settings.mode) {
    case EstimatorMode::gyro_only:
      return Variant(std::in_place_type<GyroOnlyEstimator<T>>, settings, tuning);
    case EstimatorMode::magnetometer_only:
      return Variant(std::in_place_type<MagnetometerOnlyEstimator<T>>, settings, tuning);
    case EstimatorMode::filter:
      break;
  }
  return Variant(std::in_place_type<BasicRollEstimator<T>>, settings, tuning);
}

}  // namespace

AnyEstimator::AnyEstimator(const EstimatorSettings& settings, const Tuning& tuning)
    : estimator_(settings.scalar == EstimatorScalar::single_precision
                     ? make<float, decltype(estimator_)>(settings, tuning)
                     : make<double, decltype(estimator_)>(settings, tuning)) {}

bool AnyEstimator::set_filter_observer(RollFilterObserver<double>* observer) noexcept {
  return std::visit(
      [observer](auto& e) {
        using Filter = std::remove_cvref_t<decltype(e.filter())>;
        if constexpr (std::is_same_v<Filter, RollFilter<double>>) {
          e.set_filter_observer(observer);
          return true;
        } else {
          return false;
        }
      },
      estimator_);
}

Tuning AnyEstimator::tuning() const {
  return std::visit([](const auto& e) { return e.tuning(); }, estimator_);
}

void AnyEstimator::summarise(EstimateSummary& summary) const {
  std::visit(
      [&summary](const auto& e) {
        summary.counts = e.counts();
        const auto& filter = e.filter();
        summary.final_errors = {static_cast<double>(filter.errors().scale_error),
                                static_cast<double>(filter.errors().bias_rad_s)};
        summary.final_roll_sigma_rad = static_cast<double>(filter.roll_sigma());
        summary.final_covariance = filter.covariance().template cast<double>();
      },
      estimator_);
}

}  // namespace spinroll
