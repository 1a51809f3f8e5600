// The spin-axis gyro error model (docs/model.md section 1; docs/formats.md section 1):
//   gyro_x = (1 + k) * omega + b + noise
// with scale-factor error k (dimensionless) and zero bias b (rad/s).
#pragma once

namespace spinroll {

template <typename T>
struct GyroErrors {
  T scale_error{0};  ///< k, dimensionless
  T bias_rad_s{0};   ///< b, rad/s
};

/// The exact inverse of the error model: omega = (gyro - b) / (1 + k).
/// (The paper's eq. (22) is its first-order form (1 - k) * gyro - b.)
template <typename T>
[[nodiscard]] constexpr T correct_rate(T gyro_rad_s, const GyroErrors<T>& e) noexcept {
  return (gyro_rad_s - e.bias_rad_s) / (T(1) + e.scale_error);
}

/// The forward model, noise-free: what an erroneous gyro reads at rate omega.
template <typename T>
[[nodiscard]] constexpr T apply_errors(T omega_rad_s, const GyroErrors<T>& e) noexcept {
  return (T(1) + e.scale_error) * omega_rad_s + e.bias_rad_s;
}

}  // namespace spinroll
