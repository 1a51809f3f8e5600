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
/// do not.
class SinusoidTracker {
 public:
  /// One whole revolution's mean and variance; `weight` as for its samples together.
  void add_revolution(double mean, double var, double weight) noexcept {
    const double w = std::min(1.0, weight);
    const double d = mean - mean_;
    mean_ += w * d;
    var_ += w * ((1.0 - w) * d * d + var - var_);
  }
  /// `weight`: of a new sample in the long run; the first samples are averaged with
  /// equal weights (1/n) until that is smaller, so the estimates are unbiased early on.
  void add(double light, double weight) noexcept {
    ++n_;
    const double w = std::max(weight, 1.0 / static_cast<double>(n_));
    const double d = light - mean_;
    mean_ += w * d;
    var_ += w * ((1.0 - w) * d * d - var_);
  }
  [[nodiscard]] double offset() const noexcept { return mean_; }
  /// Amplitude of the sinusoid: sqrt(2 (variance - noise^2)).
  [[nodiscard]] double amplitude(double noise_sigma) const noexcept {
    return std::sqrt(std::max(0.0, 2.0 * (var_ - noise_sigma * noise_sigma)));
  }
  [[nodiscard]] std::uint64_t samples() const noexcept { return n_; }

 private:
  double mean_{0}, var_{0};
  std::uint64_t n_{0};
};

/// The resolver: two sinusoidal sensors mounted at phi_1, phi_2 give theta = roll - beta.
class OpticalResolver {
 public:
  OpticalResolver(double phi1_rad, double phi2_rad) noexcept;

  struct Sample {
    double theta{0};     ///< roll minus the source angle, rad
    double variance{0};  ///< rad^2
    double radius{0};    ///< of the normalised point (1 for a perfect resolver)
  };

  /// Updates the trackers with one pair of samples (weight: averaging weight of this
  /// sample, e.g. dt / time constant) and returns the angle once the trackers have settled.
  std::optional<Sample> add(double light_1, double light_2, double weight, double noise_1,
                            double noise_2);

  /// Adequacy: the normalised point stays near the unit circle (a sinusoidal shape: the
  /// RMS of radius - 1 beyond what the noise explains under 0.05) and the two amplitudes
  /// are balanced (ratio within [0.5, 2]). Updated with every sample.
  [[nodiscard]] bool adequate() const noexcept;
  [[nodiscard]] double radius_rms_error() const noexcept { return std::sqrt(radius_err2_); }
  [[nodiscard]] double balance() const noexcept { return balance_; }

 private:
  double phi1_, phi2_, inv_det_;
  SinusoidTracker t1_, t2_;
  double radius_err2_{1.0};
  double noise_radius2_{0.0};
  double balance_{0.0};
  std::uint64_t n_{0};
  double outlier_weight_{0.0};  // of the consecutive samples off the circle
  // The revolution being collected (once the resolver gives angles): its sums, its
  // samples' weight, and its start on the unwrapped angle.
  double rev_sum_[2]{0.0, 0.0}, rev_sq_[2]{0.0, 0.0}, rev_weight_{0.0};
  std::uint64_t rev_n_{0};
  double theta_unwrapped_{0.0}, rev_start_{0.0}, last_theta_{0.0};
  bool by_revolution_{false};
  double window_weight_{0.0};  // the samples' weights so far (1: a whole window)
  static constexpr std::uint64_t kSettle = 64;     // samples before the first angle
  static constexpr double kOutlierRadius = 0.3;    // |radius - 1| beyond this: not a sinusoid's
};

}  // namespace spinroll
