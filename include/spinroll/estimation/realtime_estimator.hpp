// The estimator's real-time part, one call per sample: the filter core driven by the gyro,
// corrected by the magnetometer (fixed calibration) and the optical resolver, with the
// gyro saturation hold, the chi-square gate and the re-acquisition after a lost lock.
// Templated on the scalar T (float on a board, double for analysis) and the time stamp type
// Time (MicrosecondStamp on a board, double seconds on the desktop); fixed size, no
// allocation, no exceptions, no I/O. The firmware's C API (firmware/include/spinroll_fw.h)
// is a thin layer over RealtimeEstimator<float, MicrosecondStamp>.
//
// Each step is the desktop estimator's (RollEstimator, which is built from the same
// pieces: realtime_core.hpp, the sources' headers); what the desktop adds runs over many
// samples or needs memory: the noise survey and the magnetometer's calibration fit before
// filtering, the calibration's refinement and re-calibration, the delays' measurement, the
// optical events and the accelerometers (docs/firmware.md).
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>

#include "spinroll/core/angle.hpp"
#include "spinroll/core/diagnostics.hpp"
#include "spinroll/core/roll_filter.hpp"
#include "spinroll/estimation/realtime_core.hpp"
#include "spinroll/sources/magnetometer.hpp"
#include "spinroll/sources/optical.hpp"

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
  /// Use the resolver whether or not its adequacy test holds ("resolver" mode).
  bool resolver_forced{false};
  T light_sigma[2]{T(0), T(0)};
  T light_sensor_angle_rad[2]{T(0), kPi<T> / T(2)};
  bool light_source_configured{false};
  T light_source_rad{0};
  T light_delay_s{0};

  /// Chi-square gate in standard deviations (0: off) and the re-acquisition time, s.
  T gate_sigma{5};
  T reacquire_after_s{1};
};

/// Bits of RealtimeEstimator::take_sources(), as the estimate's `sources` column
/// (docs/formats.md section 3).
enum RealtimeSourceBits : std::uint8_t {
  kRealtimeMagnetometer = 1,
  kRealtimeOptical = 2,
  kRealtimeGyroSaturated = 8,
};

template <typename T, typename Time>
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

  explicit RealtimeEstimator(const RealtimeSettings<T>& s) noexcept
      : s_(s),
        filter_(s.filter),
        mag_(s.mag),
        resolver_(s.light_sensor_angle_rad[0], s.light_sensor_angle_rad[1]),
        hold_(hold_settings(s)) {
    if (s.light_source_configured) source_rad_ = s.light_source_rad;
  }

  /// A gyro sample at `t`: the state moves to it.
  void gyro(Time t, T gyro_rad_s) noexcept {
    if (!started_) {
      filter_.initialise(T(0), s_.initial_errors, gyro_rad_s);
      if (pending_mag_) filter_.reset_roll(pending_mag_->roll_rad, pending_mag_->variance_rad2);
      started_ = true;
    } else {
      const T dt = elapsed_s<T>(t, last_t_);
      bool saturated = false;
      const T input = hold_.input(filter_, t, gyro_rad_s, dt, saturated);
      if (s_.interval_mean && !saturated)
        filter_.predict_interval_mean(input, dt);
      else
        filter_.predict(input, dt);
      if (saturated) sources_ |= kRealtimeGyroSaturated;
    }
    last_t_ = t;
    ahead_s_ = s_.gyro_delay_s;
  }

  /// A magnetometer sample (raw transverse components) at `t`, at or after the last gyro
  /// sample's. The update's diagnostics (status `skipped` when none was attempted).
  UpdateDiagnostics<T> magnetometer(Time t, T mag_y, T mag_z) noexcept {
    UpdateDiagnostics<T> d;
    if (!s_.magnetometer) return d;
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
    d = delayed_roll_update(filter_, ahead_s_ - s_.mag_delay_s, m.roll_rad,
                            m.variance_rad2 * correlation_.scale(), s_.gate_sigma);
    if (std::isfinite(d.innovation) && d.innovation_variance > T(0)) correlation_.add(d);
    if (d.accepted()) {
      sources_ |= kRealtimeMagnetometer;
      reacquisition_.clear();
      return d;
    }
    if (d.status != UpdateStatus::rejected_gate || !(s_.reacquire_after_s > T(0))) return d;
    if (reacquisition_.rejected(t, d.innovation, m.variance_rad2, s_.reacquire_after_s))
      filter_.reset_roll(wrap_pi(m.roll_rad - filter_.rate() * (ahead_s_ - s_.mag_delay_s)),
                         m.variance_rad2);
    return d;
  }

  /// A pair of light samples (light_1, light_2) at `t`, at or after the last gyro sample's:
  /// the resolver's roll, once its trackers have settled and while its adequacy test holds.
  UpdateDiagnostics<T> light(Time t, T light_1, T light_2) noexcept {
    UpdateDiagnostics<T> d;
    if (!s_.optical || !started_) return d;
    set_ahead(t);
    // The resolver weighs a sample by the interval since the previous light sample.
    const T dt = have_light_t_ ? elapsed_s<T>(t, last_light_t_) : T(0);
    last_light_t_ = t;
    have_light_t_ = true;
    // Offsets and amplitudes average over 100 revolutions, 5 s at least.
    const T rate = std::fabs(filter_.rate());
    const T window_s = std::max(
        kResolverWindowS, rate > T(0) ? kResolverWindowRevs * kTwoPi<T> / rate : kResolverWindowS);
    const T weight = std::clamp(dt / window_s, T(1e-6), T(1));
    const auto r = resolver_.add(light_1, light_2, weight, s_.light_sigma[0], s_.light_sigma[1]);
    if (!r || !(resolver_.adequate() || s_.resolver_forced)) return d;
    const T offset = ahead_s_ - s_.light_delay_s;
    // The first resolver sample keeps the roll where it is (a standard angle), unless the
    // source angle is configured.
    if (!optical_source_rad_)
      optical_source_rad_ =
          source_rad_ ? *source_rad_ : wrap_pi(roll_at(filter_, offset) - r->theta);
    d = delayed_roll_update(filter_, offset, wrap_pi(r->theta + *optical_source_rad_), r->variance,
                            s_.gate_sigma);
    if (d.accepted()) sources_ |= kRealtimeOptical;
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

  /// How far a correction at `t` lies after the state's instant.
  void set_ahead(Time t) noexcept { ahead_s_ = elapsed_s<T>(t, last_t_) + s_.gyro_delay_s; }

  RealtimeSettings<T> s_;
  RollFilter<T> filter_;
  MagnetometerSource<T> mag_;
  BasicOpticalResolver<T> resolver_;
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
