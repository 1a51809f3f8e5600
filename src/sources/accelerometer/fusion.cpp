#include "spinroll/sources/accelerometer/fusion.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "spinroll/sources/accelerometer/model.hpp"

namespace spinroll {
namespace {

constexpr double kStandardGravity = 9.80665;  // m/s^2: the leak's scale (any site's g is near)

}  // namespace

template <typename T>
AccelerometerFusion<T>::AccelerometerFusion(const EstimatorSettings& settings, const Tuning& tuning)
    : radius_m_(static_cast<T>(settings.geometry.accelerometer_radius_m)),
      sigma_m_s2_(static_cast<T>(tuning.acc_sigma_m_s2)),
      gyro_sigma_rad_s_(static_cast<T>(tuning.gyro_sigma_rad_s)),
      delay_s_(static_cast<T>(tuning.acc_delay_s)),
      // A delay not configured, nor measured before the run, is measured while it goes.
      measure_delay_(tuning.acc_delay_source == TuningSource::fallback) {
  typename GyroSaturationDetector<T>::Settings as;
  // The detector is unit-free.
  as.range_rad_s = static_cast<T>(settings.accelerometer.range_m_s2.value_or(0.0));
  as.noise_sigma_rad_s = sigma_m_s2_;
  saturation_ = {GyroSaturationDetector<T>(as), GyroSaturationDetector<T>(as)};
}

template <typename T>
void AccelerometerFusion<T>::gyro_step(const RollFilter<T>& filter, T dt_s) {
  // The gyro's own change (the updates' corrections of the rate are no acceleration),
  // smoothed over ~20 ms.
  const T gyro = filter.last_gyro();
  const T c = T(1) / (T(1) + filter.errors().scale_error);
  if (have_rate_dot_gyro_)
    rate_dot_ += std::min(T(1), dt_s / T(0.02)) * (c * (gyro - rate_dot_gyro_) / dt_s - rate_dot_);
  rate_dot_gyro_ = gyro;
  have_rate_dot_gyro_ = true;
}

template <typename T>
void AccelerometerFusion<T>::centripetal_rate(double acc_y, T rate, const FusionView<T>& view) {
  // Over one revolution acc_y is fitted with a0 + a1 cos psi + a2 sin psi; gravity goes
  // into the harmonic, a0 is -omega^2 r (exactly, even when psi's revolution is not quite
  // the true one). Against the filter's mean omega^2 over the same revolution that
  // measures the rate error c (omega dk + db), H = [0, c omega, c].
  // Over the revolution in double, whatever the filter's scalar.
  RollFilter<T>& filter = view.filter;
  const double r = static_cast<double>(radius_m_);
  const double k = static_cast<double>(filter.errors().scale_error);
  const double c = 1.0 / (1.0 + k);
  const Eigen::Matrix3d P = filter.covariance().template cast<double>();
  if (!rev_started_) {
    rev_started_ = true;
    rev_start_psi_ = view.psi_rad;
    sum_w2_ = sum_w_ = 0.0;
    normal_.setZero();
    rhs_.setZero();
    rev_n_ = 0;
  }
  const T psi = trig_angle<T>(view.psi_at_row());
  const Eigen::Vector3d h(1.0, static_cast<double>(std::cos(psi)),
                          static_cast<double>(std::sin(psi)));
  normal_ += h * h.transpose();
  rhs_ += h * acc_y;
  // The gyro value behind this rate: the revolution's mean rate is formed at its end
  // with the errors estimated then, so that it is what H = [0, c omega, c] describes.
  const double g =
      static_cast<double>(rate) * (1.0 + k) + static_cast<double>(filter.errors().bias_rad_s);
  sum_w2_ += g * g;
  sum_w_ += g;
  ++rev_n_;
  if (!(std::fabs(angle_minus(view.psi_rad, rev_start_psi_)) >= kTwoPi<T>)) return;
  const double n = static_cast<double>(rev_n_);
  const Eigen::Matrix3d inv = normal_.inverse();  // 3x3, well conditioned over a revolution
  const double a0 = (inv * rhs_)(0);
  const double w2_acc = -a0 / r;
  const double b = static_cast<double>(filter.errors().bias_rad_s);
  const double g_mean = sum_w_ / n;
  const double w_mean = c * (g_mean - b);
  const double w2_filter = c * c * std::max(0.0, sum_w2_ / n - 2.0 * b * g_mean + b * b);
  if (w2_acc > 0.0 && rev_n_ >= 8 && std::fabs(w_mean) > 0.0 && inv.allFinite()) {
    const double w_acc = std::copysign(std::sqrt(w2_acc), w_mean);
    const double w_filter = std::copysign(std::sqrt(w2_filter), w_mean);
    // The fitted constant's noise, and the gravity leaking in, as a rate: psi is off the
    // true revolution by the rate's error, growing as (dw / w) psi over it, so the signal
    // holds g (dw / w) psi sin psi beyond the fitted terms; 1, cos and sin being
    // orthogonal over the revolution, a0 takes its mean, -g dw / w (docs/accelerometer.md).
    const double var_w = c * c * (w_mean * w_mean * P(1, 1) + 2.0 * w_mean * P(1, 2) + P(2, 2));
    const double stretch_rad = std::sqrt(std::max(0.0, var_w)) / std::fabs(w_mean);
    const double sigma_a0 =
        std::hypot(static_cast<double>(sigma_m_s2_) * std::sqrt(std::max(inv(0, 0), 0.0)),
                   kStandardGravity * stretch_rad);
    const double sigma_w = sigma_a0 / (2.0 * std::fabs(w_acc) * r);
    // The filter's mean rate over the revolution holds the gyro's white noise, which is
    // not in the error state: its mean over the revolution's samples adds to R.
    const double gyro_sigma = static_cast<double>(gyro_sigma_rad_s_);
    const double gyro_mean_var = c * c * gyro_sigma * gyro_sigma / n;
    const typename RollFilter<T>::Row3 H = filter.rate_row(static_cast<T>(w_mean));
    const auto d =
        filter.update(H, static_cast<T>(w_filter - w_acc),
                      static_cast<T>(sigma_w * sigma_w + gyro_mean_var), view.gate_sigma);
    if (d.accepted()) ++counts_.acc_rate_updates;
  }
  rev_started_ = false;
}

template <typename T>
SourceUpdate<T> AccelerometerFusion<T>::update(const AccSample& sample, const FusionView<T>& view,
                                               RollReference& reference) {
  ++counts_.acc_samples;
  const T acc_y = static_cast<T>(sample.y), acc_z = static_cast<T>(sample.z);
  // A clipped axis is no measurement (range limits; the detectors follow every sample).
  const bool clipped_y = saturation_[0].saturated(acc_y);
  const bool clipped_z = saturation_[1].saturated(acc_z);
  if (clipped_y || clipped_z) {
    ++counts_.acc_saturated;
    return {};
  }
  // Attached with a configured radius only (docs/formats.md section 4): without it the
  // centripetal term cannot be told from gravity.
  RollFilter<T>& filter = view.filter;
  const T r = radius_m_;
  // The samples are of t - delay: the rate then (the acceleration known from the gyro).
  const T rate = filter.rate() + rate_dot_ * view.offset_s(delay_s_);
  // The scale factor before the centripetal rate's update, the covariance after it.
  const T c = T(1) / (T(1) + filter.errors().scale_error);
  const auto& P = filter.covariance();
  centripetal_rate(sample.y, rate, view);

  // Gravity roll: the rigid-body terms removed with the filter's rate, whose uncertainty
  // adds 2 |omega| r sigma_rate to the radial axis.
  const T var_rate = c * c * (rate * rate * P(1, 1) + T(2) * rate * P(1, 2) + P(2, 2));
  // The rate of this row holds the gyro sample's white noise too (not in the error state).
  const T var_rate_sample = var_rate + c * c * gyro_sigma_rad_s_ * gyro_sigma_rad_s_;
  const T sigma_centripetal =
      T(2) * std::fabs(rate) * r * std::sqrt(std::max(T(0), var_rate_sample));
  const T sigma = std::hypot(sigma_m_s2_, sigma_centripetal);
  const auto m = gravity_roll(acc_y, acc_z, rate, rate_dot_, r, sigma);
  if (!m) return {};  // gravity does not stand clear of the noise (a vertical axis, or no rate yet)
  // The rate's error is common to all samples (not noise that averages out): the gravity
  // roll waits until it moves the radial axis less than the accelerometers' own noise.
  if (T(2) * std::fabs(rate) * r * std::sqrt(std::max(T(0), var_rate)) > sigma_m_s2_) return {};
  // Gravity is the zero ("up") unless another absolute source references the roll
  // (RollReference): then the zero is measured against that source's own samples, and the
  // gravity roll is used once that has settled.
  reference.gravity_sample(
      sample.t_s,
      static_cast<double>(wrap_pi(m->roll_rad - view.roll_at(view.offset_s(delay_s_)))));
  if (reference.referenced() && measure_delay_) {
    // The gravity roll as of its stamp against the filter's roll there, which another
    // absolute source holds: -omega d_acc plus the zero, followed across the circle.
    const double res = static_cast<double>(wrap_pi(m->roll_rad - view.roll_at(view.ahead_s)));
    residual_ = have_residual_ ? residual_ + wrap_pi(res - residual_) : res;
    have_residual_ = true;
    if (const auto e =
            delay_tracker_.add(sample.t_s, static_cast<double>(filter.rate()), residual_)) {
      delay_s_ = static_cast<T>(e->delay_s);
      delay_measured_ = true;
      ++counts_.acc_delay_refinements;
    }
  }
  const std::optional<double> zero = reference.gravity_zero();
  if (!zero) return {};
  const auto d = view.delayed_roll_update(wrap_pi(m->roll_rad + static_cast<T>(*zero)),
                                          m->variance_rad2, delay_s_);
  if (d.accepted()) {
    ++counts_.acc_accepted;
    return {std::nullopt, true};
  }
  ++counts_.acc_rejected;
  return {};
}

template <typename T>
void AccelerometerFusion<T>::report(Tuning& tuning) const {
  if (!delay_measured_) return;
  tuning.acc_delay_s = static_cast<double>(delay_s_);
  tuning.acc_delay_source = TuningSource::measured;
}

template class AccelerometerFusion<float>;
template class AccelerometerFusion<double>;

}  // namespace spinroll
