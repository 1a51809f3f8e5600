// The estimator's real-time part, one call per sample: the filter core driven by the gyro,
// corrected by the magnetometer (fixed calibration) and the optical resolver, with the
// gyro saturation hold, the chi-square gate and the re-acquisition after a lost lock.
// Templated on the scalar T (float on a board, double for analysis) and the time stamp type
// Time (MicrosecondStamp on a board, double seconds on the desktop); fixed size, no
// allocation, no exceptions, no I/O. The firmware's C API (firmware/include/spinroll_fw.h)
// is a thin layer over RealtimeEstimator<float, MicrosecondStamp>.
//
// Each step is the desktop estimator's (RollEstimator, which is built from the same
// pieces: core/measurements.hpp, realtime_core.hpp, the sources' headers); what the desktop adds
// runs over many samples or needs memory: the noise survey and the magnetometer's calibration fit
// before filtering, the calibration's refinement and re-calibration, and the delays' measurement
// (docs/firmware.md).
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>
#include <type_traits>

#include "spinroll/core/angle.hpp"
#include "spinroll/core/diagnostics.hpp"
#include "spinroll/core/roll_filter.hpp"
#include "spinroll/estimation/realtime_core.hpp"
#include "spinroll/sources/accelerometer/model.hpp"
#include "spinroll/sources/gyro/saturation.hpp"
#include "spinroll/sources/magnetometer/model.hpp"
#include "spinroll/sources/optical/model.hpp"

namespace spinroll {

template <typename T>
struct RealtimeSettings {
  RollFilterSettings<T> filter{};
  /// Prior estimates of the gyro errors (their sigmas are in `filter`).
  GyroErrors<T> initial_errors{};
  /// A gyro sample is the mean rate over the interval since the previous one.
  bool interval_mean{false};
  /// The gyro's own delay, s: the state is of this much before each gyro sample's stamp.
  T gyro_delay_s{0};
  /// Saturation detection and the held rate while saturated.
  T gyro_range_rad_s{0};  ///< 0: none configured
  bool detect_saturation{true};
  T gyro_sigma_rad_s{T(0.01)};  ///< per-sample noise (flat tops must stand clear of it)
  bool saturated_rate_rw_configured{false};
  T saturated_rate_rw{0};

  bool magnetometer{true};
  typename MagnetometerSource<T>::Settings mag{};
  T mag_delay_s{0};

  bool optical{true};
  /// automatic: the resolver while its adequacy test holds, the events otherwise;
  /// resolver: the resolver whether or not the test holds; events: the events alone.
  enum class OpticalMode : std::uint8_t { automatic, events, resolver };
  OpticalMode optical_mode{OpticalMode::automatic};
  /// The events' largest distance of a peak from its prediction, rad (optical.max_offset_rad).
  T event_max_offset_rad{T(0.6)};
  T light_sigma[2]{T(0), T(0)};
  T light_sensor_angle_rad[2]{T(0), kPi<T> / T(2)};
  bool light_source_configured{false};
  T light_source_rad{0};
  T light_delay_s{0};

  /// Two transverse accelerometers at `acc_radius_m` from the spin axis (docs/accelerometer.md):
  /// the gravity roll and the centripetal rate. Used only with a radius.
  bool accelerometers{false};
  T acc_radius_m{0};
  T acc_sigma_m_s2{T(0.05)};  ///< per-axis white noise
  T acc_delay_s{0};
  T acc_range_m_s2{0};  ///< 0: none configured (flat tops only)

  /// Chi-square gate in standard deviations (0: off) and the re-acquisition time, s.
  T gate_sigma{5};
  T reacquire_after_s{1};
};

/// Bits of RealtimeEstimator::take_sources(), as the estimate's `sources` column
/// (docs/formats.md section 3).
enum RealtimeSourceBits : std::uint8_t {
  kRealtimeMagnetometer = 1,
  kRealtimeOptical = 2,
  kRealtimeAccelerometer = 4,
  kRealtimeGyroSaturated = 8,
};

/// `kEvents` and `kAccelerometers`: whether the optical events and the accelerometers are
/// built in at all (a board short of flash leaves them out: their settings are then ignored).
template <typename T, typename Time, bool kEvents = true, bool kAccelerometers = true>
class RealtimeEstimator {
 public:
  struct Estimate {
    T roll_rad{0};  ///< at the last gyro sample's stamp, wrapped to (-pi, pi]
    T roll_sigma_rad{0};
    std::int64_t revolutions{0};  ///< whole turns of the continuous roll
    T rate_rad_s{0};
    T bias_rad_s{0};
    T scale_error{0};
    T bias_sigma_rad_s{0};
    T scale_error_sigma{0};
  };

  // Cold (optimised for size): once at start-up.
  [[gnu::cold]] explicit RealtimeEstimator(const RealtimeSettings<T>& s) noexcept
      : s_(s),
        filter_(s.filter),
        mag_(s.mag),
        resolver_(s.light_sensor_angle_rad[0], s.light_sensor_angle_rad[1]),
        hold_(hold_settings(s)) {
    if (s.light_source_configured) source_rad_ = s.light_source_rad;
    OpticalSettings os;
    os.max_offset_rad = static_cast<double>(s.event_max_offset_rad);
    for (int i = 0; i < 2; ++i) detectors_[i] = Detector(os, s.light_sigma[i]);
    events_ = kEvents && s.optical && s.optical_mode != RealtimeSettings<T>::OpticalMode::resolver;
    acc_ = kAccelerometers && s.accelerometers && s.acc_radius_m > T(0);
    typename GyroSaturationDetector<T>::Settings as;
    as.range_rad_s = s.acc_range_m_s2;  // the detector is unit-free
    as.noise_sigma_rad_s = s.acc_sigma_m_s2;
    acc_clip_[0] = acc_clip_[1] = GyroSaturationDetector<T>(as);
  }

  /// A gyro sample at `t`: the state moves to it.
  void gyro(Time t, T gyro_rad_s) noexcept {
    if (accelerometers() && rate_dot_pending_) rate_dot_update();
    if (!started_) {
      filter_.initialise(T(0), s_.initial_errors, gyro_rad_s);
      if (pending_mag_) filter_.reset_roll(pending_mag_->roll_rad, pending_mag_->variance_rad2);
      started_ = true;
    } else {
      const T dt = elapsed_s<T>(t, last_t_);
      bool saturated = false;
      const T input = hold_.input(filter_, t, gyro_rad_s, dt, saturated);
      // The gyro-only roll the events are located on moves with the prediction alone.
      const bool track_psi = events() || accelerometers();
      EventAngle<T> before{};
      if (track_psi) before = unwrapped_roll();
      if (s_.interval_mean && !saturated)
        filter_.predict_interval_mean(input, dt);
      else
        filter_.predict(input, dt);
      if (track_psi) psi_ = angle_plus(psi_, angle_minus(unwrapped_roll(), before));
      if (saturated) sources_ |= kRealtimeGyroSaturated;
      // The rate's derivative for the accelerometers, once this instant's corrections are in.
      if (accelerometers() && dt > T(0)) {
        rate_dot_pending_ = true;
        rate_dot_dt_ = dt;
      }
    }
    last_t_ = t;
    ahead_s_ = s_.gyro_delay_s;
  }

  /// A magnetometer sample (raw transverse components) at `t`, at or after the last gyro
  /// sample's. The update's diagnostics (status `skipped` when none was attempted).
  UpdateDiagnostics<T> magnetometer(Time t, T mag_y, T mag_z) noexcept {
    UpdateDiagnostics<T> d;
    if (!s_.magnetometer) return d;
    if (accelerometers() && rate_dot_pending_ && !same_instant(t, last_t_)) rate_dot_update();
    if (!started_) {
      // Before the first gyro sample only an absolute roll can be kept for the start.
      const auto m = mag_.measure(mag_y, mag_z);
      if (m.status == MagSampleStatus::ok) pending_mag_ = m.measurement;
      return d;
    }
    set_ahead(t);
    const auto sample = mag_.measure(mag_y, mag_z);
    if (sample.status != MagSampleStatus::ok) {
      // A weak or disturbed field: the gyro, with the latest bias and scale factor,
      // carries the roll until the field is steady again.
      reacquisition_.clear();
      return d;
    }
    RollMeasurement<T> m = sample.measurement;
    m.roll_rad = wrap_pi(m.roll_rad);
    if (accelerometers())
      align_accelerometers(t, wrap_pi(m.roll_rad - filter_.rate() * (ahead_s_ - s_.mag_delay_s)));
    d = delayed_roll_update(filter_, ahead_s_ - s_.mag_delay_s, m.roll_rad,
                            m.variance_rad2 * correlation_.scale(), s_.gate_sigma);
    if (std::isfinite(d.innovation) && d.innovation_variance > T(0)) correlation_.add(d);
    if (d.accepted()) {
      sources_ |= kRealtimeMagnetometer;
      absolute_set_by_source_ = true;
      reacquisition_.clear();
      return d;
    }
    if (d.status != UpdateStatus::rejected_gate || !(s_.reacquire_after_s > T(0))) return d;
    if (reacquisition_.rejected(t, d.innovation, m.variance_rad2, s_.reacquire_after_s))
      filter_.reset_roll(wrap_pi(m.roll_rad - filter_.rate() * (ahead_s_ - s_.mag_delay_s)),
                         m.variance_rad2);
    return d;
  }

  /// A pair of light samples (light_1, light_2) at `t`, at or after the last gyro sample's
  /// (NaN for a sensor not sampled): the resolver's roll, once its trackers have settled and
  /// while its adequacy test holds, else the events' (a peak located when its window closes;
  /// docs/model.md section 3.4), as `optical_mode` says. The diagnostics of the last update.
  UpdateDiagnostics<T> light(Time t, T light_1, T light_2) noexcept {
    UpdateDiagnostics<T> d;
    if (!s_.optical || !started_) return d;
    if (accelerometers() && rate_dot_pending_ && !same_instant(t, last_t_)) rate_dot_update();
    set_ahead(t);
    // The resolver weighs a sample by the interval since the previous light sample.
    const T dt = have_light_t_ ? elapsed_s<T>(t, last_light_t_) : T(0);
    last_light_t_ = t;
    have_light_t_ = true;
    using Mode = typename RealtimeSettings<T>::OpticalMode;
    bool resolver_used = false;
    if (s_.optical_mode != Mode::events && std::isfinite(light_1) && std::isfinite(light_2)) {
      resolver_used = resolver(light_1, light_2, dt, d);
    }
    if (!events()) return d;
    // The event detectors follow the signals all the time, so that they are ready when the
    // resolver fails its adequacy test; they locate the peaks on the gyro-only roll at the
    // sample's stamp.
    const EventAngle<T> psi = ahead_s_ == T(0) ? psi_ : angle_plus(psi_, filter_.rate() * ahead_s_);
    for (int i = 0; i < 2; ++i) {
      const T light = i == 0 ? light_1 : light_2;
      if (!std::isfinite(light)) continue;
      const auto event = detectors_[i].add(psi, light);
      if (!event || event->status != OpticalEventStatus::valid) continue;
      if (!resolver_used) d = apply_event(i, *event);
    }
    return d;
  }

  /// The estimate at the last gyro sample's stamp (the state brought to it over the gyro's
  /// delay).
  [[nodiscard]] Estimate estimate() const noexcept {
    Estimate e;
    const auto& errors = filter_.errors();
    const auto& P = filter_.covariance();
    e.rate_rad_s = filter_.rate();
    e.bias_rad_s = errors.bias_rad_s;
    e.scale_error = errors.scale_error;
    e.bias_sigma_rad_s = std::sqrt(std::max(P(2, 2), T(0)));
    e.scale_error_sigma = std::sqrt(std::max(P(1, 1), T(0)));
    UnwrappedAngle<T> roll = filter_.roll_angle();
    if (s_.gyro_delay_s != T(0)) {
      roll.add(filter_.rate() * s_.gyro_delay_s);
      const auto H = filter_.roll_row_at(s_.gyro_delay_s);
      e.roll_sigma_rad = std::sqrt(H * P * H.transpose());
    } else {
      e.roll_sigma_rad = filter_.roll_sigma();
    }
    e.roll_rad = roll.wrapped();
    e.revolutions = roll.revolutions();
    return e;
  }

  /// The sources (RealtimeSourceBits) since the previous call, and clears them.
  [[nodiscard]] std::uint8_t take_sources() noexcept {
    const std::uint8_t s = sources_;
    sources_ = 0;
    return s;
  }

  [[nodiscard]] const RollFilter<T>& filter() const noexcept { return filter_; }
  [[nodiscard]] bool started() const noexcept { return started_; }

 private:
  static constexpr T kResolverWindowS = T(5);
  static constexpr T kResolverWindowRevs = T(100);

  static typename SaturationHold<T, Time>::Settings hold_settings(
      const RealtimeSettings<T>& s) noexcept {
    typename SaturationHold<T, Time>::Settings hs;
    hs.detector.range_rad_s = s.gyro_range_rad_s;
    hs.detector.detect_flat_tops = s.detect_saturation;
    hs.detector.noise_sigma_rad_s = s.gyro_sigma_rad_s;
    hs.filter = s.filter;
    hs.rate_rw_configured = s.saturated_rate_rw_configured;
    hs.rate_rw = s.saturated_rate_rw;
    return hs;
  }

  /// The resolver's sample; true when its roll was used (d: its update).
  bool resolver(T light_1, T light_2, T dt, UpdateDiagnostics<T>& d) noexcept {
    // Offsets and amplitudes average over 100 revolutions, 5 s at least.
    const T rate = std::fabs(filter_.rate());
    const T window_s = std::max(
        kResolverWindowS, rate > T(0) ? kResolverWindowRevs * kTwoPi<T> / rate : kResolverWindowS);
    const T weight = std::clamp(dt / window_s, T(1e-6), T(1));
    const auto r = resolver_.add(light_1, light_2, weight, s_.light_sigma[0], s_.light_sigma[1]);
    if (!r ||
        !(resolver_.adequate() || s_.optical_mode == RealtimeSettings<T>::OpticalMode::resolver))
      return false;
    const T offset = ahead_s_ - s_.light_delay_s;
    // The first resolver sample keeps the roll where it is (a standard angle), unless the
    // source angle is configured.
    if (!optical_source_rad_)
      optical_source_rad_ =
          source_rad_ ? *source_rad_ : wrap_pi(roll_at(filter_, offset) - r->theta);
    if (accelerometers())
      align_accelerometers(last_light_t_,
                           wrap_pi(r->theta + *optical_source_rad_ - filter_.rate() * offset));
    d = delayed_roll_update(filter_, offset, wrap_pi(r->theta + *optical_source_rad_), r->variance,
                            s_.gate_sigma);
    if (d.accepted()) {
      sources_ |= kRealtimeOptical;
      absolute_set_by_source_ = true;
    }
    return true;
  }

  /// A valid peak of sensor `k`: eq. (26), the comparison with the standard angle taken back
  /// from the peak's time to the state's instant (OpticalFusion::apply_event).
  [[gnu::noinline, gnu::cold]] UpdateDiagnostics<T> apply_event(
      int k, const typename BasicOpticalEventDetector<T>::Event& event) noexcept {
    // A light sensor's delay d: the peak was seen d after it happened, when the roll had
    // moved on by rate d. The corrections applied so far: the filter's roll is psi plus
    // these (in float a wrapped sum: only the roll modulo a turn is compared).
    const T d_optical = s_.light_delay_s;
    T roll_at_peak;
    if constexpr (std::is_same_v<EventAngle<T>, T>) {
      const T corrections = unwrapped_roll() - psi_;
      roll_at_peak = event.psi_peak - filter_.rate() * d_optical + corrections;
    } else {
      const T corrections = wrap_pi(angle_minus(unwrapped_roll(), psi_));
      roll_at_peak = wrap_pi(event.psi_peak.wrapped() - filter_.rate() * d_optical + corrections);
    }
    // All sensors see one source: sensor k peaks where roll + phi_k = source angle. With no
    // configured source angle the first peak of any sensor fixes it (the paper's standard
    // angle), and that first event is itself a measurement with zero innovation.
    const T phi = s_.light_sensor_angle_rad[k];
    if (!optical_source_rad_) optical_source_rad_ = source_rad_ ? *source_rad_ : roll_at_peak + phi;
    const T standard = *optical_source_rad_ - phi;
    // The roll error at the peak, taken back from the state's instant (eq. (25)).
    const T rate = filter_.rate();
    const T since_s = (rate != T(0) ? angle_minus(psi_, event.psi_peak) / rate : T(0)) + d_optical;
    const T c = T(1) / (T(1) + filter_.errors().scale_error);
    const T z = wrap_pi(roll_at_peak - standard);
    // The gyro noise between the peak and the state is not in the error state: add it to R.
    const T R = event.variance + s_.filter.gyro_noise_psd * c * c * std::fabs(since_s);
    const auto d = filter_.update(filter_.roll_row_at(-since_s), z, R, s_.gate_sigma);
    if (d.accepted()) {
      sources_ |= kRealtimeOptical;
      absolute_set_by_source_ = true;
    }
    return d;
  }

  /// The rate's derivative for the accelerometers' tangential term: the gyro's own change
  /// (the updates' corrections of the rate are no acceleration), smoothed over 20 ms, formed
  /// after the corrections of the gyro sample's instant.
  // Out of line: called from every kind of sample, once per gyro sample.
  [[gnu::noinline]] void rate_dot_update() noexcept {
    rate_dot_pending_ = false;
    const T dt = rate_dot_dt_;
    const T gyro = filter_.last_gyro();
    const T c = T(1) / (T(1) + filter_.errors().scale_error);
    if (have_rate_dot_gyro_)
      rate_dot_ += std::min(T(1), dt / T(0.02)) * (c * (gyro - rate_dot_gyro_) / dt - rate_dot_);
    rate_dot_gyro_ = gyro;
    have_rate_dot_gyro_ = true;
  }

  /// The accelerometers' zero against another absolute source's roll `measured_roll_rad` at
  /// `t` (docs/accelerometer.md): zero = (measured - filter) - (gravity - filter), the latter
  /// from the latest accelerometer sample, averaged on the circle over 30 s.
  [[gnu::noinline]] void align_accelerometers(Time t, T measured_roll_rad) noexcept {
    if (!have_acc_minus_ || !(elapsed_s<T>(t, acc_minus_t_) < kAccRecentS)) return;
    const T d = wrap_pi(wrap_pi(measured_roll_rad - filter_.roll()) - acc_minus_filter_);
    ++acc_zero_n_;
    const T w = std::max(std::min(T(1), elapsed_s<T>(t, acc_zero_last_t_) / kAccZeroWindowS),
                         T(1) / static_cast<T>(acc_zero_n_));
    acc_zero_last_t_ = t;
    T sin_d, cos_d;
    sincos_of(d, sin_d, cos_d);
    acc_zero_sin_ += w * (sin_d - acc_zero_sin_);
    acc_zero_cos_ += w * (cos_d - acc_zero_cos_);
    acc_zero_rad_ = atan2_of(acc_zero_sin_, acc_zero_cos_);
  }

  /// The centripetal rate (docs/accelerometer.md): over one revolution of psi acc_y is fitted
  /// with a0 + a1 cos psi + a2 sin psi; a0 = -omega^2 r measures the rate error against the
  /// filter's mean omega^2 over the same revolution, H = [0, c omega, c].
  void centripetal_rate(T acc_y, T rate, T c) noexcept {
    if (!acc_rev_started_) {
      acc_rev_started_ = true;
      acc_rev_start_psi_ = psi_;
      acc_sum_w2_ = acc_sum_w_ = T(0);
      acc_normal_.setZero();
      acc_rhs_.setZero();
      acc_rev_n_ = 0;
    }
    const EventAngle<T> psi = ahead_s_ == T(0) ? psi_ : angle_plus(psi_, filter_.rate() * ahead_s_);
    T angle;
    if constexpr (std::is_same_v<EventAngle<T>, T>)
      angle = psi;
    else
      angle = psi.wrapped();
    T sin_psi, cos_psi;
    sincos_of(angle, sin_psi, cos_psi);
    const Eigen::Matrix<T, 3, 1> h(T(1), cos_psi, sin_psi);
    acc_normal_ += h * h.transpose();
    acc_rhs_ += h * acc_y;
    // The gyro value behind this rate: the revolution's mean rate is formed at its end with
    // the errors estimated then, so that it is what H = [0, c omega, c] describes.
    const T g = rate * (T(1) + filter_.errors().scale_error) + filter_.errors().bias_rad_s;
    acc_sum_w2_ += g * g;
    acc_sum_w_ += g;
    ++acc_rev_n_;
    if (std::fabs(angle_minus(psi_, acc_rev_start_psi_)) >= kTwoPi<T>) centripetal_revolution(c);
  }

  /// The end of centripetal_rate()'s revolution: the fit and the rate update. Cold (optimised
  /// for size): once a revolution.
  [[gnu::noinline, gnu::cold]] void centripetal_revolution(T c) noexcept {
    const auto& P = filter_.covariance();
    const T r = s_.acc_radius_m;
    const T n = static_cast<T>(acc_rev_n_);
    const Eigen::Matrix<T, 3, 3> inv = acc_normal_.inverse();  // 3x3, well conditioned
    const T a0 = (inv * acc_rhs_)(0);
    const T w2_acc = -a0 / r;
    const T b = filter_.errors().bias_rad_s;
    const T g_mean = acc_sum_w_ / n;
    const T w_mean = c * (g_mean - b);
    const T w2_filter = c * c * std::max(T(0), acc_sum_w2_ / n - T(2) * b * g_mean + b * b);
    if (w2_acc > T(0) && acc_rev_n_ >= 8 && std::fabs(w_mean) > T(0) && inv.allFinite()) {
      const T w_acc = std::copysign(std::sqrt(w2_acc), w_mean);
      const T w_filter = std::copysign(std::sqrt(w2_filter), w_mean);
      // The fitted constant's noise, and the gravity leaking in through psi's error over the
      // revolution, as a rate (docs/accelerometer.md).
      const T var_w = c * c * (w_mean * w_mean * P(1, 1) + T(2) * w_mean * P(1, 2) + P(2, 2));
      const T stretch_rad = std::sqrt(std::max(T(0), var_w)) / std::fabs(w_mean);
      const T sigma_a0 = std::hypot(s_.acc_sigma_m_s2 * std::sqrt(std::max(inv(0, 0), T(0))),
                                    kStandardGravity * stretch_rad);
      const T sigma_w = sigma_a0 / (T(2) * std::fabs(w_acc) * r);
      // The filter's mean rate over the revolution holds the gyro's white noise.
      const T gyro_mean_var = c * c * s_.gyro_sigma_rad_s * s_.gyro_sigma_rad_s / n;
      const typename RollFilter<T>::Row3 H = filter_.rate_row(w_mean);
      (void)filter_.update(H, w_filter - w_acc, sigma_w * sigma_w + gyro_mean_var, s_.gate_sigma);
    }
    acc_rev_started_ = false;
  }

  static constexpr T kStandardGravity = T(9.80665);  // m/s^2: the leak's scale
  static constexpr T kAccZeroWindowS = T(30);
  static constexpr std::uint64_t kAccZeroSettleSamples = 500;
  static constexpr T kAccRecentS = T(0.01);

 public:
  /// A pair of transverse accelerometer samples (acc_y, acc_z, m/s^2) at `t`, at or after the
  /// last gyro sample's: the centripetal rate once a revolution, and the gravity roll
  /// (referenced to "up", or to the magnetometer's or light source's zero once aligned with
  /// it). The diagnostics of the gravity roll's update (skipped when none was attempted).
  UpdateDiagnostics<T> accelerometer(Time t, T acc_y, T acc_z) noexcept {
    UpdateDiagnostics<T> d;
    if (!accelerometers() || !started_) return d;
    if (accelerometers() && rate_dot_pending_) rate_dot_update();
    set_ahead(t);
    // A clipped axis is no measurement (the detectors follow every sample).
    const bool clipped_y = acc_clip_[0].saturated(acc_y);
    const bool clipped_z = acc_clip_[1].saturated(acc_z);
    if (clipped_y || clipped_z) return d;
    const T r = s_.acc_radius_m;
    const T offset = ahead_s_ - s_.acc_delay_s;
    // The samples are of t - delay: the rate then (the acceleration known from the gyro).
    const T rate = filter_.rate() + rate_dot_ * offset;
    const T c = T(1) / (T(1) + filter_.errors().scale_error);
    const auto& P = filter_.covariance();
    centripetal_rate(acc_y, rate, c);
    // Gravity roll: the rigid-body terms removed with the filter's rate, whose uncertainty
    // adds 2 |omega| r sigma_rate to the radial axis (and the gyro sample's white noise).
    const T var_rate = c * c * (rate * rate * P(1, 1) + T(2) * rate * P(1, 2) + P(2, 2));
    const T var_rate_sample = var_rate + c * c * s_.gyro_sigma_rad_s * s_.gyro_sigma_rad_s;
    const T sigma_centripetal =
        T(2) * std::fabs(rate) * r * std::sqrt(std::max(T(0), var_rate_sample));
    const T sigma = std::hypot(s_.acc_sigma_m_s2, sigma_centripetal);
    const auto m = gravity_roll(acc_y, acc_z, rate, rate_dot_, r, sigma);
    if (!m) return d;  // gravity does not stand clear of the noise
    // The rate's error is common to all samples: the gravity roll waits until it moves the
    // radial axis less than the accelerometers' own noise.
    if (T(2) * std::fabs(rate) * r * std::sqrt(std::max(T(0), var_rate)) > s_.acc_sigma_m_s2)
      return d;
    // Gravity is the zero ("up") unless another absolute source references the roll: then
    // the zero is measured against that source's samples (align_accelerometers) and the
    // gravity roll is used once that has settled.
    acc_minus_filter_ = wrap_pi(m->roll_rad - roll_at(filter_, offset));
    acc_minus_t_ = t;
    have_acc_minus_ = true;
    if (absolute_set_by_source_) {
      if (acc_zero_n_ < kAccZeroSettleSamples) return d;
    } else if (!acc_zero_rad_) {
      acc_zero_rad_ = T(0);
    }
    d = delayed_roll_update(filter_, offset, wrap_pi(m->roll_rad + *acc_zero_rad_),
                            m->variance_rad2, s_.gate_sigma);
    if (d.accepted()) sources_ |= kRealtimeAccelerometer;
    return d;
  }

 private:
  [[nodiscard]] bool events() const noexcept { return kEvents && events_; }
  [[nodiscard]] bool accelerometers() const noexcept { return kAccelerometers && acc_; }
  [[nodiscard]] static bool same_instant(double a, double b) noexcept { return a == b; }
  [[nodiscard]] static bool same_instant(MicrosecondStamp a, MicrosecondStamp b) noexcept {
    return a.us == b.us;
  }

  /// The filter's roll as the events' angle: the desktop's unwrapped double, or the
  /// revolutions and the wrapped part.
  [[nodiscard]] EventAngle<T> unwrapped_roll() const noexcept {
    if constexpr (std::is_same_v<EventAngle<T>, T>)
      return filter_.roll_unwrapped();
    else
      return filter_.roll_angle();
  }

  /// How far a correction at `t` lies after the state's instant.
  void set_ahead(Time t) noexcept { ahead_s_ = elapsed_s<T>(t, last_t_) + s_.gyro_delay_s; }

  RealtimeSettings<T> s_;
  RollFilter<T> filter_;
  MagnetometerSource<T> mag_;
  BasicOpticalResolver<T> resolver_;
  using Detector = BasicOpticalEventDetector<T>;
  Detector detectors_[2]{};
  EventAngle<T> psi_{};  // the roll propagated by the gyro alone (no corrections)
  bool events_{false};
  // accelerometers: the rate's derivative, the clipping detectors, the zero against another
  // absolute source, the centripetal rate's sums over one revolution of psi
  bool acc_{false}, rate_dot_pending_{false}, have_rate_dot_gyro_{false};
  T rate_dot_dt_{0}, rate_dot_gyro_{0}, rate_dot_{0};
  GyroSaturationDetector<T> acc_clip_[2]{};
  bool absolute_set_by_source_{false}, have_acc_minus_{false};
  std::optional<T> acc_zero_rad_;
  T acc_zero_sin_{0}, acc_zero_cos_{0}, acc_minus_filter_{0};
  Time acc_zero_last_t_{}, acc_minus_t_{};
  std::uint64_t acc_zero_n_{0};
  bool acc_rev_started_{false};
  EventAngle<T> acc_rev_start_psi_{};
  T acc_sum_w2_{0}, acc_sum_w_{0};
  Eigen::Matrix<T, 3, 3> acc_normal_{Eigen::Matrix<T, 3, 3>::Zero()};
  Eigen::Matrix<T, 3, 1> acc_rhs_{Eigen::Matrix<T, 3, 1>::Zero()};
  std::uint64_t acc_rev_n_{0};
  SaturationHold<T, Time> hold_;
  InnovationCorrelation<T> correlation_{};
  Reacquisition<T, Time> reacquisition_{};
  std::optional<RollMeasurement<T>> pending_mag_;
  std::optional<T> source_rad_, optical_source_rad_;
  Time last_t_{}, last_light_t_{};
  T ahead_s_{0};
  bool started_{false}, have_light_t_{false};
  std::uint8_t sources_{0};
};

}  // namespace spinroll
