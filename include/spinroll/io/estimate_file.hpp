// The estimate file of CONTRACT.md section 3: seven contract columns, then
// spinroll's diagnostics columns.
#pragma once

#include <string>

#include "spinroll/core/diagnostics.hpp"

namespace spinroll::io {

/// One row of the estimate and the diagnostics behind it.
struct EstimateRow {
  double t_s{0};
  double roll_rad{0};
  double roll_unwrapped_rad{0};
  double rate_rad_s{0};
  double gyro_bias_rad_s{0};
  double gyro_scale_error{0};
  double roll_sigma_rad{0};
  /// The magnetometer update of this row (status `skipped` when it had no sample).
  bool mag_sample{false};
  UpdateDiagnostics<double> mag{};
};

/// The header line, newline included:
/// t,roll,roll_unwrapped,rate,gyro_bias,gyro_scale_error,roll_sigma,mag_used,mag_innovation,mag_test_ratio
void append_estimate_header(std::string& out);
/// One row, newline included. `mag_used` is 1 (accepted), 0 (a sample not used) or
/// empty (no magnetometer sample at this row), like the innovation columns.
void append_estimate_row(std::string& out, const EstimateRow& row);

}  // namespace spinroll::io
