// Accelerometer correction source (the paper's discussion; docs/formats.md section 2): two
// transverse accelerometers at distance r from the spin axis read, with the axis
// horizontal and reference z up,
//   acc_y = g sin(alpha) - omega^2 r,   acc_z = g cos(alpha) + omega' r.
// With the filter's rate and its derivative the rigid-body terms are removed and the rest
// is gravity seen in the body: a roll referenced to "up".
#pragma once

#include <cmath>
#include <optional>

#include "spinroll/sources/magnetometer/model.hpp"

namespace spinroll {

/// The gravity-referenced roll of one sample, or nothing when the transverse gravity does
/// not stand clear of the noise (a spin axis near the vertical). `noise_sigma` is the
/// per-axis white noise, m/s^2; the angular variance is (noise / g_transverse)^2.
template <typename T>
[[nodiscard]] inline std::optional<RollMeasurement<T>> gravity_roll(T acc_y, T acc_z, T rate_rad_s,
                                                                    T rate_dot_rad_s2, T radius_m,
                                                                    T noise_sigma,
                                                                    T min_snr = T(10)) noexcept {
  const T gy = acc_y + rate_rad_s * rate_rad_s * radius_m;
  const T gz = acc_z - rate_dot_rad_s2 * radius_m;
  const T g = std::sqrt(gy * gy + gz * gz);
  if (!std::isfinite(g) || !(g > min_snr * noise_sigma)) return std::nullopt;
  const T sigma = noise_sigma / g;
  return RollMeasurement<T>{atan2_of(gy, gz), sigma * sigma};
}

}  // namespace spinroll
