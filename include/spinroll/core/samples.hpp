// Neutral samples: a time stamp in seconds and the values, in the log's units
// (docs/formats.md section 2), nothing of the file they came from. The estimator takes a
// row of them (SampleRow); io/sensor_log.hpp makes one from a log row.
#pragma once

#include <array>

namespace spinroll {

struct GyroSample {
  double t_s{0};
  double rate_rad_s{0};
};

struct MagSample {
  double t_s{0};
  double y{0}, z{0};
};

struct LightSample {
  double t_s{0};
  std::array<double, 2> value{0.0, 0.0};  ///< light_1, light_2
  std::array<bool, 2> present{false, false};
};

struct AccSample {
  double t_s{0};
  double y{0}, z{0};
};

/// The samples of one instant: each sensor's, where it has one (a multi-rate log has
/// rows with some of them only). The magnetometer's and the accelerometers' samples are
/// of both transverse axes or none.
struct SampleRow {
  double t_s{0};
  bool has_gyro{false}, has_mag{false}, has_acc{false};
  double gyro_rad_s{0};
  double mag_y{0}, mag_z{0};
  std::array<double, 2> light{0.0, 0.0};
  std::array<bool, 2> has_light{false, false};
  double acc_y{0}, acc_z{0};

  [[nodiscard]] GyroSample gyro() const noexcept { return {t_s, gyro_rad_s}; }
  [[nodiscard]] MagSample mag() const noexcept { return {t_s, mag_y, mag_z}; }
  [[nodiscard]] bool has_any_light() const noexcept { return has_light[0] || has_light[1]; }
  [[nodiscard]] LightSample light_sample() const noexcept {
    return {t_s, {has_light[0] ? light[0] : 0.0, has_light[1] ? light[1] : 0.0}, has_light};
  }
  [[nodiscard]] AccSample acc() const noexcept { return {t_s, acc_y, acc_z}; }
};

}  // namespace spinroll
