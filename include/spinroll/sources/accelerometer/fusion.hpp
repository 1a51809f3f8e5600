// The accelerometers' part of the estimator: the gravity roll of each sample
// (sources/accelerometer/model.hpp) with its zero from the roll reference, the centripetal rate
// fitted over every revolution, and their delay measured against the roll another
// absolute source holds (docs/accelerometer.md).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "spinroll/estimation/delay_tracker.hpp"
#include "spinroll/estimation/settings.hpp"
#include "spinroll/estimation/tuning.hpp"
#include "spinroll/sources/fusion.hpp"
#include "spinroll/sources/gyro/saturation.hpp"

namespace spinroll {

struct AccelerometerCounts {
  std::uint64_t acc_samples{0};
  std::uint64_t acc_accepted{0};
  std::uint64_t acc_rejected{0};
  std::uint64_t acc_rate_updates{0};       ///< centripetal rate measurements accepted
  std::uint64_t acc_saturated{0};          ///< samples out of the accelerometers' range (not used)
  std::uint64_t acc_delay_refinements{0};  ///< delays measured against the filter's roll
};

/// On the filter's scalar T; the revolution's fit of the centripetal rate, the residual
/// followed across the circle and the delay fit, sums over many samples, in double.
template <typename T>
class AccelerometerFusion {
 public:
  using Counts = AccelerometerCounts;

  AccelerometerFusion() = default;
  AccelerometerFusion(const EstimatorSettings& settings, const Tuning& tuning);

  /// After a gyro row's prediction over `dt_s` (> 0): the rate's derivative, for the
  /// tangential term.
  void gyro_step(const RollFilter<T>& filter, T dt_s);
  /// One sample on the estimator's time line.
  SourceUpdate<T> update(const AccSample& sample, const FusionView<T>& view,
                         RollReference& reference);

  [[nodiscard]] const Counts& counts() const noexcept { return counts_; }
  /// What was learnt while filtering, written over the tuning it started from.
  void report(Tuning& tuning) const;

 private:
  /// The revolution's fit of acc_y, and at its end the centripetal rate's update.
  void centripetal_rate(double acc_y, T rate, const FusionView<T>& view);

  T radius_m_{0};
  T sigma_m_s2_{T(0.05)};
  T gyro_sigma_rad_s_{0};
  T delay_s_{0};
  bool measure_delay_{false};
  bool delay_measured_{false};
  // The rate's derivative (smoothed), from the gyro's previous value.
  T rate_dot_gyro_{0}, rate_dot_{0};
  bool have_rate_dot_gyro_{false};
  std::array<GyroSaturationDetector<T>, 2> saturation_{};  // acc_y, acc_z
  DelayTracker delay_tracker_;
  double residual_{0};
  bool have_residual_{false};
  // The centripetal rate: sums over one revolution of psi.
  EventAngle<T> rev_start_psi_{};
  double sum_w2_{0}, sum_w_{0};                      // sums of the gyro values
  Eigen::Matrix3d normal_{Eigen::Matrix3d::Zero()};  // [1, cos psi, sin psi] normal equations
  Eigen::Vector3d rhs_{Eigen::Vector3d::Zero()};
  std::uint64_t rev_n_{0};
  bool rev_started_{false};
  Counts counts_{};
};

extern template class AccelerometerFusion<float>;
extern template class AccelerometerFusion<double>;

}  // namespace spinroll
