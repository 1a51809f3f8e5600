// Sensor saturation: a MEMS gyro (or accelerometer) driven past its measurement range reads its
// largest code (or a value near it) while the true rate goes on. Such a sample is not a measurement
// of the rate; the estimator then carries the roll on the other sources.
//
// A sample is taken as saturated when
//   - a measurement range is configured and |gyro| lies within 0.1 % of it, or
//   - the gyro shows a flat top: the same value, equal to the largest magnitude seen so
//     far on its side and far above the noise, several samples in a row. The level is
//     then learned, and any later sample at or beyond it is saturated too. A sample
//     beyond a learned level proves it was no limit: the level is forgotten.
//   - the gyro is stuck: a gyro whose noise is measured repeats one value many samples in
//     a row at any level (a frozen driver, a dead axis); such samples are held as a
//     saturated gyro's are.
// Fixed size, no allocation (a filter-core companion for firmware).
#pragma once

#include <cmath>
#include <limits>

namespace spinroll {

template <typename T>
class GyroSaturationDetector {
 public:
  struct Settings {
    /// The configured measurement range, rad/s (0: none, learn it from flat tops).
    T range_rad_s{0};
    /// Learn the limit from flat tops (equal samples at the largest magnitude).
    bool detect_flat_tops{true};
    /// Equal samples in a row that make a flat top (a noisy gyro repeats a value a few
    /// times by chance, while the rate rises through it; a limit holds it).
    int flat_run{8};
    /// A flat top must lie this many noise sigmas from zero (a quantised gyro at rest
    /// repeats its values too).
    T min_noise_multiple{50};
    /// The gyro's per-sample noise, rad/s.
    T noise_sigma_rad_s{0};
  };
  /// Equal samples in a row that make a stuck gyro at any level: a gyro whose noise is
  /// measured (above zero) does not repeat one value this often by chance.
  static constexpr int kStuckRun = 16;

  GyroSaturationDetector() noexcept = default;
  explicit GyroSaturationDetector(const Settings& s) noexcept : s_(s) {}

  /// Classifies one raw gyro sample; true when it is saturated.
  bool saturated(T gyro_rad_s) noexcept {
    if (!std::isfinite(gyro_rad_s)) return false;
    const T a = std::fabs(gyro_rad_s);
    const int side = gyro_rad_s >= T(0) ? 0 : 1;
    bool sat = s_.range_rad_s > T(0) && a >= s_.range_rad_s * T(0.999);
    if (s_.detect_flat_tops) {
      T& level = level_[side];
      if (a > level * (T(1) + kTolerance)) level = kNone;  // beyond the "limit": it was none
      run_ = gyro_rad_s == last_ ? run_ + 1 : 1;
      last_ = gyro_rad_s;
      if (level == kNone && run_ >= s_.flat_run && a >= max_abs_[side] &&
          a > s_.min_noise_multiple * s_.noise_sigma_rad_s && a > T(0)) {
        level = a;
      }
      if (level != kNone && a >= level * (T(1) - kTolerance)) sat = true;
      // Stuck: the same sample again and again, well below any limit. It measures nothing.
      if (run_ >= kStuckRun && s_.noise_sigma_rad_s > T(0)) sat = true;
      if (a > max_abs_[side]) max_abs_[side] = a;
    }
    return sat;
  }

  /// The learned limit on the positive and negative side, rad/s (infinite: none).
  [[nodiscard]] T level(int side) const noexcept { return level_[side]; }

 private:
  static constexpr T kNone = std::numeric_limits<T>::infinity();
  static constexpr T kTolerance = T(1e-6);
  Settings s_{};
  T level_[2]{kNone, kNone};
  T max_abs_[2]{T(0), T(0)};
  T last_{std::numeric_limits<T>::quiet_NaN()};
  int run_{0};
};

}  // namespace spinroll
