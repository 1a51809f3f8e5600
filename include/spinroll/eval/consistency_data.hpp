// The self-consistency of an estimate, for logs without truth or encoder: what the filter
// says about itself, checked against what it should see if its model holds. Read from an
// estimate written with the diagnostics columns (`estimate --diagnostics`):
//   - each source's innovations with their +-3 sqrt(S) bounds (S the innovation variance,
//     recovered from the test ratio nu^2 / (gate^2 S)) and the normalised innovation
//     squared (NIS = nu^2 / S) averaged over blocks of samples, against the two-sided 99 %
//     chi-square bounds of a block mean (a consistent filter: NIS of mean 1);
//   - the `sources` bits over time, as the share of the rows in each time bin that used
//     each source;
//   - the bias and scale-factor estimates with their 3-sigma bands.
// Plain values only; the report library draws them (report/figures.hpp).
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "spinroll/eval/plot_data.hpp"
#include "spinroll/io/error.hpp"

namespace spinroll::eval {

/// Quantile `p` of the chi-square distribution with `dof` degrees of freedom
/// (Wilson-Hilferty's cube-root normal approximation: within 1 % for dof >= 10).
[[nodiscard]] double chi_square_quantile(double p, double dof);

struct InnovationConsistency {
  std::string name;         ///< "magnetometer", "optical"
  std::size_t samples{0};   ///< updates attempted (accepted or rejected)
  std::size_t rejected{0};  ///< of which rejected by the gate
  Series innovation_deg;    ///< nu, deg (decimated)
  Series bound_deg;         ///< 3 sqrt(S), deg (decimated)
  Series nis_block_mean;    ///< NIS averaged over `block` samples, at each block's end
  std::size_t block{0};
  double block_lo{0}, block_hi{0};  ///< 99 % bounds of a block mean
  std::optional<double> nis_mean;   ///< over the whole run
  double nis_lo{0}, nis_hi{0};      ///< 99 % bounds of the whole run's mean
};

struct ConsistencyFigure {
  TimeWindow run;
  std::size_t rows{0};
  double gate_sigma{5.0};
  std::vector<InnovationConsistency> sources;  ///< the sources with innovations in the file
  /// Per `sources` bit (1 magnetometer, 2 optical, 4 accelerometer, 8 gyro saturated): the
  /// share of the rows in each time bin with the bit set.
  std::array<Series, 4> source_share;
  std::array<std::size_t, 4> source_rows{};  ///< rows with each bit set
  Series bias_rad_s, bias_3sigma_rad_s;      ///< estimate and 3 gyro_bias_sigma
  Series scale, scale_3sigma;                ///< estimate and 3 gyro_scale_error_sigma
};

/// Reads the estimate at `estimate_path` (two streaming passes: its time span, then the
/// curves). `gate_sigma` is the gate the estimate was made with (the test ratios are
/// relative to it; 0: no NIS). Errors: the file's, a file without `t`, `sources` or the
/// diagnostics columns (data).
[[nodiscard]] std::optional<io::Error> read_consistency_figure(const std::string& estimate_path,
                                                               double gate_sigma,
                                                               const PlotOptions& options,
                                                               ConsistencyFigure& figure);

}  // namespace spinroll::eval
