// A campaign's results as text (docs/campaign.md): runs.csv, the shard files and the
// journals share one format, a comment line naming the campaign, the column header and
// one line per run. The summary per grid point (summary.json, summary.csv and the
// figures' data) is computed from those lines alone, so it comes out the same whether
// the runs were made in one process, in many, or in shards merged later.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "spinroll/campaign/campaign.hpp"
#include "spinroll/campaign/run.hpp"
#include "spinroll/io/error.hpp"

namespace spinroll::campaign {

/// What a results file's first two lines say.
struct ResultsHeader {
  std::uint64_t fingerprint{0};
  std::size_t runs{0};   ///< the whole campaign's
  std::size_t shard{0};  ///< 1..shards for a shard's file, 0 for the whole campaign
  std::size_t shards{0};
  double settle_s{0};
  double nees_interval_s{1};
  std::vector<std::string> grid_keys;
};

[[nodiscard]] ResultsHeader header_of(const Campaign& campaign, std::size_t shard = 0,
                                      std::size_t shards = 0);

/// One run's line.
struct Record {
  std::size_t run{0};
  std::uint64_t seed{0};
  std::vector<std::string> cells;  ///< the grid's values
  RunStatus status{RunStatus::failed};
  std::size_t samples{0};
  double rms_deg{kNaN}, max_deg{kNaN}, offset_deg{kNaN};
  double gyro_bias_error{kNaN}, gyro_scale_error_error{kNaN};
  double roll_nees_mean{kNaN}, nis_mean{kNaN}, final_nees{kNaN};
  std::vector<double> nees_series;
};

[[nodiscard]] Record make_record(const Campaign& campaign, std::size_t run,
                                 const RunResult& result);

[[nodiscard]] std::string_view to_string(RunStatus s) noexcept;

/// The comment line and the column header, newlines included.
[[nodiscard]] std::string format_header(const ResultsHeader& header);
/// One line, newline included: numbers in shortest round-trip form (the NEES series with
/// six significant digits), an absent number as an empty cell.
[[nodiscard]] std::string format_record(const Record& record);

/// Reads results text; `name` is the file named in errors. `tolerate_torn_end`: a last line
/// without its newline (a journal cut off mid-write) is dropped instead of being an error.
[[nodiscard]] std::optional<io::Error> parse_results(std::string_view text, const std::string& name,
                                                     bool tolerate_torn_end, ResultsHeader& header,
                                                     std::vector<Record>& records);
/// parse_results() of a file.
[[nodiscard]] std::optional<io::Error> read_results(const std::string& path, bool tolerate_torn_end,
                                                    ResultsHeader& header,
                                                    std::vector<Record>& records);

/// The results of one grid point.
struct PointSummary {
  std::size_t point{0};
  std::vector<std::string> cells;
  std::size_t runs{0}, ok{0}, diverged{0}, failed{0};
  /// Over the runs that did not fail: the roll RMS error percentiles (linear between order
  /// statistics) and their sorted values.
  double rms_p50{kNaN}, rms_p95{kNaN}, rms_max{kNaN};
  std::vector<double> rms_sorted;
  /// The mean over the runs of each run's roll NEES mean, with the two-sided 95 % bounds of
  /// the mean of as many chi-square(1) values.
  double nees_mean{kNaN}, nees_lo{kNaN}, nees_hi{kNaN};
  double nis_mean{kNaN}, nis_lo{kNaN}, nis_hi{kNaN};
  /// The final 3-state NEES: mean and the bounds of chi-square(3) means.
  double final_nees_mean{kNaN}, final_nees_lo{kNaN}, final_nees_hi{kNaN};
  double bias_error_rms{kNaN}, scale_error_rms{kNaN};
  /// The roll NEES over time: at instant k the mean over the runs that have it, and how
  /// many they are (the band is that count's bounds).
  std::vector<double> nees_over_time;
  std::vector<std::size_t> nees_over_time_runs;
};

/// The per-point summaries of a whole campaign's records (sorted by run, complete).
[[nodiscard]] std::vector<PointSummary> summarise(const ResultsHeader& header,
                                                  const std::vector<Record>& records);

[[nodiscard]] std::string summary_json(const ResultsHeader& header,
                                       const std::vector<PointSummary>& points);
[[nodiscard]] std::string summary_csv(const ResultsHeader& header,
                                      const std::vector<PointSummary>& points);

/// Two-sided 95 % bounds of the mean of n chi-square(dof) values (Wilson-Hilferty).
[[nodiscard]] std::pair<double, double> chi2_mean_bounds(double dof, double n);

/// "gyro.bias_rad_s = 0.01, magnetometer.noise_relative = 0.02", or "all runs" without a grid.
[[nodiscard]] std::string point_label(const std::vector<std::string>& keys,
                                      const std::vector<std::string>& cells);

}  // namespace spinroll::campaign
