// Angles on the circle: wrapping to (-pi, pi] and an unwrapped angle kept as
// whole revolutions plus a wrapped remainder, so that `float` keeps full
// resolution however long the object spins.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>

namespace spinroll {

template <typename T>
inline constexpr T kPi = std::numbers::pi_v<T>;
template <typename T>
inline constexpr T kTwoPi = T(2) * std::numbers::pi_v<T>;

/// Wraps an angle to (-pi, pi] (docs/formats.md section 1).
template <typename T>
[[nodiscard]] inline T wrap_pi(T angle_rad) noexcept {
  if (angle_rad > -kPi<T> && angle_rad <= kPi<T>) return angle_rad;  // the common case
  T a = std::remainder(angle_rad, kTwoPi<T>);  // [-pi, pi]
  if (a <= -kPi<T>) a += kTwoPi<T>;
  if (a > kPi<T>) a -= kTwoPi<T>;
  return a;
}

/// An angle that keeps counting past +-pi: `revolutions` whole turns plus a
/// wrapped part in (-pi, pi]. Adding increments never loses precision to a large
/// accumulated value, which matters for `float` at thousands of degrees per second.
template <typename T>
class UnwrappedAngle {
 public:
  constexpr UnwrappedAngle() = default;
  explicit UnwrappedAngle(T wrapped_rad, std::int64_t revolutions = 0) noexcept
      : wrapped_(wrap_pi(wrapped_rad)), revolutions_(revolutions) {}

  /// Adds an increment of any size.
  void add(T delta_rad) noexcept {
    T a = wrapped_ + delta_rad;
    if (a > kPi<T> || a <= -kPi<T>) {
      const T turns = std::round(a / kTwoPi<T>);
      a -= turns * kTwoPi<T>;
      revolutions_ += static_cast<std::int64_t>(turns);
      if (a > kPi<T>) {
        a -= kTwoPi<T>;
        ++revolutions_;
      } else if (a <= -kPi<T>) {
        a += kTwoPi<T>;
        --revolutions_;
      }
    }
    wrapped_ = a;
  }

  [[nodiscard]] T wrapped() const noexcept { return wrapped_; }
  [[nodiscard]] std::int64_t revolutions() const noexcept { return revolutions_; }
  /// The continuous value, in double whatever T is.
  [[nodiscard]] double unwrapped() const noexcept {
    return static_cast<double>(revolutions_) * kTwoPi<double> + static_cast<double>(wrapped_);
  }

 private:
  T wrapped_{0};
  std::int64_t revolutions_{0};
};

}  // namespace spinroll
