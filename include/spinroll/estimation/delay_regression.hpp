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
  /// Forgets: every sum so far counts `factor` (in (0, 1]) of what it did (an exponential
  /// window when called as the samples come).
  void decay(double factor) noexcept {
    normal_ *= factor;
    rhs_ *= factor;
    ee_ *= factor;
    weight_ *= factor;
  }
  [[nodiscard]] std::size_t samples() const noexcept { return n_; }

  /// The delay and its standard error, once there are enough samples and they separate it.
  [[nodiscard]] std::optional<Fit> fit() const {
    if (n_ < 256 || !(weight_ > 8.0)) return std::nullopt;
    const Eigen::FullPivLU<Eigen::Matrix4d> lu(normal_);
    if (!lu.isInvertible()) return std::nullopt;
    const Eigen::Vector4d x = lu.solve(rhs_);
    const double var = std::max(0.0, ee_ - x.dot(rhs_)) / (weight_ - 4.0);
    const Eigen::Matrix4d cov = lu.inverse() * var;
    const double one_plus_k = 1.0 / (1.0 + x(2) / 1000.0);  // x(2) / 1000 = -k / (1 + k)
    Fit f;
    f.delay_s = -x(3) / 100.0 * one_plus_k;
    f.sigma_s = std::sqrt(std::max(0.0, cov(3, 3))) / 100.0 * one_plus_k;
    if (!std::isfinite(f.delay_s) || !std::isfinite(f.sigma_s)) return std::nullopt;
    return f;
  }

 private:
  double t0_{0}, angle0_{0};
  Eigen::Matrix4d normal_{Eigen::Matrix4d::Zero()};
  Eigen::Vector4d rhs_{Eigen::Vector4d::Zero()};
  double ee_{0};
  double weight_{0};
  std::size_t n_{0};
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
  };
  /// One log row; a magnetometer sample (after the first gyro sample) gives its residual.
  std::optional<Sample> add(const io::LogRow& row) {
    using io::Channel;
    const double t = row.t_s;
    if (row.has(Channel::gyro_x)) {
      const double g = row[Channel::gyro_x];
      if (have_gyro_)
        angle_ += 0.5 * (g + gyro_) * (t - gyro_t_);
      else
        first_t_ = t;
      have_gyro_ = true;
      gyro_t_ = t;
      gyro_ = g;
    }
    if (ended_ || !row.has(Channel::mag_y) || !row.has(Channel::mag_z) || !have_gyro_)
      return std::nullopt;
    const auto m = cal_.apply(row[Channel::mag_y], row[Channel::mag_z]);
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
    // The gyro angle at this instant (rate held since the last gyro sample).
    const double angle = angle_ + gyro_ * (t - gyro_t_);
    double residual = wrap_pi(magnetometer_roll(m[0], m[1]) - angle);
    if (have_mag_)
      residual = last_residual_ + wrap_pi(residual - last_residual_);
    else
      fit_.reset(first_t_, 0.0);
    have_mag_ = true;
    last_residual_ = residual;
    fit_.add(t, angle, gyro_, residual);
    noise_.add(t, angle, gyro_, residual);
    return Sample{residual, r};
  }
  [[nodiscard]] const DelayRegression& regression() const noexcept { return fit_; }
  [[nodiscard]] const WindowedRollNoise& roll_noise() const noexcept { return noise_; }

 private:
  MagCalibration2D<double> cal_;
  double disturbance_fraction_{0};
  double mean_r_{0};
  std::size_t n_{0};
  bool ended_{false};
  bool have_gyro_{false}, have_mag_{false};
  double first_t_{0}, gyro_t_{0}, gyro_{0}, angle_{0}, last_residual_{0};
  DelayRegression fit_;
  WindowedRollNoise noise_;
};

}  // namespace spinroll
