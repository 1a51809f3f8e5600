// What a figure is: stacked panels of curves over time, each panel with its title, y label,
// x window and y axis; the colours of every figure; the texts of titles and keys; the
// figure's file format. gnuplot.hpp turns a figure into a gnuplot script and runs it,
// figures.hpp composes the named figures from the eval data.
#pragma once

#include <cmath>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "spinroll/eval/plot_data.hpp"

namespace spinroll::report {

using eval::Series;
using eval::TimeWindow;

// Colours by role, the same in every figure.
inline constexpr const char* kTruth = "#202020";
inline constexpr const char* kEstimate = "#1f77b4";      // also the first (y) component
inline constexpr const char* kSecond = "#d62728";        // the second (z) component
inline constexpr const char* kThird = "#2ca02c";         // the axial component, the encoder
inline constexpr const char* kMagnetometer = "#ff7f0e";  // magnetometer roll, the baseline
inline constexpr const char* kMarker = "#fbe3b5";        // the zoom window in whole-run panels
// The estimate's health behind whole-run panels (only where it was not ok).
inline constexpr const char* kCoasting = "#e4e4e4";
inline constexpr const char* kInconsistent = "#ffcccc";
inline constexpr const char* kLost = "#dcc3f5";

inline constexpr int kWidth_px = 1200;

/// "T0:T1" in seconds, T0 < T1.
[[nodiscard]] std::optional<TimeWindow> parse_zoom(std::string_view text);

// ---------------------------------------------------------------------------------------
// A figure: panels of curves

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

// ---------------------------------------------------------------------------------------
// Texts

/// Shortest round-trip text of `v`.
[[nodiscard]] std::string number(double v);
/// `v` with at most `digits` significant digits (io::significant_text), for labels.
[[nodiscard]] std::string g(double v, int digits = 6);
/// "12 %".
[[nodiscard]] std::string percent(double fraction);
/// Decimals that resolve a thousandth of `scale` (3 for a unit field, 2 for 20 uT).
[[nodiscard]] int decimals_for(double scale);
/// The last part of a path, for titles.
[[nodiscard]] std::string basename(const std::string& path);
/// "1.000–1.125 s" for titles: enough decimals to tell the ends of the window apart.
[[nodiscard]] std::string window_text(const TimeWindow& w);
/// The error of a zoom window that misses the run, or nothing.
[[nodiscard]] std::optional<std::string> zoom_range_error(const TimeWindow& zoom,
                                                          const TimeWindow& run);
[[nodiscard]] std::string error_title(const std::string& what, const eval::ErrorSummary& e,
                                      double settle_s);

// ---------------------------------------------------------------------------------------
// The figure's file format, from the output's extension

enum class FigureFormat { png, svg, pdf };
[[nodiscard]] const char* to_string(FigureFormat f) noexcept;
/// The format of a figure written to `output`: its extension, `.png`, `.svg` or `.pdf`
/// (any case); PNG for standard output (`-`) and a name without an extension (a device,
/// a FIFO). Nothing for another extension.
[[nodiscard]] std::optional<FigureFormat> figure_format(const std::string& output);
/// The error of an output whose extension names no figure format.
[[nodiscard]] std::string unknown_format_message(const std::string& output);

}  // namespace spinroll::report
