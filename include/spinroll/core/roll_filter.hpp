// The roll filter: an indirect (error-state) Kalman filter in Joseph form that
// integrates the corrected spin-axis gyro and estimates its scale-factor error and
// zero bias from roll and rate measurements (docs/model.md, eqs. (1)-(23)).
//
// Fixed sizes, no allocation, templated on the scalar: RollFilter<float> is the
// firmware build, RollFilter<double> the desktop one. Life cycle:
//   RollFilter f(settings);  f.initialise(roll, errors, gyro);
//   per gyro sample: f.predict(gyro, dt);  per correction: f.update_roll(...) / f.update(...)
// The derivation of F and Q, including the 1/(1+k) factor of the exact gyro
// correction, is in docs/filter.md.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string_view>
#include <type_traits>

#include "spinroll/core/angle.hpp"
#include "spinroll/core/diagnostics.hpp"
#include "spinroll/core/gyro_model.hpp"

namespace spinroll {

/// Noise and prior settings of the roll filter. Spectral densities are two-sided
/// continuous-time intensities; the per-sample gyro variance sigma^2 at interval dt
/// corresponds to gyro_noise_psd = sigma^2 * dt.
template <typename T>
struct RollFilterSettings {
  /// q: gyro white-noise intensity, (rad/s)^2/Hz = rad^2/s (angle random walk squared).
  T gyro_noise_psd{T(1e-6)};
  /// q_B: scale-factor random-walk intensity, 1/s.
  T scale_rw_psd{T(1e-12)};
  /// q_Omega0: zero-bias random-walk intensity, (rad/s)^2/s.
  T bias_rw_psd{T(1e-10)};
  /// Prior 1-sigma of the roll at initialisation, rad.
  T initial_roll_sigma_rad{kPi<T>};
  /// Prior 1-sigma of the scale-factor error k, dimensionless (MEMS parts: a few percent).
  T initial_scale_sigma{T(0.1)};
  /// Prior 1-sigma of the zero bias b, rad/s (MEMS parts: up to a few deg/s).
  T initial_bias_sigma_rad_s{T(0.05)};

  /// An error message when a value is out of its domain, nothing when all are valid.
  [[nodiscard]] std::optional<std::string_view> validate() const noexcept {
    if (!(gyro_noise_psd > T(0)) || !std::isfinite(gyro_noise_psd))
      return "gyro_noise_psd must be positive and finite";
    if (!(scale_rw_psd >= T(0)) || !std::isfinite(scale_rw_psd))
      return "scale_rw_psd must be non-negative and finite";
    if (!(bias_rw_psd >= T(0)) || !std::isfinite(bias_rw_psd))
      return "bias_rw_psd must be non-negative and finite";
    if (!(initial_roll_sigma_rad > T(0)) || !std::isfinite(initial_roll_sigma_rad))
      return "initial_roll_sigma_rad must be positive and finite";
    if (!(initial_scale_sigma > T(0)) || !std::isfinite(initial_scale_sigma))
      return "initial_scale_sigma must be positive and finite";
    if (!(initial_bias_sigma_rad_s > T(0)) || !std::isfinite(initial_bias_sigma_rad_s))
      return "initial_bias_sigma_rad_s must be positive and finite";
    return std::nullopt;
  }
};

/// The same settings in the scalar T.
template <typename T, typename U>
[[nodiscard]] constexpr RollFilterSettings<T> settings_as(const RollFilterSettings<U>& s) noexcept {
  RollFilterSettings<T> t;
  t.gyro_noise_psd = static_cast<T>(s.gyro_noise_psd);
  t.scale_rw_psd = static_cast<T>(s.scale_rw_psd);
  t.bias_rw_psd = static_cast<T>(s.bias_rw_psd);
  t.initial_roll_sigma_rad = static_cast<T>(s.initial_roll_sigma_rad);
  t.initial_scale_sigma = static_cast<T>(s.initial_scale_sigma);
  t.initial_bias_sigma_rad_s = static_cast<T>(s.initial_bias_sigma_rad_s);
  return t;
}

template <typename T>
class RollFilter;

/// Told of every change the filter makes to its state, after it is made: a recorder of
/// the forward pass for an offline smoother, say. Optional (RollFilter::set_observer);
/// the filter works the same without one.
template <typename T>
class RollFilterObserver {
 public:
  using Mat3 = Eigen::Matrix<T, 3, 3>;
  virtual ~RollFilterObserver() = default;
  /// A linear map of the error state: F of a prediction (its Q is in the covariance now),
  /// or diag(1, 0, 0) of restore_errors() (the roll goes on, the gyro errors start afresh).
  virtual void transition(const RollFilter<T>& filter, const Mat3& F) = 0;
  /// An accepted update: the error estimate was fed back and reset.
  virtual void updated(const RollFilter<T>& filter) = 0;
  /// initialise() or reset_roll(): the state has no link to the one before.
  virtual void restarted(const RollFilter<T>& filter) = 0;
};

template <typename T>
class RollFilter {
 public:
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  using Row3 = Eigen::Matrix<T, 1, 3>;
  using Mat3 = Eigen::Matrix<T, 3, 3>;

  /// Error-state indices (docs/model.md eq. (2)): roll error, scale-factor error, zero bias.
  static constexpr int kRoll = 0;
  static constexpr int kScale = 1;
  static constexpr int kBias = 2;

  explicit RollFilter(const RollFilterSettings<T>& settings = {}) noexcept : settings_(settings) {
    initialise(T(0), GyroErrors<T>{}, T(0));
  }

  /// Starts (or restarts) the filter at roll `roll_rad` with gyro errors `errors`
  /// and the first raw gyro sample `gyro_rad_s`; the covariance takes the priors.
  void initialise(T roll_rad, const GyroErrors<T>& errors, T gyro_rad_s) noexcept {
    roll_ = UnwrappedAngle<T>(roll_rad);
    set_errors(errors);
    last_gyro_ = gyro_rad_s;
    P_.setZero();
    P_(kRoll, kRoll) = sq(settings_.initial_roll_sigma_rad);
    P_(kScale, kScale) = sq(settings_.initial_scale_sigma);
    P_(kBias, kBias) = sq(settings_.initial_bias_sigma_rad_s);
    if (observer_ != nullptr) observer_->restarted(*this);
  }

  /// Tells `observer` (not owned; nullptr: nobody) of every change of the state from now on.
  /// A copy of the filter tells the same observer: detach it from a copy used for anything
  /// but the one run the observer follows.
  void set_observer(RollFilterObserver<T>* observer) noexcept { observer_ = observer; }

  void set_settings(const RollFilterSettings<T>& settings) noexcept { settings_ = settings; }
  [[nodiscard]] const RollFilterSettings<T>& settings() const noexcept { return settings_; }

  /// Propagates over `dt_s` to the time of the raw gyro sample `gyro_rad_s`: the roll
  /// integrates the corrected rate (trapezoid between the previous and this sample),
  /// the covariance follows eq. (15) with the exact F (eq. (9)) and Q (eq. (10)) of this
  /// step's own dt. A non-positive or non-finite dt leaves the filter unchanged.
  void predict(T gyro_rad_s, T dt_s) noexcept {
    if (!(dt_s > T(0)) || !std::isfinite(dt_s) || !std::isfinite(gyro_rad_s)) return;
    const T rate_prev = correct_rate(last_gyro_, errors_);
    const T rate_now = correct_rate(gyro_rad_s, errors_);
    propagate(T(0.5) * (rate_prev + rate_now), dt_s);
    last_gyro_ = gyro_rad_s;
  }

  /// predict() for a gyro whose sample is the mean rate over the `dt_s` since the previous
  /// one (a delta-angle output over its interval): the roll advances by exactly the
  /// corrected mean rate times dt, with no lag.
  void predict_interval_mean(T gyro_mean_rad_s, T dt_s) noexcept {
    if (!(dt_s > T(0)) || !std::isfinite(dt_s) || !std::isfinite(gyro_mean_rad_s)) return;
    propagate(correct_rate(gyro_mean_rad_s, errors_), dt_s);
    last_gyro_ = gyro_mean_rad_s;
  }

  /// The roll error at `offset_s` after the state's instant, by the corrected rate held
  /// over it: H x = d_alpha + c (omega dk + db) offset_s, the row a measurement of that
  /// instant's roll has (eq. (9) over the offset; negative for an instant before the state).
  [[nodiscard]] Row3 roll_row_at(T offset_s) const noexcept {
    const T c = c_;
    return Row3(T(1), c * rate() * offset_s, c * offset_s);
  }

  /// The row of a measurement of the corrected rate at `rate_rad_s` (the centripetal
  /// rate, docs/accelerometer.md): H x = c (omega dk + db).
  [[nodiscard]] Row3 rate_row(T rate_rad_s) const noexcept {
    const T c = c_;
    return Row3(T(0), c * rate_rad_s, c);
  }

  /// Roll measurement (magnetometer eqs. (11)-(13), optical eq. (14)): z = roll - measured,
  /// wrapped to (-pi, pi], H = [1, 0, 0], variance `variance_rad2`.
  UpdateDiagnostics<T> update_roll(T measured_roll_rad, T variance_rad2, T gate_sigma) noexcept {
    const T z = wrap_pi(roll_.wrapped() - measured_roll_rad);
    if constexpr (kCompactJoseph) {
      // Single precision: the same checks and update with H = [1, 0, 0] known (PHt is P's
      // first column), without testing H.
      UpdateDiagnostics<T> d;
      d.innovation = z;
      if (!std::isfinite(z) || !std::isfinite(variance_rad2) || !(variance_rad2 > T(0))) {
        d.status = UpdateStatus::rejected_non_finite;
        return d;
      }
      const T HPHt = P_(0, 0);
      const T S = HPHt + variance_rad2;
      d.innovation_variance = S;
      if (!(HPHt > T(0)) || !std::isfinite(S)) {
        d.status = UpdateStatus::rejected_variance;
        return d;
      }
      d.test_ratio = z * z / (gate_sigma * gate_sigma * S);
      if (gate_sigma > T(0) && !(d.test_ratio <= T(1))) {
        d.status = UpdateStatus::rejected_gate;
        return d;
      }
      return update_compact(Vec3(P_.col(0)), HPHt, S, z, variance_rad2, d);
    } else {
      return update(Row3(T(1), T(0), T(0)), z, variance_rad2, gate_sigma);
    }
  }

  /// Generic scalar update of the error state, eqs. (16)-(18) in Joseph form, followed by
  /// the feedback of eqs. (20)-(23) and the reset of the error state. `z` is the
  /// measurement residual predicted by H x (nominal minus measured).
  UpdateDiagnostics<T> update(const Row3& H, T z, T variance, T gate_sigma) noexcept {
    UpdateDiagnostics<T> d;
    d.innovation = z;
    // A roll measurement, H = [1, 0, 0], reads P's first column (the products with H's
    // zeros are exact zeros: the same numbers, fewer operations).
    const bool roll_only = H(0) == T(1) && H(1) == T(0) && H(2) == T(0);
    if (!std::isfinite(z) || !std::isfinite(variance) || !(variance > T(0)) ||
        (!roll_only && !H.allFinite())) {
      d.status = UpdateStatus::rejected_non_finite;
      return d;
    }
    const Vec3 PHt = roll_only ? Vec3(P_.col(0)) : Vec3(P_ * H.transpose());
    const T HPHt = roll_only ? P_(0, 0) : H.dot(PHt);
    const T S = HPHt + variance;
    d.innovation_variance = S;
    if (!(HPHt > T(0)) || !std::isfinite(S)) {
      d.status = UpdateStatus::rejected_variance;
      return d;
    }
    const T gate2 = gate_sigma * gate_sigma;
    d.test_ratio = z * z / (gate2 * S);
    if (gate_sigma > T(0) && !(d.test_ratio <= T(1))) {
      d.status = UpdateStatus::rejected_gate;
      return d;
    }
    if constexpr (kCompactJoseph) {
      return update_compact(PHt, HPHt, S, z, variance, d);
    }
    return update_dense(PHt / S, PHt, H, roll_only, z, variance, d);  // eq. (16): K = P H^T / S
  }

  /// F = exp(A dt) for the error dynamics d_alpha' = (omega dk + db + nu) / (1 + k):
  /// A is nilpotent, so the first-order series is exact (eq. (9), with the 1/(1+k) factor).
  [[nodiscard]] Mat3 transition(T rate_rad_s, T dt_s) const noexcept {
    const T c = c_;
    Mat3 F = Mat3::Identity();
    F(kRoll, kScale) = rate_rad_s * c * dt_s;
    F(kRoll, kBias) = c * dt_s;
    return F;
  }

  /// Q = integral of F(s) G Qc G^T F(s)^T ds over the step (eq. (10)), exact for a rate
  /// constant over the step.
  [[nodiscard]] Mat3 process_noise(T rate_rad_s, T dt_s) const noexcept {
    const T c = c_;
    const T w = rate_rad_s * c;
    const T q = settings_.gyro_noise_psd;
    const T qB = settings_.scale_rw_psd;
    const T qO = settings_.bias_rw_psd;
    const T dt2 = dt_s * dt_s;
    const T dt3 = dt2 * dt_s;
    Mat3 Q;
    const T third = T(1) / T(3);
    Q(0, 0) = c * c * q * dt_s + qB * w * w * dt3 * third + qO * c * c * dt3 * third;
    Q(0, 1) = Q(1, 0) = qB * w * dt2 / T(2);
    Q(0, 2) = Q(2, 0) = qO * c * dt2 / T(2);
    Q(1, 1) = qB * dt_s;
    Q(2, 2) = qO * dt_s;
    Q(1, 2) = Q(2, 1) = T(0);
    return Q;
  }

  // --- state -----------------------------------------------------------------
  [[nodiscard]] T roll() const noexcept { return roll_.wrapped(); }
  [[nodiscard]] const UnwrappedAngle<T>& roll_angle() const noexcept { return roll_; }
  [[nodiscard]] double roll_unwrapped() const noexcept { return roll_.unwrapped(); }
  /// Corrected spin rate of the latest gyro sample, rad/s.
  [[nodiscard]] T rate() const noexcept { return correct_rate(last_gyro_, errors_); }
  [[nodiscard]] T last_gyro() const noexcept { return last_gyro_; }
  [[nodiscard]] const GyroErrors<T>& errors() const noexcept { return errors_; }
  [[nodiscard]] const Mat3& covariance() const noexcept { return P_; }
  [[nodiscard]] T roll_sigma() const noexcept { return std::sqrt(P_(kRoll, kRoll)); }

  /// Adds `variance_rad2` to the roll's variance: what a prediction did not model (a gyro
  /// gap, over which the rate is not known). An observer sees it as a transition by the
  /// identity whose Q is in the covariance.
  void add_roll_variance(T variance_rad2) noexcept {
    if (!(variance_rad2 > T(0)) || !std::isfinite(variance_rad2)) return;
    P_(kRoll, kRoll) += variance_rad2;
    if (observer_ != nullptr) observer_->transition(*this, Mat3::Identity());
  }

  /// Replaces the roll (for a re-initialisation from an absolute reference) and its
  /// variance, decorrelating it from the gyro error states. The unwrapped roll moves
  /// by the wrapped difference, so it stays continuous.
  void reset_roll(T roll_rad, T variance_rad2) noexcept {
    roll_.add(wrap_pi(roll_rad - roll_.wrapped()));
    P_.row(kRoll).setZero();
    P_.col(kRoll).setZero();
    P_(kRoll, kRoll) = variance_rad2;
    if (observer_ != nullptr) observer_->restarted(*this);
  }

  /// Replaces the gyro error estimates and their 2x2 covariance [scale, bias],
  /// decorrelated from the roll (after the gyro was out of its range, say). The corrected
  /// rate of the latest sample stays what it was, so the roll goes on without a jump.
  void restore_errors(const GyroErrors<T>& errors,
                      const Eigen::Matrix<T, 2, 2>& covariance) noexcept {
    const T rate_now = rate();
    set_errors(errors);
    last_gyro_ = rate_now * (T(1) + errors.scale_error) + errors.bias_rad_s;
    P_.template block<1, 2>(kRoll, kScale).setZero();
    P_.template block<2, 1>(kScale, kRoll).setZero();
    P_.template block<2, 2>(kScale, kScale) = covariance;
    if (observer_ != nullptr) {
      Mat3 D = Mat3::Zero();
      D(kRoll, kRoll) = T(1);
      observer_->transition(*this, D);
    }
  }

 private:
  static constexpr T sq(T v) noexcept { return v * v; }

  /// The gyro errors, and c = 1 / (1 + k) of eq. (9) formed once for them.
  void set_errors(const GyroErrors<T>& errors) noexcept {
    errors_ = errors;
    c_ = T(1) / (T(1) + errors_.scale_error);
  }

  /// Advances the roll by `rate_mid * dt_s` and the covariance by eq. (15).
  void propagate(T rate_mid, T dt_s) noexcept {
    roll_.add(rate_mid * dt_s);
    // F P F^T + Q with F = I + row 0 [0, f1, f2] (eq. (9)): rows and columns 1, 2 of P
    // stay, row and column 0 become f P. Equal to the dense product (tested).
    // F's two entries off the identity, as transition() forms them (the whole F only for
    // an observer).
    const T c = c_;
    const T f1 = rate_mid * c * dt_s;
    const T f2 = c * dt_s;
    const T p01 = P_(0, 1) + f1 * P_(1, 1) + f2 * P_(2, 1);
    const T p02 = P_(0, 2) + f1 * P_(1, 2) + f2 * P_(2, 2);
    const T p00 = P_(0, 0) + f1 * (P_(1, 0) + p01) + f2 * (P_(2, 0) + p02);
    const Mat3 Q = process_noise(rate_mid, dt_s);
    P_(0, 0) = p00 + Q(0, 0);
    P_(0, 1) = P_(1, 0) = p01 + Q(0, 1);
    P_(0, 2) = P_(2, 0) = p02 + Q(0, 2);
    P_(1, 1) += Q(1, 1);
    P_(2, 2) += Q(2, 2);
    P_(1, 2) = P_(2, 1) = P_(1, 2) + Q(1, 2);
    if (observer_ != nullptr) observer_->transition(*this, transition(rate_mid, dt_s));
  }

  /// Single precision (the firmware) writes the Joseph update for the fixed size
  /// (update_compact); double keeps the dense products the desktop's results are made of.
  static constexpr bool kCompactJoseph = std::is_same_v<T, float>;

  /// The update from K on for single precision: eqs. (16)-(18) with one division, and the
  /// Joseph form (17) for a symmetric P on its upper triangle. With PHt = P H^T, H P = PHt^T
  /// and (I - K H) P H^T = PHt - K H P H^T, so
  ///   (I - K H) P (I - K H)^T + K R K^T = P - K PHt^T - (PHt - K HPHt) K^T + K R K^T,
  /// symmetric by construction (docs/filter.md, the Joseph update).
  UpdateDiagnostics<T> update_compact(const Vec3& PHt, T HPHt, T S, T z, T R,
                                      UpdateDiagnostics<T>& d) noexcept {
    const T inv_S = T(1) / S;
    const Vec3 K = PHt * inv_S;       // eq. (16)
    const Vec3 AHt = PHt - K * HPHt;  // (I - K H) P H^T
    const Vec3 KR = K * R;
    const Vec3 dx = K * z;  // eq. (18)
    // x * 0 is 0 for a finite x and NaN otherwise: one sum tells whether all are finite.
    T nan_unless_finite = dx(0) * T(0) + dx(1) * T(0) + dx(2) * T(0);
    T p[6];
    int n = 0;
    for (int i = 0; i < 3; ++i) {
      for (int j = i; j < 3; ++j) {
        p[n] = P_(i, j) - K(i) * PHt(j) - AHt(i) * K(j) + KR(i) * K(j);  // eq. (17)
        nan_unless_finite += p[n] * T(0);
        ++n;
      }
    }
    if (!(nan_unless_finite == T(0))) {
      d.status = UpdateStatus::rejected_non_finite;
      return d;
    }
    n = 0;
    for (int i = 0; i < 3; ++i)
      for (int j = i; j < 3; ++j) P_(i, j) = P_(j, i) = p[n++];
    return feed_back(dx, d);
  }

  /// The end of update() in double: the Joseph form (17) and its symmetrisation for the
  /// fixed size, (I - K H) P (I - K H)^T + K R K^T = A - (A H^T) K^T + K R K^T with
  /// A = (I - K H) P = P - K (P H^T)^T (P symmetric), then P = (M + M^T) / 2. For a roll
  /// measurement, H = [1, 0, 0], A H^T is A's first column, H's zeros left out. The
  /// finiteness of the nine entries and of dx told by one NaN-propagating sum.
  UpdateDiagnostics<T> update_dense(const Vec3& K, const Vec3& PHt, const Row3& H, bool roll_only,
                                    T z, T R, UpdateDiagnostics<T>& d) noexcept {
    T A[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) A[i][j] = P_(i, j) - K(i) * PHt(j);
    T M[3][3];              // eq. (17)
    const Vec3 dx = K * z;  // eq. (18)
    // x * 0 is 0 for a finite x and NaN otherwise: one sum tells whether all are finite.
    T nan_unless_finite = dx(0) * T(0) + dx(1) * T(0) + dx(2) * T(0);
    for (int i = 0; i < 3; ++i) {
      const T AHt = roll_only ? A[i][0] : A[i][0] * H(0) + A[i][1] * H(1) + A[i][2] * H(2);
      const T KR = K(i) * R;
      for (int j = 0; j < 3; ++j) {
        M[i][j] = A[i][j] - AHt * K(j) + KR * K(j);
        nan_unless_finite += M[i][j] * T(0);
      }
    }
    if (!(nan_unless_finite == T(0))) {
      d.status = UpdateStatus::rejected_non_finite;
      return d;
    }
    for (int i = 0; i < 3; ++i) {
      P_(i, i) = M[i][i];
      for (int j = i + 1; j < 3; ++j) P_(i, j) = P_(j, i) = T(0.5) * (M[i][j] + M[j][i]);
    }
    return feed_back(dx, d);
  }

  /// Feedback of an accepted update (eqs. (20)-(23)); the error state is zero again.
  UpdateDiagnostics<T> feed_back(const Vec3& dx, UpdateDiagnostics<T>& d) noexcept {
    roll_.add(-dx(kRoll));
    set_errors({errors_.scale_error + dx(kScale), errors_.bias_rad_s + dx(kBias)});
    d.status = UpdateStatus::accepted;
    if (observer_ != nullptr) observer_->updated(*this);
    return d;
  }

  RollFilterSettings<T> settings_;
  UnwrappedAngle<T> roll_;
  GyroErrors<T> errors_;
  T c_{1};  ///< 1 / (1 + errors_.scale_error)
  T last_gyro_{0};
  Mat3 P_ = Mat3::Zero();
  RollFilterObserver<T>* observer_{nullptr};
};

}  // namespace spinroll
