// The circular mean of angles: the constant offset between an estimate's roll and a
// reference's (`spinroll evaluate`, the plots, the campaigns; docs/formats.md section 5.2).
#pragma once

#include <cmath>
#include <cstddef>

namespace spinroll {

/// The circular mean of angles (rad): the direction of the sum of their unit vectors,
/// atan2 of the summed sines and cosines, summed in the order the angles are added. 0
/// without an angle; NaN once a non-finite angle is added.
class CircularMean {
 public:
  void add(double angle_rad) noexcept {
    sin_sum_ += std::sin(angle_rad);
    cos_sum_ += std::cos(angle_rad);
    ++count_;
  }
  [[nodiscard]] std::size_t count() const noexcept { return count_; }
  /// In [-pi, pi] (atan2's range).
  [[nodiscard]] double mean_rad() const noexcept {
    return count_ > 0 ? std::atan2(sin_sum_, cos_sum_) : 0.0;
  }

 private:
  double sin_sum_{0}, cos_sum_{0};
  std::size_t count_{0};
};

}  // namespace spinroll
