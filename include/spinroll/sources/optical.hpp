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
#include <optional>

#include "spinroll/core/angle.hpp"

namespace spinroll {

/// Why an event was not used.
enum class OpticalEventStatus : std::uint8_t {
  valid,
  too_few_samples,
  weak,         ///< amplitude not clear of the noise (occluded source, no light)
  off_period,   ///< the peak is far from where the gyro predicts it (glare, spurious)
  inconsistent, ///< amplitude or level far from their running values (glare, ambient change)
};

/// A located peak of one sensor, in terms of the gyro-propagated angle psi.
struct OpticalEvent {
  double psi_peak{0};      ///< psi at the peak, rad (unwrapped)
  double variance{0};      ///< of psi_peak, rad^2, from the fit
  double amplitude{0};     ///< of the fitted first harmonic
  double level{0};         ///< fitted mean level p0
  int samples{0};
  OpticalEventStatus status{OpticalEventStatus::valid};
};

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
/// psi (continuous, unwrapped, rad) at its instant.
class OpticalEventDetector {
 public:
  OpticalEventDetector() = default;
  explicit OpticalEventDetector(const OpticalSettings& s, double noise_sigma = 0.0)
      : s_(s), noise_sigma_(noise_sigma) {}

  /// Returns an event when a window around a predicted peak closes.
  std::optional<OpticalEvent> add(double psi, double light);

  [[nodiscard]] bool tracking() const noexcept { return tracking_; }
  void set_noise_sigma(double sigma) noexcept { noise_sigma_ = sigma; }

 private:
  void start_window(double psi_predicted) noexcept;
  void accumulate(double x, double light) noexcept;
  [[nodiscard]] OpticalEvent solve() const noexcept;

  OpticalSettings s_{};
  double noise_sigma_{0.0};
  // searching: the largest sample over 1.2 revolutions
  bool tracking_{false};
  bool searching_started_{false};
  double search_start_psi_{0}, best_psi_{0}, best_light_{-1e300};
  // tracking: the window [pred - pi, pred + pi) and its sums
  double pred_{0};
  double dir_{1.0};  // +1 when psi increases (positive spin), -1 otherwise
  std::array<double, 10> sums_{};  // n, c, s, cc, ss, cs, y, yc, ys, yy
  int misses_{0};
  bool have_running_{false};
  double running_amplitude_{0}, running_level_{0};
};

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
        inv_det_(T(1) / std::sin(phi1_rad - phi2_rad)),
        sin1_(std::sin(phi1_rad)),
        cos1_(std::cos(phi1_rad)),
        sin2_(std::sin(phi2_rad)),
        cos2_(std::cos(phi2_rad)) {}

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
        if (std::fabs(std::hypot(c, s) - T(1)) > kOutlierRadius) {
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
    out.radius = std::hypot(c, s);
    out.theta = std::atan2(s, c);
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
  T window_weight_{0};  // the samples' weights so far (1: a whole window)
  static constexpr std::uint64_t kSettle = 64;  // samples before the first angle
  static constexpr T kOutlierRadius = T(0.3);   // |radius - 1| beyond this: not a sinusoid's
};
using OpticalResolver = BasicOpticalResolver<double>;

}  // namespace spinroll
