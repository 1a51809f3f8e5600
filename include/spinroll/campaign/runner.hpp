// Running a campaign's runs on threads, and its directory: the journals that make it
// resumable, the shard files, and the outputs (runs.csv, summary.json, summary.csv),
// which appear only when complete (docs/campaign.md).
#pragma once

#include <cstddef>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "spinroll/campaign/campaign.hpp"
#include "spinroll/campaign/results.hpp"
#include "spinroll/io/error.hpp"
#include "spinroll/io/staged_output.hpp"

namespace spinroll::campaign {

/// File names in a campaign directory.
inline constexpr const char* kRunsFile = "runs.csv";
inline constexpr const char* kSummaryJson = "summary.json";
inline constexpr const char* kSummaryCsv = "summary.csv";
[[nodiscard]] std::string shard_file(std::size_t shard, std::size_t shards);  ///< shard-K-of-N.csv
/// journal.csv (one process), journal-rank-R.csv (an MPI rank), journal-shard-K-of-N.csv.
[[nodiscard]] std::string journal_file(std::string_view tag = "");

/// The runs of shard `shard` (1..shards): every run whose index is shard - 1 modulo shards.
[[nodiscard]] std::vector<std::size_t> shard_runs(std::size_t runs, std::size_t shard,
                                                  std::size_t shards);

/// Lines appended to a file as runs finish (one write each, from any thread), so that a
/// campaign cut short is taken up where it stopped. A line cut off mid-write is ignored
/// when the journal is read back.
class Journal {
 public:
  Journal() = default;
  ~Journal();
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  /// Opens `path` for appending; a new or empty file gets `header` first.
  [[nodiscard]] std::optional<io::Error> open(const std::string& path, const std::string& header);
  [[nodiscard]] std::optional<io::Error> append(std::string_view line);
  /// Closes and deletes the file (its lines are in the outputs now).
  void remove() noexcept;
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

 private:
  std::mutex mutex_;
  std::string path_;
  int fd_{-1};
};

/// Called after every run with the runs done and the runs to do (from a worker thread,
/// one call at a time).
using ProgressFn = std::function<void(std::size_t done, std::size_t total)>;

/// Runs `runs` of the campaign on `jobs` threads (each run independent: its result depends
/// only on its scenario, grid values and seed). Each record goes to the journal, when given,
/// as soon as it is made. `records` gets them in the order of `runs`.
[[nodiscard]] std::optional<io::Error> run_runs(const Campaign& campaign,
                                                const std::vector<std::size_t>& runs, int jobs,
                                                Journal* journal, const ProgressFn& progress,
                                                std::vector<Record>& records);

/// Runs `runs` of the campaign on `jobs` threads and keeps every result whole (the
/// instants, the final covariance), for statistics beyond the records'.
[[nodiscard]] std::vector<RunResult> run_all(const Campaign& campaign,
                                             const std::vector<std::size_t>& runs, int jobs);

/// Creates the campaign directory when it does not exist (its parent must), and checks
/// that no file of ours in it would overwrite another program's: an existing runs.csv must
/// be a campaign's, and summary.json, summary.csv and the figures exist only beside it.
[[nodiscard]] std::optional<io::Error> prepare_directory(
    const std::string& dir, const std::vector<std::string>& figure_names);

/// The records of this campaign already in `dir` (runs.csv, shard files, journals), by run
/// index in the campaign as it is now (a record of a grid point or seed the campaign no
/// longer has is left out). A results file with another fingerprint is an error.
[[nodiscard]] std::optional<io::Error> collect_done(const Campaign& campaign,
                                                    const std::string& dir,
                                                    std::map<std::size_t, Record>& done);

/// Every shard file of `dir` (all of one campaign split N ways, every shard present and
/// complete), for `spinroll campaign merge`; `records` sorted by run.
[[nodiscard]] std::optional<io::Error> collect_shards(const std::string& dir, ResultsHeader& header,
                                                      std::vector<Record>& records);

/// Adds runs.csv (or a shard's file when `header.shards` > 0), and for a whole campaign
/// summary.json and summary.csv, to `outputs` (in `dir`, moved into place together by
/// its commit()); `points` gets the summaries (for figures).
[[nodiscard]] std::optional<io::Error> add_results(const std::string& dir,
                                                   const ResultsHeader& header,
                                                   const std::vector<Record>& records,
                                                   io::StagedOutput& outputs,
                                                   std::vector<PointSummary>& points);

}  // namespace spinroll::campaign
