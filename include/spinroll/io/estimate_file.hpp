// The estimate file of docs/formats.md section 3: seven contract columns, then spinroll's
// `sources` column, the 1-sigma uncertainties of the bias and scale-factor estimates and,
// on request, the innovation diagnostics of each source.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "spinroll/core/estimate.hpp"

namespace spinroll::io {

/// The `sources` column's bits (core/estimate.hpp).
using spinroll::kGyroSaturated;
using spinroll::kSourceAccelerometer;
using spinroll::kSourceMagnetometer;
using spinroll::kSourceOptical;
using spinroll::SourceBits;

/// One row of the estimate file: the estimate, with the log's time stamp.
struct EstimateRow : RollEstimate {
  /// The row's time: the log's stamp (t_text when not empty) and the instant the estimate
  /// is of (t_s); the two differ when the instants were rebuilt from arrival stamps
  /// (`retimed`).
  bool retimed{false};
  /// The input's time-stamp text, echoed when not empty (a copy: rows may outlive
  /// the input line).
  std::array<char, 31> t_text{};
  std::uint8_t t_text_size{0};
};

/// The header line, newline included:
/// t,roll,roll_unwrapped,rate,gyro_bias,gyro_scale_error,roll_sigma,sources,
/// gyro_bias_sigma,gyro_scale_error_sigma, with `diagnostics` also
/// mag_innovation,mag_test_ratio,optical_innovation,optical_test_ratio, and with
/// `t_sample` last t_sample (the instant the estimator used for the row).
void append_estimate_header(std::string& out, bool diagnostics = false, bool t_sample = false);
/// One row, newline included. Diagnostics cells are empty where no update was attempted.
void append_estimate_row(std::string& out, const EstimateRow& row, bool diagnostics = false,
                         bool t_sample = false);

/// How an estimate file is written: text (section 3) or binary records (section 3.5).
enum class EstimateEncoding : std::uint8_t { csv, binary };

/// Writes an estimate file's header and rows, the columns decided by its first row: the
/// `t_sample` column when that row's instant was rebuilt from arrival stamps.
class EstimateFormat {
 public:
  explicit EstimateFormat(bool diagnostics = false,
                          EstimateEncoding encoding = EstimateEncoding::csv) noexcept
      : diagnostics_(diagnostics), encoding_(encoding) {}
  /// The header now, with the `t_sample` column or without (a stream's reader wants it
  /// before the first row).
  void append_header(std::string& out, bool t_sample);
  /// The header before the first row, then the row.
  void append_row(std::string& out, const EstimateRow& row);
  /// The header, when no row came.
  void append_end(std::string& out);
  [[nodiscard]] bool t_sample() const noexcept { return t_sample_; }

 private:
  void header(std::string& out);

  bool diagnostics_;
  EstimateEncoding encoding_;
  bool header_{false};
  bool t_sample_{false};
};

}  // namespace spinroll::io
