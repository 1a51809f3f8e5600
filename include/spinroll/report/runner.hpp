// The report runner of `spinroll report`: for each log the estimators run and scored
// (report.hpp), its figures drawn (figures.hpp) and read back for the page, the page
// written, and everything moved into the report directory as one output: made in a
// temporary directory beside it, moved into place at the end (report.html last), so a
// failure leaves no partial output and an existing report as it was.
// Library code: warnings and progress go to the request's callbacks, errors come back in
// the outcome; it never prints.
#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "spinroll/estimation/settings.hpp"
#include "spinroll/eval/plot_data.hpp"
#include "spinroll/report/outcome.hpp"
#include "spinroll/report/report.hpp"

namespace spinroll::report {

/// One log of a report.
struct ReportInput {
  std::string path;   ///< the file to read
  std::string label;  ///< its name in the page
  /// The base of its figures' file names; made safe for a file name and unique.
  std::string stem;
};

struct ReportRequest {
  std::vector<ReportInput> logs;
  std::string output;          ///< the report directory: made when missing, else updated
  EstimatorSettings settings;  ///< for every log
  /// settle_s, smooth and the estimators' progress.
  ReportOptions options;
  std::optional<eval::TimeWindow> zoom;  ///< every log's zoom window; nothing: the default
  std::string title;                     ///< the page's title; empty: from the labels
  std::string command;                   ///< the command line shown on the page
  std::string version;                   ///< spinroll's version, shown on the page
  /// Told each warning as it arises: a figure without a calibration or an Allan deviation,
  /// gnuplot's messages about a figure it drew. Optional.
  std::function<void(const std::string&)> warn;
  /// Told when the estimators are about to run over log `index`. Optional.
  std::function<void(std::size_t index)> log_started;
  /// Told when the estimators of log `index` have run and been scored. Optional.
  std::function<void(std::size_t index, const LogReport& log)> log_scored;
};

/// What a written report holds.
struct ReportResult {
  ReportResult() = default;
  // `sections` point into `logs`: a copy would point into the original. Moving keeps the
  // vectors' storage, and so the pointers.
  ReportResult(const ReportResult&) = delete;
  ReportResult& operator=(const ReportResult&) = delete;
  ReportResult(ReportResult&&) noexcept = default;
  ReportResult& operator=(ReportResult&&) noexcept = default;

  std::string page;                  ///< the page's path: `output`/report.html
  std::vector<LogReport> logs;       ///< in the order of the request
  std::vector<LogSection> sections;  ///< one a log, pointing into `logs`
};

/// Writes the report of `request` into its output directory, all or nothing.
[[nodiscard]] Outcome write_report(const ReportRequest& request, ReportResult& result);

}  // namespace spinroll::report
