// The magnetometer's delay against the gyro from the drift of the magnetometer roll
// against the raw gyro angle. With the raw gyro g = (1 + k) omega + b and its angle psi,
// the magnetometer roll minus psi is
//   e = const - (k psi + b t) / (1 + k) - d (g - b) / (1 + k),
// so a least-squares fit of e on [1, t, psi, g] gives -k / (1 + k) on psi and -d / (1 + k)
// on g. The rate must vary for d to be separable from the drift; the fit's standard error
// says whether it did (it is optimistic: the residual holds the integrated gyro noise).
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "spinroll/core/angle.hpp"
#include "spinroll/io/sensor_log.hpp"
#include "spinroll/sources/magnetometer/model.hpp"

namespace spinroll {

class DelayRegression {
 public:
  struct Fit {
    double delay_s{0};
    double sigma_s{0};
  };

  /// Starts afresh; time and angle are taken relative to this sample's.
  void reset(double t0_s, double angle0_rad) noexcept {
    *this = DelayRegression{};
    t0_ = t0_s;
    angle0_ = angle0_rad;
  }
  /// One magnetometer sample: the time, the raw gyro angle and rate at that time, and the
  /// magnetometer roll minus that angle, followed continuously across revolutions.
  void add(double t_s, double gyro_angle_rad, double gyro_rad_s, double residual_rad) noexcept {
    // Scaled regressors keep the normal equations well conditioned.
    const Eigen::Vector4d h(1.0, (t_s - t0_) / 10.0, (gyro_angle_rad - angle0_) / 1000.0,
                            gyro_rad_s / 100.0);
    normal_ += h * h.transpose();
    rhs_ += h * residual_rad;
    ee_ += residual_rad * residual_rad;
    weight_ += 1.0;
    ++n_;
  }
  /// A gap the residual cannot be followed across (its whole turns are not known after
  /// it): the samples from here on are a segment with a constant of its own. The closed
  /// segments keep what they say of the drift and the delay, their constants eliminated.
  void break_segment() noexcept {
    if (!(normal_(0, 0) > 0.0)) return;
    const double n00 = normal_(0, 0);
    const Eigen::Vector3d n10 = normal_.block<3, 1>(1, 0);
    closed_normal_ += normal_.block<3, 3>(1, 1) - n10 * n10.transpose() / n00;
    closed_rhs_ += rhs_.tail<3>() - n10 * rhs_(0) / n00;
    closed_ee_ += ee_ - rhs_(0) * rhs_(0) / n00;
    closed_weight_ += weight_ - 1.0;  // a constant of its own per segment
    normal_.setZero();
    rhs_.setZero();
    ee_ = 0.0;
    weight_ = 0.0;
    ++segments_;
  }
  /// Forgets: every sum so far counts `factor` (in (0, 1]) of what it did (an exponential
  /// window when called as the samples come).
  void decay(double factor) noexcept {
    normal_ *= factor;
    rhs_ *= factor;
    ee_ *= factor;
    weight_ *= factor;
    closed_normal_ *= factor;
    closed_rhs_ *= factor;
    closed_ee_ *= factor;
    closed_weight_ *= factor;
  }
  [[nodiscard]] std::size_t samples() const noexcept { return n_; }
  /// The segments closed by gaps so far.
  [[nodiscard]] std::size_t segments_closed() const noexcept { return segments_; }
  /// The delay and its standard error, once there are enough samples and they separate it.
  [[nodiscard]] std::optional<Fit> fit() const {
    if (n_ < 256) return std::nullopt;
    if (segments_ == 0) {
      if (!(weight_ > 8.0)) return std::nullopt;
      const Eigen::FullPivLU<Eigen::Matrix4d> lu(normal_);
      if (!lu.isInvertible()) return std::nullopt;
      const Eigen::Vector4d x = lu.solve(rhs_);
      const double var = std::max(0.0, ee_ - x.dot(rhs_)) / (weight_ - 4.0);
      const Eigen::Matrix4d cov = lu.inverse() * var;
      return make_fit(x(2), x(3), cov(3, 3));
    }
    // The closed segments with the open one, every constant eliminated.
    DelayRegression all = *this;
    all.break_segment();
    if (!(all.closed_weight_ > 8.0)) return std::nullopt;
    const Eigen::FullPivLU<Eigen::Matrix3d> lu(all.closed_normal_);
    if (!lu.isInvertible()) return std::nullopt;
    const Eigen::Vector3d x = lu.solve(all.closed_rhs_);
    const double var =
        std::max(0.0, all.closed_ee_ - x.dot(all.closed_rhs_)) / (all.closed_weight_ - 3.0);
    const Eigen::Matrix3d cov = lu.inverse() * var;
    return make_fit(x(1), x(2), cov(2, 2));
  }

 private:
  // The fit from the coefficients of psi and g and the variance of g's.
  static std::optional<Fit> make_fit(double x_psi, double x_g, double var_g) noexcept {
    const double one_plus_k = 1.0 / (1.0 + x_psi / 1000.0);  // x_psi / 1000 = -k / (1 + k)
    Fit f;
    f.delay_s = -x_g / 100.0 * one_plus_k;
    f.sigma_s = std::sqrt(std::max(0.0, var_g)) / 100.0 * one_plus_k;
    if (!std::isfinite(f.delay_s) || !std::isfinite(f.sigma_s)) return std::nullopt;
    return f;
  }

  double t0_{0}, angle0_{0};
  Eigen::Matrix4d normal_{Eigen::Matrix4d::Zero()};
  Eigen::Vector4d rhs_{Eigen::Vector4d::Zero()};
  double ee_{0};
  double weight_{0};
  std::size_t n_{0};
  // The segments closed by gaps: [t, psi, g] with their constants eliminated.
  Eigen::Matrix3d closed_normal_{Eigen::Matrix3d::Zero()};
  Eigen::Vector3d closed_rhs_{Eigen::Vector3d::Zero()};
  double closed_ee_{0}, closed_weight_{0};
  std::size_t segments_{0};
};

/// The magnetometer roll's error as the gyro sees it over short windows: in each window
/// the residual (magnetometer roll minus raw gyro angle) is fitted on [1, t, psi, g] (its
/// offset, the bias, the scale-factor error and a delay, all constant over a window) and
/// what the fit leaves is the magnetometer's own error with the gyro's noise over a window,
/// which is small. White magnetometer noise leaves the sample noise; errors the sample
/// noise does not show (a wobbling axis tilting the field into the roll, a residual
/// calibration error, vibration) leave more: the roll noise to weight the magnetometer by.
class WindowedRollNoise {
 public:
  static constexpr double kWindowS = 2.0;
  static constexpr std::size_t kMinSamples = 24;

  void add(double t_s, double gyro_angle_rad, double gyro_rad_s, double residual_rad) {
    if (n_ == 0 || t_s - t0_ > kWindowS) {
      close();
      t0_ = t_s;
      a0_ = gyro_angle_rad;
      r0_ = residual_rad;
    }
    const Eigen::Vector4d h(1.0, t_s - t0_, gyro_angle_rad - a0_, gyro_rad_s / 100.0);
    const double r = residual_rad - r0_;
    normal_ += h * h.transpose();
    rhs_ += h * r;
    ee_ += r * r;
    if (n_ > 0) {  // the lag-one products, for the residual's correlation
      rr1_ += r * r_prev_;
      hr1_ += h * r_prev_;
      h1r_ += h_prev_ * r;
      hh1_ += h * h_prev_.transpose();
    }
    h_prev_ = h;
    r_prev_ = r;
    ++n_;
  }
  /// A gap: the open window closes (the residual is not followed across it).
  void break_window() { close(); }
  /// The roll noise variance, rad^2, over the windows closed so far (and the open one).
  [[nodiscard]] std::optional<double> variance() const {
    WindowedRollNoise w = *this;
    w.close();
    if (w.dof_ < 64.0) return std::nullopt;
    return w.ss_ / w.dof_;
  }
  /// The residual's correlation between successive samples (0 for white noise), over the
  /// same windows.
  [[nodiscard]] std::optional<double> lag_one_correlation() const {
    WindowedRollNoise w = *this;
    w.close();
    if (w.dof_ < 64.0 || !(w.ss_ > 0.0)) return std::nullopt;
    return std::clamp(w.ss1_ / w.ss_, -1.0, 1.0);
  }
  /// The variance a white noise would need to weigh as much as this correlated one over
  /// many samples: var (1 + rho) / (1 - rho) for a first-order (AR(1)) noise.
  [[nodiscard]] std::optional<double> white_equivalent_variance(double max_rho = 0.999) const {
    const auto v = variance();
    const auto rho = lag_one_correlation();
    if (!v || !rho) return std::nullopt;
    const double r = std::clamp(*rho, 0.0, max_rho);
    return *v * (1.0 + r) / (1.0 - r);
  }

 private:
  void close() {
    if (n_ >= kMinSamples) {
      // Least squares with a rank-deficient window allowed (a constant rate makes t and
      // psi one regressor, and g none).
      const Eigen::CompleteOrthogonalDecomposition<Eigen::Matrix4d> cod(normal_);
      const Eigen::Vector4d x = cod.solve(rhs_);
      const double ss = std::max(0.0, ee_ - x.dot(rhs_));
      const double ss1 = rr1_ - x.dot(hr1_) - x.dot(h1r_) + x.dot(hh1_ * x);
      if (std::isfinite(ss) && std::isfinite(ss1)) {
        ss_ += ss;
        ss1_ += ss1;
        dof_ += static_cast<double>(n_) - static_cast<double>(cod.rank());
      }
    }
    normal_.setZero();
    rhs_.setZero();
    ee_ = 0.0;
    rr1_ = 0.0;
    hr1_.setZero();
    h1r_.setZero();
    hh1_.setZero();
    n_ = 0;
  }

  double t0_{0}, a0_{0}, r0_{0};
  Eigen::Matrix4d normal_{Eigen::Matrix4d::Zero()};
  Eigen::Vector4d rhs_{Eigen::Vector4d::Zero()};
  double ee_{0};
  std::size_t n_{0};
  Eigen::Vector4d h_prev_{Eigen::Vector4d::Zero()};
  double r_prev_{0};
  double rr1_{0};
  Eigen::Vector4d hr1_{Eigen::Vector4d::Zero()}, h1r_{Eigen::Vector4d::Zero()};
  Eigen::Matrix4d hh1_{Eigen::Matrix4d::Zero()};
  double ss_{0}, ss1_{0}, dof_{0};
};

/// Follows the magnetometer roll against the raw gyro angle row by row (the angle by the
/// trapezoid rule, the difference continuously across revolutions) and fits the delay.
/// With a `disturbance_fraction`, the first sample whose field strength departs that much
/// from the running mean ends the fit (a disturbed field turns the roll, and the
/// difference cannot be followed across the gap): the fit is of the clean stretch before.
class MagnetometerDrift {
 public:
  explicit MagnetometerDrift(const MagCalibration2D<double>& calibration = {},
                             double disturbance_fraction = 0.0)
      : cal_(calibration), disturbance_fraction_(disturbance_fraction) {}
  /// A disturbance ended the fit.
  [[nodiscard]] bool ended() const noexcept { return ended_; }

  struct Sample {
    double residual_rad;  ///< magnetometer roll minus the raw gyro angle, continuous
    double radius;        ///< of the calibrated sample
    bool segment_start;   ///< the first sample after a gap: the residual starts afresh
  };
  /// A gyro interval longer than this many mean intervals (and kMinGyroGapS) is a gap:
  /// the raw angle across it is not known well enough to follow the residual.
  static constexpr double kGapIntervals = 8.0;
  static constexpr double kMinGyroGapS = 0.1;
  /// The residual drifts with the gyro's errors, up to several rad/s: it is followed
  /// across a magnetometer interval up to this long (and kGapIntervals mean intervals).
  static constexpr double kMinMagGapS = 0.25;
  /// A gyro that gives the same sample this many times more in a row is stuck (a quantised
  /// gyro repeats a value a few times by chance).
  static constexpr int kStuckRepeats = 15;
  /// A magnetometer sample repeated after the gyro turned this far is stuck, rad.
  static constexpr double kStuckTurnRad = 0.1;

  /// One log row; a magnetometer sample (after the first gyro sample) gives its residual.
  std::optional<Sample> add(const io::LogRow& row) {
    using io::Channel;
    const double t = row.t_s;
    if (row.has(Channel::gyro_x)) {
      const double g = row[Channel::gyro_x];
      if (have_gyro_) {
        const double dt = t - gyro_t_;
        // A gyro that repeats its sample exactly is stuck (or clipped): its angle is no
        // measure either, and the residual after it is a segment of its own.
        repeats_ = g == gyro_ ? repeats_ + 1 : 0;
        if (repeats_ >= kStuckRepeats) gap_ = true;
        if (gyro_gap(dt)) {
          // The rate over the gap is not known: the angle goes on with the trapezoid, and
          // the residual is a segment of its own after it.
          gap_ = true;
        } else {
          gyro_dt_sum_ += dt;
          ++gyro_dt_n_;
        }
        angle_ += 0.5 * (g + gyro_) * dt;
      } else {
        first_t_ = t;
      }
      have_gyro_ = true;
      gyro_t_ = t;
      gyro_ = g;
    }
    if (ended_ || !row.has(Channel::mag_y) || !row.has(Channel::mag_z) || !have_gyro_)
      return std::nullopt;
    // A sample inside a gyro gap: the angle it would be measured against is not known.
    if (gyro_gap(t - gyro_t_) || repeats_ >= kStuckRepeats) {
      gap_ = true;
      return std::nullopt;
    }
    // A magnetometer that repeats its sample exactly (both axes) while the gyro turned is
    // stuck, or its logger repeats the last value: no measure of the roll either (a
    // quantised one at rest repeats its samples rightly).
    const double my = row[Channel::mag_y], mz = row[Channel::mag_z];
    // The gyro angle at this instant (rate held since the last gyro sample).
    const double angle = angle_ + gyro_ * (t - gyro_t_);
    const bool same = have_mag_sample_ && my == last_my_ && mz == last_mz_;
    const bool repeated = same && std::fabs(angle - last_sample_angle_) > kStuckTurnRad;
    if (!same) last_sample_angle_ = angle;
    have_mag_sample_ = true;
    last_my_ = my;
    last_mz_ = mz;
    if (repeated) {
      gap_ = true;
      return std::nullopt;
    }
    const auto m = cal_.apply(my, mz);
    const double r = std::hypot(m[0], m[1]);
    if (!(r > 0.0)) return std::nullopt;
    if (disturbance_fraction_ > 0.0) {
      ++n_;
      if (n_ > 64 && std::fabs(r - mean_r_) > disturbance_fraction_ * mean_r_) {
        ended_ = true;
        return std::nullopt;
      }
      mean_r_ += std::max(0.001, 1.0 / static_cast<double>(n_)) * (r - mean_r_);
    }
    if (have_mag_) {
      const double dt = t - mag_t_;
      if (mag_gap(dt))
        gap_ = true;
      else {
        mag_dt_sum_ += dt;
        ++mag_dt_n_;
      }
    }
    mag_t_ = t;
    double residual = wrap_pi(magnetometer_roll(m[0], m[1]) - angle);
    const bool segment_start = have_mag_ && gap_;
    const double roll = magnetometer_roll(m[0], m[1]);
    if (segment_start) {
      fit_.break_segment();
      noise_.break_window();
      ++gaps_;
    } else if (have_mag_) {
      residual = last_residual_ + wrap_pi(residual - last_residual_);
      // How far each sensor turned between the two samples (the magnetometer's as the
      // wrapped difference: meaningful while it turns well under half a turn a sample).
      const double turned = wrap_pi(roll - last_roll_);
      mag_turned_ += turned;
      mag_turned_abs_ += std::fabs(turned);
      gyro_turned_ += angle - last_angle_;
      ++turns_;
    } else {
      fit_.reset(first_t_, 0.0);
    }
    last_roll_ = roll;
    last_angle_ = angle;
    gap_ = false;
    have_mag_ = true;
    last_residual_ = residual;
    fit_.add(t, angle, gyro_, residual);
    noise_.add(t, angle, gyro_, residual);
    return Sample{residual, r, segment_start};
  }
  /// The raw gyro angle over the magnetometer's roll over the same stretches: 1 + k for a
  /// gyro in rad/s on the spin axis (57.3 (1 + k) for one in deg/s, negative for a gyro
  /// axis or magnetometer axes of the other sign); nothing while too few sample pairs, or
  /// when the magnetometer turns too far between samples to say which way.
  [[nodiscard]] std::optional<double> gyro_per_magnetometer() const noexcept {
    if (turns_ < 256 || !(std::fabs(mag_turned_) > 2.0 * kPi<double>)) return std::nullopt;
    if (!(mag_turned_abs_ / static_cast<double>(turns_) < kPi<double> / 4.0)) return std::nullopt;
    return gyro_turned_ / mag_turned_;
  }
  /// The gaps (of either sensor) the residual was not followed across.
  [[nodiscard]] std::size_t gaps() const noexcept { return gaps_; }
  [[nodiscard]] const DelayRegression& regression() const noexcept { return fit_; }
  [[nodiscard]] const WindowedRollNoise& roll_noise() const noexcept { return noise_; }

 private:
  MagCalibration2D<double> cal_;
  double disturbance_fraction_{0};
  double mean_r_{0};
  std::size_t n_{0};
  bool ended_{false};
  // The first kLearnIntervals intervals of a sensor are its mean interval's start, not gaps.
  static constexpr std::uint64_t kLearnIntervals = 4;
  [[nodiscard]] bool gyro_gap(double dt) const noexcept {
    if (gyro_dt_n_ < kLearnIntervals) return false;
    const double mean = gyro_dt_sum_ / static_cast<double>(gyro_dt_n_);
    return dt > std::max(kMinGyroGapS, kGapIntervals * mean);
  }
  [[nodiscard]] bool mag_gap(double dt) const noexcept {
    if (mag_dt_n_ < kLearnIntervals) return false;
    const double mean = mag_dt_sum_ / static_cast<double>(mag_dt_n_);
    return dt > std::max(kMinMagGapS, kGapIntervals * mean);
  }

  bool have_gyro_{false}, have_mag_{false};
  double first_t_{0}, gyro_t_{0}, gyro_{0}, angle_{0}, last_residual_{0};
  // The mean intervals of the two sensors (gaps left out) and a gap since the last sample.
  double gyro_dt_sum_{0}, mag_dt_sum_{0}, mag_t_{0};
  std::uint64_t gyro_dt_n_{0}, mag_dt_n_{0};
  bool gap_{false};
  int repeats_{0};
  bool have_mag_sample_{false};
  double last_my_{0}, last_mz_{0}, last_sample_angle_{0};
  std::size_t gaps_{0};
  // The two sensors' turning between consecutive magnetometer samples.
  double last_roll_{0}, last_angle_{0}, mag_turned_{0}, mag_turned_abs_{0}, gyro_turned_{0};
  std::uint64_t turns_{0};
  DelayRegression fit_;
  WindowedRollNoise noise_;
};

}  // namespace spinroll
