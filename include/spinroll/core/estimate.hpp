// What the estimator says of one gyro sample: the roll, the rate, the gyro's errors with
// their uncertainties, and the corrections behind it. io/estimate_file.hpp writes it with
// the log's time stamp as the estimate file's row (docs/formats.md section 3).
#pragma once

#include <cstdint>

#include "spinroll/core/diagnostics.hpp"
#include "spinroll/core/health.hpp"

namespace spinroll {

/// Bits of the `sources` column: which corrections were applied at this row, and
/// whether the gyro was out of its range (its sample not used: the roll went on with
/// the rate the other sources measure).
enum SourceBits : std::uint8_t {
  kSourceMagnetometer = 1,
  kSourceOptical = 2,
  kSourceAccelerometer = 4,
  kGyroSaturated = 8,
};

struct RollEstimate {
  /// The instant the estimate is of (the row's, SampleRow::t_s).
  double t_s{0};
  double roll_rad{0};
  double roll_unwrapped_rad{0};
  double rate_rad_s{0};
  double gyro_bias_rad_s{0};
  double gyro_scale_error{0};
  double roll_sigma_rad{0};
  /// 1-sigma uncertainties of the bias and scale-factor estimates (filter covariance).
  double gyro_bias_sigma_rad_s{0};
  double gyro_scale_error_sigma{0};
  /// Sources whose update was accepted at this row (SourceBits).
  std::uint8_t sources{0};
  /// Whether the roll and its sigma can be trusted here (core/health.hpp).
  Health health{Health::ok};
  /// The updates attempted at this row (status `skipped` when none).
  bool mag_sample{false};
  UpdateDiagnostics<double> mag{};
  UpdateDiagnostics<double> optical{};
};

}  // namespace spinroll
