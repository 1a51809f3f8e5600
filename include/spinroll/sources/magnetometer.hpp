// Magnetometer correction source (MODEL.md eq. 11-13): the roll from the two
// transverse components of a calibrated magnetometer, with the sign of CONTRACT.md
// section 1 (a transverse field along reference +y reads alpha = atan2(-m_z, m_y)),
// and its variance from the component noise relative to the transverse field strength.
#pragma once

#include <array>
#include <cmath>
#include <optional>

namespace spinroll {

/// Roll of the body relative to the transverse field direction, rad in (-pi, pi].
template <typename T>
[[nodiscard]] inline T magnetometer_roll(T mag_y, T mag_z) noexcept {
  return std::atan2(-mag_z, mag_y);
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

/// Turns calibrated transverse samples into roll measurements. The field strength is
/// tracked with a slow average; the angular variance is (sigma_component / |B_t|)^2.
template <typename T>
class MagnetometerSource {
 public:
  struct Settings {
    MagCalibration2D<T> calibration{};
    T noise_sigma{T(0.01)};         ///< per-component white noise, after calibration
    T field_strength{T(1)};         ///< initial transverse field strength, after calibration
    T min_field_fraction{T(0.25)};  ///< weaker samples are not used
    T strength_smoothing{T(1e-3)};  ///< weight of a new sample in the strength average
  };

  MagnetometerSource() = default;
  explicit MagnetometerSource(const Settings& s) noexcept : s_(s), strength_(s.field_strength) {}

  /// The roll measurement of one sample, or nothing when the field is too weak.
  [[nodiscard]] std::optional<RollMeasurement<T>> measure(T mag_y, T mag_z) noexcept {
    const auto m = s_.calibration.apply(mag_y, mag_z);
    const T r = std::sqrt(m[0] * m[0] + m[1] * m[1]);  // field values: no overflow to fear
    if (!std::isfinite(r) || !(r > s_.min_field_fraction * strength_)) return std::nullopt;
    strength_ += s_.strength_smoothing * (r - strength_);
    const T sigma_angle = s_.noise_sigma / strength_;
    return RollMeasurement<T>{magnetometer_roll(m[0], m[1]), sigma_angle * sigma_angle};
  }

  [[nodiscard]] T field_strength() const noexcept { return strength_; }
  [[nodiscard]] const Settings& settings() const noexcept { return s_; }

 private:
  Settings s_{};
  T strength_{T(1)};
};

}  // namespace spinroll
