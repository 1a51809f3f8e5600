// Reads estimate files (docs/formats.md section 3, CSV or binary) row by row, in constant memory,
// checking that the time stamps increase and that every value is one an estimate can hold
// (a roll in (-pi, pi] or, continuous, within kMaxUnwrappedRollRad; a finite, non-negative
// sigma; a health word). Used by evaluation and plotting.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <string>

#include "spinroll/core/angle.hpp"
#include "spinroll/core/health.hpp"
#include "spinroll/io/binary_estimate.hpp"
#include "spinroll/io/csv_reader.hpp"
#include "spinroll/io/error.hpp"

namespace spinroll::io {

struct EstimateSample {
  double t_s{0};
  /// The roll: continuous (from `roll_unwrapped`) or wrapped (from `roll`), as asked.
  double roll_rad{0};
  std::optional<double> sigma_rad, bias_rad_s, scale_error;
  std::optional<Health> health;  ///< when the estimate has the `health` column
};

/// The largest continuous roll an estimate row may hold, rad: 2^62 turns, where the
/// estimator's unwrapped angle saturates (docs/limits.md); beyond it a roll is not a roll.
inline constexpr double kMaxUnwrappedRollRad = 0x1p62 * 2.0 * kPi<double>;

class EstimateReader {
 public:
  struct Options {
    bool unwrapped{false};   ///< prefer `roll_unwrapped` (else `roll`, wrapped)
    bool times_only{false};  ///< parse only `t` (a first pass over the file)
  };

  [[nodiscard]] std::optional<Error> open(const std::string& path, const Options& options);

  /// false at the end or on an error (then `error` is set).
  bool next(EstimateSample& s, std::optional<Error>& error);

  /// An error located at the current row's `t` cell.
  [[nodiscard]] Error error_here(const std::string& message) const;
  [[nodiscard]] bool has_gyro_errors() const noexcept { return bias_ && scale_; }

 private:
  [[nodiscard]] std::optional<std::size_t> column(const char* name, bool selected);
  [[nodiscard]] bool present(std::size_t column) const noexcept;
  [[nodiscard]] double value(std::size_t column) const noexcept;
  [[nodiscard]] Error error_at(std::size_t column, const std::string& message) const;

  CsvReader csv_;
  /// The binary estimate's reader, when the file is one (else the CSV reader's).
  std::unique_ptr<BinaryEstimateReader> binary_;
  Options options_;
  std::optional<std::size_t> t_, roll_, sigma_, bias_, scale_, health_;
  bool roll_is_unwrapped_{false};
  std::optional<double> last_t_;
  std::size_t rows_{0};
};

}  // namespace spinroll::io
