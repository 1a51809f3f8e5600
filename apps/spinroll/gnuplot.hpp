// The figures of `spinroll plot`, shared with `spinroll report`: panels of curves turned
// into a gnuplot script, the curves' data files in a temporary directory, and gnuplot run
// on them with the PNG moved into place only when gnuplot has finished it. The figure
// kinds themselves (draw_*) live in cmd_plot.cpp; both commands draw through them.
#pragma once

#include <CLI/CLI.hpp>
#include <array>
#include <cmath>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "spinroll/eval/calibration_data.hpp"
#include "spinroll/eval/plot_data.hpp"

namespace spinroll::cli::plot {

using eval::Series;
using eval::TimeWindow;

// Colours by role, the same in every figure.
inline constexpr const char* kTruth = "#202020";
inline constexpr const char* kEstimate = "#1f77b4";      // also the first (y) component
inline constexpr const char* kSecond = "#d62728";        // the second (z) component
inline constexpr const char* kThird = "#2ca02c";         // the axial component, the encoder
inline constexpr const char* kMagnetometer = "#ff7f0e";  // magnetometer roll, the baseline
inline constexpr const char* kMarker = "#fbe3b5";        // the zoom window in whole-run panels

inline constexpr int kWidth_px = 1200;

// ---------------------------------------------------------------------------------------
// Options

/// "T0:T1" in seconds, T0 < T1.
[[nodiscard]] std::optional<TimeWindow> parse_zoom(std::string_view text);
/// Checks --zoom T0:T1.
[[nodiscard]] CLI::Validator zoom_validator();
/// A whole number of at least 1.
[[nodiscard]] CLI::Validator count_validator();

// ---------------------------------------------------------------------------------------
// A figure: panels of curves, turned into a gnuplot script

struct Curve {
  std::string file;    ///< data file in the temporary directory (empty: a key entry only)
  std::string using_;  ///< gnuplot `using` columns
  std::string style;   ///< `with ...` and line attributes
  std::string title;   ///< legend entry
};

/// A y axis: the range [lo, hi] in whole tic steps. The script adds room above it for the
/// key, so that the key never hides a curve.
struct Axis {
  double lo{0};
  double hi{1};
  double step{1};
};

/// [lo, hi] padded by 3 % (so that no curve runs along the frame) and widened to whole
/// tic steps: the smallest step of 1, 2 or 5 times a power of ten, and not below
/// `min_step`, that covers the range in at most `max_tics` steps.
[[nodiscard]] Axis nice_axis(double lo, double hi, double min_step = 0.0, int max_tics = 6);

/// The smallest and largest value of some curves, from a time on.
struct Extent {
  double lo{HUGE_VAL};
  double hi{-HUGE_VAL};

  void add(const Series& s, double from_t_s = -HUGE_VAL, bool symmetric = false);
  [[nodiscard]] bool empty() const noexcept { return !(hi >= lo); }
  [[nodiscard]] std::optional<Axis> axis(double min_step = 0.0) const {
    if (empty()) return std::nullopt;
    return nice_axis(lo, hi, min_step);
  }
};

struct Panel {
  std::string title;
  std::string ylabel;
  TimeWindow x;
  std::optional<Axis> y;           ///< nothing: gnuplot's autoscale
  std::vector<std::string> setup;  ///< more commands (markers) for this panel only
  std::vector<Curve> curves;
};

[[nodiscard]] Panel panel(std::string title, std::string ylabel, const TimeWindow& x);

struct Figure {
  std::string title;
  std::vector<Panel> panels;
};

/// Shortest round-trip text of `v`.
[[nodiscard]] std::string number(double v);
/// `v` with at most `digits` significant digits (io::significant_text), for labels.
[[nodiscard]] std::string g(double v, int digits = 6);
/// "12 %".
[[nodiscard]] std::string percent(double fraction);
/// Decimals that resolve a thousandth of `scale` (3 for a unit field, 2 for 20 uT).
[[nodiscard]] int decimals_for(double scale);
/// A gnuplot single-quoted string: no escapes inside except '' for a quote; control
/// characters (a line break would end the command) become spaces.
[[nodiscard]] std::string gp_string(std::string_view s);
/// Lines of text as one gnuplot string expression: 'line 1'."\n".'line 2'.
[[nodiscard]] std::string gp_lines(std::initializer_list<std::string> lines);
[[nodiscard]] std::string line_style(const char* colour, double width_px, const char* extra = "");

// ---------------------------------------------------------------------------------------
// The figure's file format, from the output's extension

enum class FigureFormat { png, svg, pdf };
/// The help text of a figure's -o option.
inline constexpr const char* kFigureOutputHelp =
    "Figure to write: .png, .svg or .pdf (the extension picks the format); - for PNG on "
    "standard output";
[[nodiscard]] const char* to_string(FigureFormat f) noexcept;
/// The format of a figure written to `output`: its extension, `.png`, `.svg` or `.pdf`
/// (any case); PNG for standard output (`-`) and a name without an extension (a device,
/// a FIFO). Nothing for another extension.
[[nodiscard]] std::optional<FigureFormat> figure_format(const std::string& output);
/// check_files() for a figure's inputs and output, and the output's extension: an
/// extension other than .png, .svg and .pdf is a usage error. Prints the error and
/// returns kUsage, or returns kOk.
[[nodiscard]] int check_figure_files(const std::vector<std::string>& inputs,
                                     const std::string& output);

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
/// gnuplot has finished and the file starts as that format does). Prints what went wrong
/// and returns the exit status (docs/formats.md section 5).
int render_script(const std::string& script_text, const TempDir& dir, const std::string& output);
/// render_script() of the figure's script.
int render(const Figure& figure, const TempDir& dir, const std::string& output);

// ---------------------------------------------------------------------------------------
// Texts and markers

void warn_unknown(const std::string& file, const std::vector<std::string>& unknown);
[[nodiscard]] std::string basename(const std::string& path);
/// "1.000–1.125 s" for titles: enough decimals to tell the ends of the window apart.
[[nodiscard]] std::string window_text(const TimeWindow& w);
[[nodiscard]] std::optional<std::string> zoom_range_error(const TimeWindow& zoom,
                                                          const TimeWindow& run);
/// A shaded band marking the zoom window in a whole-run panel, at least a few pixels wide.
[[nodiscard]] std::vector<std::string> zoom_marker(const TimeWindow& zoom, const TimeWindow& run);
/// A dashed vertical line at the settling time, when it lies inside the run.
[[nodiscard]] std::vector<std::string> settle_marker(double t_s, double settle_s,
                                                     const TimeWindow& run);
[[nodiscard]] std::string error_title(const std::string& what, const eval::ErrorSummary& e,
                                      double settle_s);

// ---------------------------------------------------------------------------------------
// The figure kinds (cmd_plot.cpp). Each draws its data into `output` (PNG), all or
// nothing, prints what went wrong and returns the exit status.

/// Fig. 2: a log's signals. `options` as the data were read with (zoom, revolutions).
int draw_signals(const eval::SignalsFigure& data, const eval::PlotOptions& options,
                 const std::string& title, const std::string& output);
/// Fig. 3: an estimate against the truth; `baseline_name` names the baseline's curve.
int draw_estimate(const eval::EstimateFigure& data, const eval::PlotOptions& options,
                  const std::string& baseline_name, const std::string& title,
                  const std::string& output);
/// Fig. 6: the magnetometer calibration picture.
int draw_calibration(const eval::MagnetometerCalibrationResult& data, const std::string& title,
                     const std::string& output);
/// Fig. 7: the roll from the magnetometer alone and from the complex sensor against the
/// reference (truth, encoder), over a zoom window and their errors over the whole run.
int draw_complex(const eval::ComplexFigure& data, const eval::PlotOptions& options,
                 const std::string& title, const std::string& output);

}  // namespace spinroll::cli::plot
