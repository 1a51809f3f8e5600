// The noise survey: what the estimator measures on the first rows of a log before it
// filters them, so that it tunes itself from the data rather than from defaults.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <optional>
#include <vector>

#include "spinroll/estimation/delay_regression.hpp"
#include "spinroll/estimation/robust_noise.hpp"
#include "spinroll/io/sensor_log.hpp"
#include "spinroll/sources/magnetometer/model.hpp"

namespace spinroll {

struct NoiseLevels {
  std::optional<double> gyro_sigma_rad_s;     ///< per-sample white noise of the gyro
  std::optional<double> gyro_dt_s;            ///< median gyro sample interval
  std::optional<double> mag_angle_sigma_rad;  ///< tangential noise of the magnetometer roll
  std::optional<double> mag_radial_sigma;     ///< radial noise, log units (after calibration)
  std::optional<double> mag_field_strength;   ///< mean transverse field, log units
  std::array<std::optional<double>, 2> light_sigma;  ///< per-sample noise of light_1, light_2
  std::array<std::optional<double>, 2> acc_sigma;    ///< per-sample noise of acc_y, acc_z
  /// The magnetometer's delay against the gyro and its standard error (see NoiseSurvey).
  std::optional<double> mag_delay_s;
  std::optional<double> mag_delay_sigma_s;
  /// The magnetometer roll's noise against the gyro over 2 s windows, rad (1-sigma).
  std::optional<double> mag_roll_noise_rad;
  /// The raw gyro angle over the magnetometer roll's turning (MagnetometerDrift): about
  /// 1 for a gyro in rad/s on the spin axis.
  std::optional<double> gyro_per_magnetometer;
  /// Gaps that the magnetometer roll against the gyro was not followed across.
  std::size_t gaps{0};
  std::size_t gyro_samples{0};
  std::size_t mag_samples{0};
};

/// Also the magnetometer's delay against the gyro (see delay_regression.hpp).
class NoiseSurvey {
 public:
  explicit NoiseSurvey(const MagCalibration2D<double>& calibration = {}) : drift_(calibration) {}

  void add(const io::LogRow& row);
  [[nodiscard]] NoiseLevels result() const;
  [[nodiscard]] std::size_t gyro_samples() const noexcept { return gyro_.samples(); }
  [[nodiscard]] std::size_t mag_samples() const noexcept { return mag_angle_.samples(); }

 private:
  RobustNoise gyro_;
  RobustNoise mag_angle_;
  RobustNoise mag_radius_;
  std::array<RobustNoise, 2> light_;
  std::array<RobustNoise, 2> acc_;
  std::vector<double> gyro_dt_;
  double radius_sum_{0.0};
  std::size_t radius_count_{0};

  bool have_gyro_{false};
  double last_gyro_t_{0.0};
  // The magnetometer roll against the raw gyro angle (noise and delay).
  MagnetometerDrift drift_;
};

}  // namespace spinroll
