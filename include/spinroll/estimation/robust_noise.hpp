// Noise levels measured from the data itself. For a signal that is smooth in time
// plus white noise, the third divided difference over four consecutive samples
// annihilates every quadratic, so what remains is noise: for weights w_i,
// (sum w_i y_i)^2 / sum w_i^2 is a sigma^2 * chi-square(1) sample, whatever the
// (irregular) sample times. The median of these samples divided by the median of
// chi-square(1) estimates sigma^2 and ignores the few windows that straddle a jump.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <vector>

namespace spinroll {

class RobustNoise {
 public:
  /// Median of the chi-square distribution with one degree of freedom.
  static constexpr double kChi2Median1 = 0.45493642311957;

  /// Adds the sample y at time t (strictly increasing times).
  void add(double t_s, double y);
  /// Forgets the sample history (after a gap or a discontinuity), keeps the statistics.
  void restart() noexcept { count_ = 0; }

  [[nodiscard]] std::size_t samples() const noexcept { return residuals_.size(); }
  /// The white-noise 1-sigma, or nothing with fewer than `min_samples` windows.
  [[nodiscard]] std::optional<double> sigma(std::size_t min_samples = 16) const;

 private:
  std::array<double, 4> t_{};
  std::array<double, 4> y_{};
  std::size_t count_{0};
  std::vector<double> residuals_;
};

}  // namespace spinroll
