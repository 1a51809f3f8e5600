// See figure.hpp.
#include "spinroll/report/figure.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "spinroll/io/csv_reader.hpp"
#include "spinroll/io/number_format.hpp"
#include "spinroll/io/number_text.hpp"

namespace spinroll::report {

std::optional<TimeWindow> parse_zoom(std::string_view text) {
  const std::size_t colon = text.find(':');
  if (colon == std::string_view::npos) return std::nullopt;
  bool bad_begin = false, bad_end = false;
  const auto begin = io::parse_number(text.substr(0, colon), bad_begin);
  const auto end = io::parse_number(text.substr(colon + 1), bad_end);
  if (!begin || !end || !(*begin < *end)) return std::nullopt;
  return TimeWindow{*begin, *end};
}

// ---------------------------------------------------------------------------------------
// A figure: panels of curves

/// [lo, hi] padded by 3 % (so that no curve runs along the frame) and widened to whole
/// tic steps: the smallest step of 1, 2 or 5 times a power of ten, and not below
/// `min_step`, that covers the range in at most `max_tics` steps.
Axis nice_axis(double lo, double hi, double min_step, int max_tics) {
  const double pad = hi > lo ? 0.03 * (hi - lo) : lo != 0 ? 0.01 * std::fabs(lo) : 1.0;
  lo -= pad;
  hi += pad;
  double magnitude = std::pow(10.0, std::floor(std::log10((hi - lo) / max_tics)));
  for (;; magnitude *= 10.0) {
    for (const double m : {1.0, 2.0, 5.0}) {
      const double step = m * magnitude;
      if (step < min_step) continue;
      const double first = std::floor(lo / step + 1e-9);
      const double last = std::ceil(hi / step - 1e-9);
      if (last - first <= max_tics) return {first * step, last * step, step};
    }
  }
}

void Extent::add(const Series& s, double from_t_s, bool symmetric) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.t_s[i] < from_t_s) continue;
    lo = std::min(lo, symmetric ? -std::fabs(s.value[i]) : s.value[i]);
    hi = std::max(hi, symmetric ? std::fabs(s.value[i]) : s.value[i]);
  }
}

Panel panel(std::string title, std::string ylabel, const TimeWindow& x) {
  Panel p;
  p.title = std::move(title);
  p.ylabel = std::move(ylabel);
  p.x = x;
  return p;
}

std::string number(double v) {
  std::string s;
  io::append_shortest(s, v);
  return s;
}

std::string g(double v, int digits) {
  return io::significant_text(v, digits);
}

const char* to_string(FigureFormat f) noexcept {
  switch (f) {
    case FigureFormat::svg:
      return "svg";
    case FigureFormat::pdf:
      return "pdf";
    case FigureFormat::png:
      break;
  }
  return "png";
}

std::optional<FigureFormat> figure_format(const std::string& output) {
  if (output == "-") return FigureFormat::png;
  std::string ext = std::filesystem::path(output).extension().string();
  if (ext.empty()) return FigureFormat::png;
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".png") return FigureFormat::png;
  if (ext == ".svg") return FigureFormat::svg;
  if (ext == ".pdf") return FigureFormat::pdf;
  return std::nullopt;
}

std::string unknown_format_message(const std::string& output) {
  return output + ": unknown figure format '" + std::filesystem::path(output).extension().string() +
         "': the output's extension names it, one of .png, .svg, .pdf";
}

std::string basename(const std::string& path) {
  return std::filesystem::path(path).filename().string();
}

/// "1.000–1.125 s" for titles: enough decimals to tell the ends of the window apart.
std::string window_text(const TimeWindow& w) {
  const double length = w.length_s();
  const int decimals =
      length > 0 ? std::clamp(2 - static_cast<int>(std::floor(std::log10(length))), 0, 9) : 3;
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.*f–%.*f s", decimals, w.begin_s, decimals, w.end_s);
  return buf;
}

std::optional<std::string> zoom_range_error(const TimeWindow& zoom, const TimeWindow& run) {
  if (zoom.overlaps(run)) return std::nullopt;
  return "--zoom " + window_text(zoom) + " lies outside the log's time span " + window_text(run);
}

std::string error_title(const std::string& what, const eval::ErrorSummary& e, double settle_s) {
  if (e.samples == 0) return what;
  // Fig. 3 draws the error as it is: its constant offset is not removed (evaluate's and
  // the report table's rms and max are with it removed), and the title says so.
  return what + ": rms " + g(e.rms_deg, 3) + "°, max " + g(e.max_abs_deg, 3) + "° after " +
         g(settle_s) + " s, offset not removed";
}

int decimals_for(double scale) {
  if (!(scale > 0) || !std::isfinite(scale)) return 3;
  return std::clamp(3 - static_cast<int>(std::floor(std::log10(scale))), 0, 9);
}

std::string percent(double fraction) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f %%", 100.0 * fraction);
  return buf;
}

}  // namespace spinroll::report
