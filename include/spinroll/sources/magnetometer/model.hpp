// Magnetometer correction source (docs/model.md eqs. (11)-(13)): the roll from the two
// transverse components of a calibrated magnetometer, with the sign of docs/formats.md
// section 1 (a transverse field along reference +y reads alpha = atan2(-m_z, m_y)),
// and its variance from the component noise relative to the transverse field strength.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>

#include "spinroll/core/angle.hpp"

namespace spinroll {

/// Roll of the body relative to the transverse field direction, rad in (-pi, pi].
template <typename T>
[[nodiscard]] inline T magnetometer_roll(T mag_y, T mag_z) noexcept {
  return atan2_of(-mag_z, mag_y);  // atan2_fast in float (angle.hpp)
}

/// A 2-D calibration m_cal = soft_iron * (m_raw - offset) (soft_iron row-major).
template <typename T>
struct MagCalibration2D {
  std::array<T, 2> offset{T(0), T(0)};
  std::array<T, 4> soft_iron{T(1), T(0), T(0), T(1)};

  [[nodiscard]] std::array<T, 2> apply(T mag_y, T mag_z) const noexcept {
    const T y = mag_y - offset[0];
    const T z = mag_z - offset[1];
    return {soft_iron[0] * y + soft_iron[1] * z, soft_iron[2] * y + soft_iron[3] * z};
  }
};

template <typename T>
struct RollMeasurement {
  T roll_rad{0};
  T variance_rad2{0};
};

/// What became of a magnetometer sample.
enum class MagSampleStatus : std::uint8_t {
  ok,
  weak,       ///< field far below the usual strength (no field, a dropout)
  disturbed,  ///< field strength off the usual one: a disturbance is added to the field
};

/// Turns calibrated transverse samples into roll measurements. The field strength is
/// tracked with a slow average of undisturbed samples; a sample whose strength departs from
/// it by more than `disturbance_fraction` (or 6 noise sigmas, whichever is larger) is
/// flagged as disturbed and not measured. The angular variance is (sigma / |B_t|)^2 times
/// `variance_scale` (above 1 for a degraded calibration).
template <typename T>
class MagnetometerSource {
 public:
  struct Settings {
    MagCalibration2D<T> calibration{};
    T noise_sigma{T(0.01)};          ///< per-component white noise, after calibration
    T field_strength{T(1)};          ///< initial transverse field strength, after calibration
    T min_field_fraction{T(0.25)};   ///< weaker samples are not used
    T disturbance_fraction{T(0.1)};  ///< relative strength change that flags a disturbance
    T strength_smoothing{T(1e-3)};   ///< weight of a new sample in the strength average
    T variance_scale{T(1)};
  };

  struct Sample {
    MagSampleStatus status{MagSampleStatus::ok};
    RollMeasurement<T> measurement{};
    T strength{0};  ///< |B_t| of this sample, after calibration
  };

  MagnetometerSource() = default;
  explicit MagnetometerSource(const Settings& s) noexcept : s_(s), strength_(s.field_strength) {}

  [[nodiscard]] Sample measure(T mag_y, T mag_z) noexcept {
    Sample out;
    const auto m = s_.calibration.apply(mag_y, mag_z);
    out.strength = std::sqrt(m[0] * m[0] + m[1] * m[1]);  // field values: no overflow to fear
    const T r = out.strength;
    if (!std::isfinite(r) || !(r > s_.min_field_fraction * strength_)) {
      out.status = MagSampleStatus::weak;
      return out;
    }
    const T limit = std::max(s_.disturbance_fraction, T(6) * s_.noise_sigma / strength_);
    if (std::fabs(r - strength_) > limit * strength_) {
      out.status = MagSampleStatus::disturbed;
      return out;
    }
    strength_ += s_.strength_smoothing * (r - strength_);
    const T sigma_angle = s_.noise_sigma / strength_;
    out.measurement = {magnetometer_roll(m[0], m[1]),
                       s_.variance_scale * sigma_angle * sigma_angle};
    return out;
  }

  [[nodiscard]] T field_strength() const noexcept { return strength_; }
  [[nodiscard]] const Settings& settings() const noexcept { return s_; }

 private:
  Settings s_{};
  T strength_{T(1)};
};

}  // namespace spinroll
