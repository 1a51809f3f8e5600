// Angles on the circle: wrapping to (-pi, pi] and an unwrapped angle kept as
// whole revolutions plus a wrapped remainder, so that `float` keeps full
// resolution however long the object spins.
#pragma once

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <type_traits>

namespace spinroll {

template <typename T>
inline constexpr T kPi = std::numbers::pi_v<T>;
template <typename T>
inline constexpr T kTwoPi = T(2) * std::numbers::pi_v<T>;

/// std::remainder(x, 2 pi) in double without the C library's call, where it can be sure of
/// the answer: the nearest whole number of turns n, then x - n 2pi formed exactly. n 2pi is
/// the sum of two doubles hi + lo (the product's rounding error by a fused multiply-add,
/// or by Dekker's split where there is none); x - hi is exact by Sterbenz's lemma (x and hi
/// within a factor of two of each other for n != 0), and x - n 2pi, the IEEE remainder, is a
/// double, so subtracting lo is exact too. A result farther than 2^-20 from +-pi proves n
/// the nearest whole number (another n leaves more than pi): then it equals std::remainder
/// to the bit (tested). False, and `r` not set, for |x| >= 2^40, NaN, or a result too close
/// to +-pi.
[[nodiscard]] inline bool remainder_two_pi(double x, double& r) noexcept {
#if defined(__FAST_MATH__) || (defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD != 0)
  // Re-associated or wider arithmetic would undo the rounding and the exact steps below.
  (void)x;
  (void)r;
  return false;
#endif
  if (!(std::fabs(x) < 0x1p40)) return false;
  constexpr double kRound = 0x1.8p52;  // adding and subtracting it rounds |v| < 2^51 to a whole
  constexpr double kTurnsPerRad = 0.15915494309189535;  // 1 / (2 pi)
  const double n = (x * kTurnsPerRad + kRound) - kRound;
  constexpr double kTwoPiD = kTwoPi<double>;
  const double hi = n * kTwoPiD;
#ifdef __FP_FAST_FMA
  const double lo = std::fma(n, kTwoPiD, -hi);
#else
  // Dekker: both factors split into halves of 26 bits, whose products are exact.
  constexpr double kSplit = 134217729.0;  // 2^27 + 1
  constexpr double kTwoPiHi = kSplit * kTwoPiD - (kSplit * kTwoPiD - kTwoPiD);
  constexpr double kTwoPiLo = kTwoPiD - kTwoPiHi;
  const double ns = kSplit * n;
  const double n_hi = ns - (ns - n);
  const double n_lo = n - n_hi;
  const double lo = ((n_hi * kTwoPiHi - hi) + n_hi * kTwoPiLo + n_lo * kTwoPiHi) + n_lo * kTwoPiLo;
#endif
  const double a = (x - hi) - lo;
  if (!(std::fabs(a) < kPi<double> - 0x1p-20)) return false;
  r = a == 0.0 ? std::copysign(0.0, x) : a;  // a zero remainder has x's sign
  return true;
}

/// Wraps an angle to (-pi, pi] (docs/formats.md section 1).
template <typename T>
[[nodiscard]] inline T wrap_pi(T angle_rad) noexcept {
  if (angle_rad > -kPi<T> && angle_rad <= kPi<T>) return angle_rad;  // the common case
  if constexpr (std::is_same_v<T, double>) {
    if (double r; remainder_two_pi(angle_rad, r)) return r;  // in (-pi, pi): as below
  }
  T a = std::remainder(angle_rad, kTwoPi<T>);  // [-pi, pi]
  if (a <= -kPi<T>) a += kTwoPi<T>;
  if (a > kPi<T>) a -= kTwoPi<T>;
  return a;
}

/// atan2 in single precision for the firmware: one division and a polynomial instead of
/// the C library's atan2f (about a third of its instructions on a Cortex-M4F). The ratio
/// of the smaller to the larger component, t in [0, 1], gives atan(t) = t p(t^2) with p of
/// degree 7 fitted for the least largest error (1.3e-7 rad evaluated in float), and the
/// octant maps it to (-pi, pi]. Largest error about 3e-7 rad (a few float ulps of pi);
/// atan2_fast(0, 0) is 0. The desktop (double) keeps std::atan2.
[[nodiscard]] inline float atan2_fast(float y, float x) noexcept {
  const float ay = std::fabs(y), ax = std::fabs(x);
  const bool steep = ay > ax;
  const float num = steep ? ax : ay, den = steep ? ay : ax;
  if (!(den > 0.0f)) return den == 0.0f ? 0.0f : num + den;  // both zero; NaN stays NaN
  const float t = num / den;
  const float u = t * t;
  float p = -0.00405455194413662f;
  p = p * u + 0.021862903609871864f;
  p = p * u - 0.05591225251555443f;
  p = p * u + 0.09642191976308823f;
  p = p * u - 0.1390862762928009f;
  p = p * u + 0.19946564733982086f;
  p = p * u - 0.33329859375953674f;
  p = p * u + 0.9999993443489075f;
  float a = t * p;
  if (steep) a = kPi<float> / 2.0f - a;
  if (x < 0.0f) a = kPi<float> - a;
  return std::signbit(y) ? -a : a;
}

/// atan2 of the scalar T: std::atan2, except atan2_fast for float.
template <typename T>
[[nodiscard]] inline T atan2_of(T y, T x) noexcept {
  if constexpr (std::is_same_v<T, float>)
    return atan2_fast(y, x);
  else
    return std::atan2(y, x);
}

/// sin and cos in single precision for the firmware, for the angles it forms (|x| up to a
/// few turns): the quadrant by the nearest multiple of pi/2 (subtracted in two parts), and
/// the polynomials of the Cephes library's sinf and cosf on [-pi/4, pi/4]. Largest error
/// 1.3e-7 for |x| < 7. Instead of newlib's sinf and cosf, whose reduction of any argument
/// (a table of 2/pi's digits) takes 3 KB of a board's flash.
[[gnu::noinline]] inline void sincos_fast(float x, float& sin_x, float& cos_x) noexcept {
  const int q = static_cast<int>(x * 0.636619772367581343f + (x >= 0.0f ? 0.5f : -0.5f));
  const float qf = static_cast<float>(q);
  float r = x - qf * 1.57079637050628662109375f;  // pi/2 in two parts
  r = r - qf * -4.37113900018624283e-8f;
  const float z = r * r;
  const float s = ((-1.9515295891e-4f * z + 8.3321608736e-3f) * z - 1.6666654611e-1f) * z * r + r;
  const float c =
      ((2.443315711809948e-5f * z - 1.388731625493765e-3f) * z + 4.166664568298827e-2f) * z * z -
      0.5f * z + 1.0f;
  switch (q & 3) {
    case 0:
      sin_x = s;
      cos_x = c;
      break;
    case 1:
      sin_x = c;
      cos_x = -s;
      break;
    case 2:
      sin_x = -s;
      cos_x = -c;
      break;
    default:
      sin_x = -c;
      cos_x = s;
      break;
  }
}

/// sin and cos of the scalar T: std::sin and std::cos, except sincos_fast for float.
template <typename T>
inline void sincos_of(T x, T& sin_x, T& cos_x) noexcept {
  if constexpr (std::is_same_v<T, float>) {
    sincos_fast(x, sin_x, cos_x);
  } else {
    sin_x = std::sin(x);
    cos_x = std::cos(x);
  }
}

template <typename T>
[[nodiscard]] inline T sin_of(T x) noexcept {
  T s, c;
  sincos_of(x, s, c);
  return s;
}
template <typename T>
[[nodiscard]] inline T cos_of(T x) noexcept {
  T s, c;
  sincos_of(x, s, c);
  return c;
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
    const T a = wrapped_ + delta_rad;
    if (a > kPi<T> || a <= -kPi<T>) {
      add_turns(a);  // once a revolution: out of line, so the common case inlines small
      return;
    }
    wrapped_ = a;
  }

 private:
  /// add() past +-pi: `a` (the new wrapped part before wrapping) as whole turns and the rest.
  [[gnu::noinline, gnu::cold]] void add_turns(T a) noexcept {
    {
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

 public:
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
