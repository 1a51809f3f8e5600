// The gnuplot backend of the figures (figure.hpp): a figure turned into a gnuplot script,
// the curves' data files in a temporary directory, and gnuplot run on them with the
// figure (PNG, SVG or PDF) moved into place only when gnuplot has finished it.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "spinroll/report/figure.hpp"
#include "spinroll/report/outcome.hpp"

namespace spinroll::report {

// ---------------------------------------------------------------------------------------
// The script

/// A gnuplot single-quoted string: no escapes inside except '' for a quote; control
/// characters (a line break would end the command) become spaces.
[[nodiscard]] std::string gp_string(std::string_view s);
/// Lines of text as one gnuplot string expression: 'line 1'."\n".'line 2'.
[[nodiscard]] std::string gp_lines(std::initializer_list<std::string> lines);
[[nodiscard]] std::string line_style(const char* colour, double width_px, const char* extra = "");

/// The start of every script: the terminal of the format gnuplot's ARG2 names ('png':
/// pngcairo, else png; 'svg': svg; 'pdf': pdfcairo) of `width` x `height` pixels (a PDF
/// page of that size at 72 pixels an inch), the data file function d(name) and the
/// common look.
[[nodiscard]] std::string script_preamble(int width_px, int height_px);
/// The script of a figure of stacked time panels; ARG1 is the data directory (passed on
/// gnuplot's command line, so that no path needs quoting), the PNG goes to standard output.
[[nodiscard]] std::string gnuplot_script(const Figure& figure);
/// The plot command of a panel; a curve without a title stays out of the key.
[[nodiscard]] std::string plot_command(const std::vector<Curve>& curves);

/// A shaded band marking the zoom window in a whole-run panel, at least a few pixels wide.
[[nodiscard]] std::vector<std::string> zoom_marker(const TimeWindow& zoom, const TimeWindow& run);
/// Shaded bands behind a whole-run panel where the estimate was not `ok` (eval::HealthBands),
/// each at least a few pixels wide, and their key entries (one per state present).
[[nodiscard]] std::vector<std::string> health_marker(const std::vector<eval::HealthSpan>& spans,
                                                     const TimeWindow& run);
[[nodiscard]] std::vector<Curve> health_keys(const std::vector<eval::HealthSpan>& spans);
/// A dashed vertical line at the settling time, when it lies inside the run.
[[nodiscard]] std::vector<std::string> settle_marker(double t_s, double settle_s,
                                                     const TimeWindow& run);

// ---------------------------------------------------------------------------------------
// Files: the temporary data directory and the output

/// A directory from mkdtemp, removed with everything in it on destruction.
class TempDir {
 public:
  TempDir() = default;
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  /// `<parent>/<prefix>XXXXXX`, in the system's temporary directory when `parent` is
  /// empty. An error message, or nothing.
  std::optional<std::string> create(const std::string& prefix = "spinroll-plot.",
                                    const std::string& parent = "");
  [[nodiscard]] std::string file(const std::string& name) const { return path_ + "/" + name; }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  /// The directory is no longer temporary (it was moved into place).
  void release() noexcept;

 private:
  std::string path_;
};

/// Writes `text` to `path`; an error message, or nothing.
std::optional<std::string> write_file(const std::string& path, const std::string& text);

/// Collects the curves' data files of a figure.
class DataFiles {
 public:
  explicit DataFiles(const TempDir& dir) : dir_(dir) {}

  /// Writes `series` as "t value" lines; consecutive values more than `break_jump` apart
  /// (a wrapped angle going round) get a blank line between them, so the line breaks there.
  /// Returns the file name, or nothing for an empty series.
  std::optional<std::string> add(const std::string& stem, const Series& series,
                                 double break_jump = HUGE_VAL);
  /// Writes points as "x y" lines; a non-finite point becomes a blank line (a break in
  /// the line through them). Returns the file name, or nothing for no points.
  std::optional<std::string> add_xy(const std::string& stem,
                                    const std::vector<std::array<double, 2>>& points);
  /// The first write error, if any.
  [[nodiscard]] const std::optional<std::string>& error() const noexcept { return error_; }

 private:
  const TempDir& dir_;
  std::size_t files_{0};
  std::optional<std::string> error_;
};

/// Runs gnuplot on a script and writes the figure to `output` in the format of its
/// extension (figure_format()), all or nothing (a temporary file beside it, renamed when
/// gnuplot has finished and the file starts as that format does). On failure the
/// outcome's errors say what went wrong, followed by gnuplot's messages ("gnuplot: ...");
/// on success its warnings are gnuplot's messages.
[[nodiscard]] Outcome render_script(const std::string& script_text, const TempDir& dir,
                                    const std::string& output);
/// render_script() of the figure's script.
[[nodiscard]] Outcome render(const Figure& figure, const TempDir& dir, const std::string& output);

}  // namespace spinroll::report
