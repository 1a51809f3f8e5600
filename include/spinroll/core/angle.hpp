// Angles on the circle: wrapping to (-pi, pi] and an unwrapped angle kept as
// whole revolutions plus a wrapped remainder, so that `float` keeps full
// resolution however long the object spins.
#pragma once

#include <algorithm>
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
      : wrapped_(wrap_pi(wrapped_rad)),
        revolutions_(std::clamp<std::int64_t>(revolutions, -kMaxRevolutions, kMaxRevolutions)) {}

  /// Adds an increment of any size. The revolutions saturate at the limits of int64
  /// (no signed overflow); a non-finite increment leaves the revolutions as they are and
  /// makes the wrapped part NaN.
  void add(T delta_rad) noexcept {
    T a = wrapped_ + delta_rad;
    if (a > kPi<T> || a <= -kPi<T>) {
      const T turns = std::round(a / kTwoPi<T>);
      // |turns| < 2^62 converts exactly into an int64; beyond (or NaN) it cannot be counted.
      if (!(std::fabs(turns) < T(4611686018427387904.0))) {
        if (turns == turns) revolutions_ = turns > 0 ? kMaxRevolutions : -kMaxRevolutions;
        wrapped_ = turns == turns ? T(0) : turns;
        return;
      }
      a -= turns * kTwoPi<T>;
      std::int64_t k = whole_turns(turns);
      if (a > kPi<T>) {
        a -= kTwoPi<T>;
        ++k;
      } else if (a <= -kPi<T>) {
        a += kTwoPi<T>;
        --k;
      }
      // |k| <= 2^62 + 1 and |revolutions_| <= kMaxRevolutions: the sum cannot overflow.
      revolutions_ = std::clamp<std::int64_t>(revolutions_ + k, -kMaxRevolutions, kMaxRevolutions);
    }
    wrapped_ = a;
  }

  /// An integral `turns` (|turns| < 2^62) as an int64, by two exact int32 halves: the
  /// same integer as a direct conversion, without the double arithmetic a 32-bit target's
  /// float-to-int64 conversion runs on.
  [[nodiscard]] static std::int64_t whole_turns(T turns) noexcept {
    constexpr T kHalf = T(2147483648.0);     // 2^31: scaling by it is exact
    const T hi = std::trunc(turns / kHalf);  // |hi| < 2^31
    const T lo = turns - hi * kHalf;         // exact, |lo| < 2^31
    return std::int64_t{static_cast<std::int32_t>(hi)} * std::int64_t{2147483648} +
           std::int64_t{static_cast<std::int32_t>(lo)};
  }

  /// The revolutions counted at most (either way): 2^62.
  static constexpr std::int64_t kMaxRevolutions = std::int64_t{1} << 62;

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
