// Optical correction source (docs/model.md eq. (14)): light sensors that see one source once
// per revolution. Two ways to turn their signals into roll measurements:
//
// - Events (the paper's strategy, any response shape, one sensor is enough): around each
//   predicted peak the signal is fitted over one revolution of the gyro-propagated roll
//   with s = p0 + p1 cos(x) + p2 sin(x); atan2(p2, p1) locates the peak to a fraction of a
//   sample (the first harmonic of a symmetric pulse peaks at its centre). The first valid
//   peak of a sensor is its standard angle; every later one measures the roll error
//   accumulated since, z = roll(t_peak) - (standard + 2 pi n), H = [1, 0, 0] taken back
//   from the peak's time to now.
// - Resolver (two sinusoidal sensors at different mounting angles): offsets and amplitudes
//   tracked online normalise the signals to cos(theta + phi_i); the two equations give
//   theta = roll - source angle at every sample. Used only while its adequacy test holds
//   (the normalised point stays on the unit circle, balanced amplitudes).
//
// Constant memory: the fit keeps running sums, not samples.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <type_traits>

#include <Eigen/Core>
#include <Eigen/LU>

#include "spinroll/core/angle.hpp"

namespace spinroll {

/// Why an event was not used.
enum class OpticalEventStatus : std::uint8_t {
  valid,
  too_few_samples,
  weak,          ///< amplitude not clear of the noise (occluded source, no light)
  off_period,    ///< the peak is far from where the gyro predicts it (glare, spurious)
  inconsistent,  ///< amplitude or level far from their running values (glare, ambient change)
};

/// The gyro-propagated angle psi the event detector works on: a plain value in double (the
/// desktop keeps psi unwrapped), whole revolutions plus a wrapped part in float, whose plain
/// unwrapped value would lose the fraction of a turn after a few thousand radians.
template <typename T>
struct EventAngleOf {
  using type = UnwrappedAngle<T>;
};
template <>
struct EventAngleOf<double> {
  using type = double;
};
template <typename T>
using EventAngle = typename EventAngleOf<T>::type;

/// a - b and a + d on event angles (plain or unwrapped).
[[nodiscard]] inline double angle_minus(double a, double b) noexcept {
  return a - b;
}
[[nodiscard]] inline double angle_plus(double a, double d) noexcept {
  return a + d;
}
template <typename T>
[[nodiscard]] inline T angle_minus(const UnwrappedAngle<T>& a,
                                   const UnwrappedAngle<T>& b) noexcept {
  return static_cast<T>(a.revolutions() - b.revolutions()) * kTwoPi<T> +
         (a.wrapped() - b.wrapped());
}
template <typename T>
[[nodiscard]] inline UnwrappedAngle<T> angle_plus(UnwrappedAngle<T> a, T d) noexcept {
  a.add(d);
  return a;
}

/// A located peak of one sensor, in terms of the gyro-propagated angle psi.
template <typename T, typename Angle = EventAngle<T>>
struct BasicOpticalEvent {
  Angle psi_peak{};  ///< psi at the peak, rad (unwrapped)
  T variance{0};     ///< of psi_peak, rad^2, from the fit
  T amplitude{0};    ///< of the fitted first harmonic
  T level{0};        ///< fitted mean level p0
  int samples{0};
  OpticalEventStatus status{OpticalEventStatus::valid};
};
using OpticalEvent = BasicOpticalEvent<double>;

struct OpticalSettings {
  /// Largest distance of a peak from its prediction, rad.
  double max_offset_rad{0.6};
  /// A peak's harmonic amplitude must exceed this many of its own standard errors.
  double min_snr{8.0};
  /// Amplitude and level must stay within this fraction of their running values.
  double consistency{0.35};
  /// After this many consecutive invalid windows the detector searches afresh.
  int max_misses{6};
};

/// Peak detector of one light sensor. Feed every sample with the gyro-propagated angle
/// psi (continuous, unwrapped, rad) at its instant. Templated on the scalar T (float for
/// firmware) and psi's type (EventAngle<T>); constant memory, no allocation.
template <typename T, typename Angle = EventAngle<T>>
class BasicOpticalEventDetector {
 public:
  using Event = BasicOpticalEvent<T, Angle>;

  BasicOpticalEventDetector() = default;
  explicit BasicOpticalEventDetector(const OpticalSettings& s, T noise_sigma = T(0)) noexcept
      : max_offset_rad_(static_cast<T>(s.max_offset_rad)),
        min_snr_(static_cast<T>(s.min_snr)),
        consistency_(static_cast<T>(s.consistency)),
        max_misses_(s.max_misses),
        noise_sigma_(noise_sigma) {}

  /// Returns an event when a window around a predicted peak closes.
  std::optional<Event> add(Angle psi, T light) noexcept {
    if (!finite(psi) || !std::isfinite(light)) return std::nullopt;
    if (!tracking_) {
      // Search: the brightest sample over 1.2 revolutions predicts the next peak.
      if (!searching_started_) {
        searching_started_ = true;
        search_start_psi_ = psi;
        best_light_ = std::numeric_limits<T>::lowest();
      }
      if (light > best_light_) {
        best_light_ = light;
        best_psi_ = psi;
      }
      const T from_start = angle_minus(psi, search_start_psi_);
      if (std::fabs(from_start) >= T(1.2) * T(2) * kHalfTurn) {
        tracking_ = true;
        searching_started_ = false;
        dir_ = from_start >= T(0) ? T(1) : T(-1);
        // The next peak after the brightest sample whose window lies wholly ahead.
        Angle next = angle_plus(best_psi_, dir_ * T(2) * kHalfTurn);
        // Whole turns to add, in closed form: a loop adding 2 pi would run |psi| / 2 pi
        // times after a jump of psi, and for ever once 2 pi is below psi's resolution.
        if (const T short_by = kHalfTurn - dir_ * angle_minus(next, psi); short_by > T(0)) {
          next =
              angle_plus(next, dir_ * std::ceil(short_by / (T(2) * kHalfTurn)) * T(2) * kHalfTurn);
          if (!(dir_ * angle_minus(next, psi) >= kHalfTurn))
            next = angle_plus(psi, dir_ * kHalfTurn);  // rounding
        }
        start_window(next);
        misses_ = 0;
      }
      return std::nullopt;
    }

    // x: how far psi is past the predicted peak, in the direction of spin.
    const T x = dir_ * angle_minus(psi, pred_);
    if (x < -kHalfTurn) {
      // Before the window. Far before it means the spin reversed or psi jumped: search.
      if (x < T(-3) * kHalfTurn) tracking_ = false;
      return std::nullopt;
    }
    if (x < kHalfTurn) {
      accumulate(x, light);
      return std::nullopt;
    }
    if (sums_[kN] == T(0)) {
      // No sample fell into the window (a gap in the data): move it to where psi is now.
      start_window(angle_plus(pred_, dir_ * std::round(x / (T(2) * kHalfTurn)) * T(2) * kHalfTurn));
      if (++misses_ >= max_misses_) tracking_ = false;
      return std::nullopt;
    }

    Event e = solve();
    if (e.status == OpticalEventStatus::valid) {
      misses_ = 0;
      if (!have_running_) {
        running_amplitude_ = e.amplitude;
        running_level_ = e.level;
        have_running_ = true;
      } else {
        running_amplitude_ += T(0.1) * (e.amplitude - running_amplitude_);
        running_level_ += T(0.1) * (e.level - running_level_);
      }
      start_window(angle_plus(e.psi_peak, dir_ * T(2) * kHalfTurn));
    } else {
      start_window(angle_plus(pred_, dir_ * T(2) * kHalfTurn));
      if (++misses_ >= max_misses_) {
        tracking_ = false;  // lost: search afresh
        have_running_ = false;
      }
    }
    // The sample that closed the window may belong to the next one.
    if (tracking_) {
      const T xn = dir_ * angle_minus(psi, pred_);
      if (xn >= -kHalfTurn && xn < kHalfTurn) accumulate(xn, light);
    }
    return e;
  }

  [[nodiscard]] bool tracking() const noexcept { return tracking_; }
  void set_noise_sigma(T sigma) noexcept { noise_sigma_ = sigma; }

 private:
  static constexpr T kHalfTurn = kPi<T>;
  enum Sum { kN, kC, kS, kCC, kSS, kCS, kY, kYC, kYS, kYY };

  static bool finite(double psi) noexcept { return std::isfinite(psi); }
  static bool finite(const UnwrappedAngle<T>& psi) noexcept { return std::isfinite(psi.wrapped()); }

  void start_window(const Angle& psi_predicted) noexcept {
    pred_ = psi_predicted;
    sums_.fill(T(0));
  }

  void accumulate(T x, T light) noexcept {
    T s, c;
    sincos_of(x, s, c);
    sums_[kN] += T(1);
    sums_[kC] += c;
    sums_[kS] += s;
    sums_[kCC] += c * c;
    sums_[kSS] += s * s;
    sums_[kCS] += c * s;
    sums_[kY] += light;
    sums_[kYC] += light * c;
    sums_[kYS] += light * s;
    sums_[kYY] += light * light;
  }

  /// The fit's normal equations A p = b (A = [[n, C, S], [C, CC, CS], [S, CS, SS]]) solved:
  /// p and A's inverse. Double solves by Eigen's LU (the desktop's numbers); float by the
  /// cofactors of the symmetric 3 x 3 (one division, no pivoting: A is a Gram matrix of
  /// 1, cos and sin over most of a revolution, well conditioned).
  void fit(Eigen::Matrix<T, 3, 1>& p, Eigen::Matrix<T, 3, 3>& inv,
           const Eigen::Matrix<T, 3, 1>& b) const noexcept {
    const auto& m = sums_;
    if constexpr (std::is_same_v<T, double>) {
      Eigen::Matrix<T, 3, 3> A;
      A << m[kN], m[kC], m[kS], m[kC], m[kCC], m[kCS], m[kS], m[kCS], m[kSS];
      const Eigen::PartialPivLU<Eigen::Matrix<T, 3, 3>> lu(A);
      p = lu.solve(b);
      inv = lu.inverse();
    } else {
      const T a00 = m[kN], a01 = m[kC], a02 = m[kS], a11 = m[kCC], a12 = m[kCS], a22 = m[kSS];
      const T c00 = a11 * a22 - a12 * a12;
      const T c01 = a02 * a12 - a01 * a22;
      const T c02 = a01 * a12 - a02 * a11;
      const T c11 = a00 * a22 - a02 * a02;
      const T c12 = a01 * a02 - a00 * a12;
      const T c22 = a00 * a11 - a01 * a01;
      const T inv_det = T(1) / (a00 * c00 + a01 * c01 + a02 * c02);
      inv << c00, c01, c02, c01, c11, c12, c02, c12, c22;
      inv *= inv_det;
      p = inv * b;
    }
  }

  /// Cold (optimised for size): once a revolution.
  [[nodiscard, gnu::noinline, gnu::cold]] Event solve() const noexcept {
    Event e;
    const auto& m = sums_;
    e.samples = static_cast<int>(m[kN]);
    if (e.samples < 8) {
      e.status = OpticalEventStatus::too_few_samples;
      return e;
    }
    const Eigen::Matrix<T, 3, 1> b(m[kY], m[kYC], m[kYS]);
    Eigen::Matrix<T, 3, 1> p;
    Eigen::Matrix<T, 3, 3> cov_unit;
    fit(p, cov_unit, b);
    const T amp = std::hypot(p(1), p(2));
    e.amplitude = amp;
    e.level = p(0);
    // Noise of the samples: the measured white noise, or the fit's residual when unknown.
    const T rss = std::max(T(0), m[kYY] - p.dot(b));
    const T resid_var = rss / std::max(T(1), m[kN] - T(3));
    const T var = noise_sigma_ > T(0) ? std::max(noise_sigma_ * noise_sigma_, T(0)) : resid_var;
    // Variance of atan2(p2, p1) from the fit covariance.
    const Eigen::Matrix<T, 2, 1> g(-p(2) / (amp * amp), p(1) / (amp * amp));
    const T var_delta = var * g.dot(cov_unit.template bottomRightCorner<2, 2>() * g);
    const T delta = atan2_of(p(2), p(1));
    e.psi_peak = angle_plus(pred_, dir_ * delta);
    e.variance = var_delta;
    if (!(amp > T(0)) || !std::isfinite(var_delta) ||
        amp * amp < min_snr_ * min_snr_ * var * T(2) / m[kN]) {
      e.status = OpticalEventStatus::weak;
    } else if (std::fabs(delta) > max_offset_rad_) {
      e.status = OpticalEventStatus::off_period;
    } else if (have_running_ &&
               (std::fabs(amp - running_amplitude_) > consistency_ * running_amplitude_ ||
                std::fabs(p(0) - running_level_) > consistency_ * running_amplitude_)) {
      e.status = OpticalEventStatus::inconsistent;
    }
    return e;
  }

  T max_offset_rad_{T(0.6)}, min_snr_{T(8)}, consistency_{T(0.35)};
  int max_misses_{6};
  T noise_sigma_{0};
  // searching: the largest sample over 1.2 revolutions
  bool tracking_{false};
  bool searching_started_{false};
  Angle search_start_psi_{}, best_psi_{};
  T best_light_{std::numeric_limits<T>::lowest()};
  // tracking: the window [pred - pi, pred + pi) and its sums
  Angle pred_{};
  T dir_{1};                  // +1 when psi increases (positive spin), -1 otherwise
  std::array<T, 10> sums_{};  // n, c, s, cc, ss, cs, y, yc, ys, yy
  int misses_{0};
  bool have_running_{false};
  T running_amplitude_{0}, running_level_{0};
};
using OpticalEventDetector = BasicOpticalEventDetector<double>;
extern template class BasicOpticalEventDetector<double>;

/// Running offset and amplitude of one sinusoidal light signal: exponential averages of
/// the mean and variance over many revolutions. Fed sample by sample, the averages carry a
/// little of the signal's own fundamental (an exponential average of a sinusoid lags it),
/// which biases an angle computed from them; fed whole revolutions (add_revolution), they
/// do not. Templated on the scalar (float for firmware).
template <typename T>
class BasicSinusoidTracker {
 public:
  /// One whole revolution's mean and variance; `weight` as for its samples together.
  void add_revolution(T mean, T var, T weight) noexcept {
    const T w = std::min(T(1), weight);
    const T d = mean - mean_;
    mean_ += w * d;
    var_ += w * ((T(1) - w) * d * d + var - var_);
  }
  /// `weight`: of a new sample in the long run; the first samples are averaged with
  /// equal weights (1/n) until that is smaller, so the estimates are unbiased early on.
  void add(T light, T weight) noexcept {
    ++n_;
    const T w = std::max(weight, T(1) / static_cast<T>(n_));
    const T d = light - mean_;
    mean_ += w * d;
    var_ += w * ((T(1) - w) * d * d - var_);
  }
  [[nodiscard]] T offset() const noexcept { return mean_; }
  /// Amplitude of the sinusoid: sqrt(2 (variance - noise^2)).
  [[nodiscard]] T amplitude(T noise_sigma) const noexcept {
    return std::sqrt(std::max(T(0), T(2) * (var_ - noise_sigma * noise_sigma)));
  }
  [[nodiscard]] std::uint64_t samples() const noexcept { return n_; }

 private:
  T mean_{0}, var_{0};
  std::uint64_t n_{0};
};
using SinusoidTracker = BasicSinusoidTracker<double>;

/// The resolver: two sinusoidal sensors mounted at phi_1, phi_2 give theta = roll - beta.
/// Templated on the scalar (float for firmware); fixed size, no allocation.
template <typename T>
class BasicOpticalResolver {
 public:
  BasicOpticalResolver(T phi1_rad, T phi2_rad) noexcept
      : phi1_(phi1_rad),
        phi2_(phi2_rad),
        inv_det_(T(1) / sin_of(phi1_rad - phi2_rad)),
        sin1_(sin_of(phi1_rad)),
        cos1_(cos_of(phi1_rad)),
        sin2_(sin_of(phi2_rad)),
        cos2_(cos_of(phi2_rad)) {}

  struct Sample {
    T theta{0};     ///< roll minus the source angle, rad
    T variance{0};  ///< rad^2
    T radius{0};    ///< of the normalised point (1 for a perfect resolver)
  };

  /// Updates the trackers with one pair of samples (weight: averaging weight of this
  /// sample, e.g. dt / time constant) and returns the angle once the trackers have settled.
  std::optional<Sample> add(T l1, T l2, T weight, T noise_1, T noise_2) noexcept {
    // Once adequate, a sample far off the unit circle (the source hidden, glare) is not a
    // sinusoid's: it is left out of the trackers, which would otherwise take a window to
    // forget it. Off the circle for a whole window, the signals changed for good: learn afresh.
    if (adequate()) {
      const T a1 = t1_.amplitude(noise_1), a2 = t2_.amplitude(noise_2);
      if (a1 > T(0) && a2 > T(0)) {
        const T u1 = (l1 - t1_.offset()) / a1, u2 = (l2 - t2_.offset()) / a2;
        const T c = inv_det_ * (-sin2_ * u1 + sin1_ * u2);
        const T s = inv_det_ * (-cos2_ * u1 + cos1_ * u2);
        if (off_circle(c, s)) {
          outlier_weight_ += weight;
          if (outlier_weight_ < T(1)) return std::nullopt;
          *this = BasicOpticalResolver(phi1_, phi2_);
        } else {
          outlier_weight_ = T(0);
        }
      }
    }
    if (!by_revolution_) {
      t1_.add(l1, weight);
      t2_.add(l2, weight);
    } else {
      rev_sum_[0] += l1;
      rev_sum_[1] += l2;
      rev_sq_[0] += l1 * l1;
      rev_sq_[1] += l2 * l2;
      rev_weight_ += weight;
      ++rev_n_;
    }
    ++n_;
    const T a1 = t1_.amplitude(noise_1);
    const T a2 = t2_.amplitude(noise_2);
    if (!(a1 > T(0)) || !(a2 > T(0))) return std::nullopt;
    balance_ = a1 / a2;
    const T u1 = (l1 - t1_.offset()) / a1;
    const T u2 = (l2 - t2_.offset()) / a2;
    // cos(theta + phi_i) = u_i: [cos phi_i, -sin phi_i] [cos theta, sin theta]^T = u_i.
    const T c = inv_det_ * (-sin2_ * u1 + sin1_ * u2);
    const T s = inv_det_ * (-cos2_ * u1 + cos1_ * u2);
    Sample out;
    // c and s are of order one (the signals normalised by their amplitudes): the plain
    // root needs none of hypot's guard against overflow, and costs a tenth of it; a point
    // so far off that c * c overflows is off the circle either way.
    out.radius = std::sqrt(c * c + s * s);
    out.theta = atan2_of(s, c);
    // Once settled sample by sample over a whole window and adequate (so that its angle is a
    // true one), the trackers take whole revolutions of the resolver's own angle.
    window_weight_ += weight;
    if (by_revolution_ || (window_weight_ >= T(0.2) && adequate())) {
      theta_unwrapped_ += by_revolution_ ? wrap_pi(out.theta - last_theta_) : T(0);
      last_theta_ = out.theta;
      if (!by_revolution_) {
        by_revolution_ = true;
        rev_start_ = theta_unwrapped_;
      } else if (std::fabs(theta_unwrapped_ - rev_start_) >= T(2) * kPi<T> && rev_n_ >= 8) {
        const T n = static_cast<T>(rev_n_);
        for (int i = 0; i < 2; ++i) {
          const T mean = rev_sum_[i] / n;
          const T var = std::max(T(0), rev_sq_[i] / n - mean * mean);
          (i == 0 ? t1_ : t2_).add_revolution(mean, var, rev_weight_);
        }
        rev_sum_[0] = rev_sum_[1] = rev_sq_[0] = rev_sq_[1] = rev_weight_ = T(0);
        rev_n_ = 0;
        rev_start_ = theta_unwrapped_;
      }
    }
    // The shape error is averaged ten times faster than the trackers: it tells how well
    // they fit now, not how they fitted while they settled.
    const T w = std::max(std::min(T(1), T(10) * weight), T(1) / static_cast<T>(n_));
    radius_err2_ += w * ((out.radius - T(1)) * (out.radius - T(1)) - radius_err2_);
    // Angular noise: the normalised noise of the two channels, through the 2x2 map.
    const T n1 = noise_1 / a1, n2 = noise_2 / a2;
    out.variance = (n1 * n1 + n2 * n2) * inv_det_ * inv_det_ / T(2);
    noise_radius2_ = out.variance;  // the noise's share of (radius - 1)^2
    if (n_ < kSettle) return std::nullopt;
    return out;
  }

  /// Adequacy: the normalised point stays near the unit circle (a sinusoidal shape: the
  /// RMS of radius - 1 beyond what the noise explains under 0.05) and the two amplitudes
  /// are balanced (ratio within [0.5, 2]). Updated with every sample.
  [[nodiscard]] bool adequate() const noexcept {
    // The shape error beyond what the noise explains.
    const T shape2 = radius_err2_ - noise_radius2_;
    return n_ >= kSettle && shape2 < T(0.05) * T(0.05) && balance_ > T(0.5) && balance_ < T(2);
  }
  [[nodiscard]] T radius_rms_error() const noexcept { return std::sqrt(radius_err2_); }
  [[nodiscard]] T balance() const noexcept { return balance_; }

 private:
  T phi1_, phi2_, inv_det_;
  T sin1_, cos1_, sin2_, cos2_;  // of the mounting angles
  BasicSinusoidTracker<T> t1_, t2_;
  T radius_err2_{1};
  T noise_radius2_{0};
  T balance_{0};
  std::uint64_t n_{0};
  T outlier_weight_{0};  // of the consecutive samples off the circle
  // The revolution being collected (once the resolver gives angles): its sums, its
  // samples' weight, and its start on the unwrapped angle.
  T rev_sum_[2]{T(0), T(0)}, rev_sq_[2]{T(0), T(0)}, rev_weight_{0};
  std::uint64_t rev_n_{0};
  T theta_unwrapped_{0}, rev_start_{0}, last_theta_{0};
  bool by_revolution_{false};
  T window_weight_{0};                          // the samples' weights so far (1: a whole window)
  static constexpr std::uint64_t kSettle = 64;  // samples before the first angle
  static constexpr T kOutlierRadius = T(0.3);   // |radius - 1| beyond this: not a sinusoid's

  /// |hypot(c, s) - 1| > kOutlierRadius, told by the squared radius where it is clearly on
  /// one side (its rounding is far below the margins), by hypot itself near the bounds: the
  /// same answer without hypot's call for nearly every sample.
  [[nodiscard]] static bool off_circle(T c, T s) noexcept {
    constexpr T kMargin = T(1e-3);
    constexpr T kInner = (T(1) - kOutlierRadius) * (T(1) - kOutlierRadius);
    constexpr T kOuter = (T(1) + kOutlierRadius) * (T(1) + kOutlierRadius);
    const T r2 = c * c + s * s;
    if (r2 > kInner + kMargin && r2 < kOuter - kMargin) return false;
    if (r2 < kInner - kMargin || r2 > kOuter + kMargin) return true;
    return std::fabs(std::hypot(c, s) - T(1)) > kOutlierRadius;  // near a bound, or NaN
  }
};
using OpticalResolver = BasicOpticalResolver<double>;

}  // namespace spinroll
