// Shared pieces of the command-line front end: exit codes and error reporting.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "spinroll/estimation/settings.hpp"
#include "spinroll/io/error.hpp"
#include "spinroll/report/outcome.hpp"

namespace spinroll::cli {

/// Exit statuses of docs/formats.md section 5.
/// 4: `estimate --strict` wrote its estimate, but a scored row (after the first `ok` one, or
/// after the first 10 s) was not `ok` (docs/formats.md section 5.3).
enum Exit : int {
  kOk = 0,
  kFailure = 1,
  kUsage = 2,
  kInvalidData = 3,
  kNotHealthy = 4,
  kBrokenPipe = 141,  ///< the output's reader went away: 128 + SIGPIPE, as a shell reports it
};

/// Prints "spinroll: <error>" to stderr; returns 3 for invalid data, 1 otherwise.
int report(const io::Error& error);
/// Prints "spinroll: <message>" to stderr.
void print_error(const std::string& message);
/// --smooth with `estimator.scalar = "float"` (from `config`): the smoother records the
/// double filter. Prints why and returns kUsage, or returns kOk when they go together.
int check_smoothing(bool smooth, const EstimatorSettings& settings, const std::string& config);
/// Prints "spinroll: warning: <message>" to stderr, unless quiet.
void print_warning(const std::string& message);
/// Prints what the report library says about a figure or a report: its warnings, then its
/// input error (as report()) and its errors; returns the exit status it stands for.
int print_outcome(const report::Outcome& outcome);

/// -q, --quiet (any subcommand): no warnings, progress or notes on stderr; errors are
/// still printed and the exit status is the same.
void set_quiet(bool quiet) noexcept;
[[nodiscard]] bool quiet() noexcept;
/// Whether a progress line may be shown: stderr is a terminal and not quiet.
[[nodiscard]] bool show_progress() noexcept;

/// The WMM2025 coefficients shipped with spinroll: $SPINROLL_DATA_DIR, the installed
/// share folder next to the command, or the source tree it was built from.
std::string default_wmm_file();

/// Each subcommand adds itself to the application and sets `exit_code` when it runs.
void add_simulate(CLI::App& app, int& exit_code);
void add_estimate(CLI::App& app, int& exit_code);
void add_evaluate(CLI::App& app, int& exit_code);
void add_calibrate(CLI::App& app, int& exit_code);
void add_plot(CLI::App& app, int& exit_code);
void add_import(CLI::App& app, int& exit_code);
void add_report(CLI::App& app, int& exit_code);
void add_campaign(CLI::App& app, int& exit_code);

}  // namespace spinroll::cli
