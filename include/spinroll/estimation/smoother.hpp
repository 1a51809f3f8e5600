// The offline smoother: the best roll a whole log holds. A fixed-interval
// Rauch-Tung-Striebel smoother on the error state of the roll filter: the forward pass
// (estimate_rows, with every source and rule as it is) records each filter step in a
// scratch file; a backward pass reads the steps back from the end, in large blocks, and
// corrects every row with the measurements after it. Memory is bounded for any log
// length. The equations, and how the filter's feedback and resets are handled, are in
// docs/filter.md ("Offline smoothing").
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "spinroll/estimation/estimate_log.hpp"
#include "spinroll/estimation/settings.hpp"
#include "spinroll/io/error.hpp"

namespace spinroll {

struct SmoothOptions {
  /// The directory of the scratch file: beside the output, on its file system. It
  /// has no name there (an unnamed file, or one removed as soon as it is open), so
  /// nothing is left behind whatever ends the run.
  std::string scratch_dir{"."};
  /// Filter steps per block read back (about 280 bytes each).
  std::size_t block_steps{std::size_t{1} << 13};
};

struct SmoothSummary {
  std::uint64_t steps{0};          ///< filter steps recorded (one or more per gyro row)
  std::uint64_t breaks{0};         ///< restarts (the start, re-acquisitions): not smoothed across
  std::uint64_t singular{0};       ///< steps whose predicted covariance was not positive definite
                                   ///< (not smoothed across either)
  std::uint64_t scratch_bytes{0};  ///< the scratch file's size
  double max_sigma_ratio{0};       ///< the largest smoothed / forward roll sigma (at most 1)
};

/// Runs the forward filter over `source` and the smoother after it; the sink receives
/// the smoothed rows, one per gyro row, in input order, after the whole input was read
/// (the summary is the forward pass's: its final state is the smoother's too). Only the
/// filter (EstimatorMode::filter) is smoothed. Errors: the input's (nothing was passed
/// to the sink), or the scratch file's (io).
[[nodiscard]] std::optional<io::Error> smooth_rows(RowSource& source,
                                                   const EstimatorSettings& settings,
                                                   const SmoothOptions& options, EstimateSink& sink,
                                                   EstimateSummary& summary,
                                                   SmoothSummary* smooth_summary = nullptr);

/// smooth_rows() over the sensor log at `path`.
[[nodiscard]] std::optional<io::Error> smooth_log(const std::string& path,
                                                  const EstimatorSettings& settings,
                                                  const SmoothOptions& options, EstimateSink& sink,
                                                  EstimateSummary& summary,
                                                  SmoothSummary* smooth_summary = nullptr);

}  // namespace spinroll
