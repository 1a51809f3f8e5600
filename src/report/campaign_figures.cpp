// See campaign_figures.hpp.
#include "spinroll/report/campaign_figures.hpp"

#include <array>
#include <cmath>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "spinroll/report/figure.hpp"

namespace spinroll::report {
namespace {

using campaign::PointSummary;
using campaign::ResultsHeader;

std::string label_of(const ResultsHeader& h, const PointSummary& p) {
  return campaign::point_label(h.grid_keys, p.cells);
}

constexpr const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                                    "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};

/// The distribution of the roll RMS error per grid point: the fraction of runs at or
/// below each RMS (an empirical CDF), one curve per point.
std::string rms_script(const ResultsHeader& h, const std::vector<PointSummary>& points,
                       DataFiles& files) {
  std::string s = script_preamble(kWidth_px, 700);
  s += "set title " +
       gp_string("Roll RMS error after " + g(h.settle_s) + " s, per run (" +
                 std::to_string(h.runs) + " runs)") +
       "\n";
  s += "set xlabel 'roll RMS error, offset removed (deg)'\nset ylabel 'fraction of runs at or "
       "below'\n";
  s += "set yrange [0:1.05]\nset key bottom right opaque box lc rgb '#c0c0c0' font ',10'\n";
  std::vector<Curve> curves;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    std::vector<std::array<double, 2>> xy;
    const double n = static_cast<double>(p.rms_sorted.size());
    for (std::size_t k = 0; k < p.rms_sorted.size(); ++k) {
      xy.push_back({p.rms_sorted[k], static_cast<double>(k) / n});
      xy.push_back({p.rms_sorted[k], static_cast<double>(k + 1) / n});
    }
    const auto file = files.add_xy("rms", xy);
    if (!file) continue;
    curves.push_back({*file, "1:2", line_style(kColours[i % 10], 2.0),
                      i < 12 ? label_of(h, p) + " (p95 " + g(p.rms_p95, 3) + " deg)" : ""});
  }
  if (curves.empty()) return "";
  return s + plot_command(curves) + "\n";
}

/// The roll NEES over time: at each instant the mean over the runs of a point, inside the
/// 95 % band of the mean of that many chi-square(1) values.
std::string nees_script(const ResultsHeader& h, const std::vector<PointSummary>& points,
                        DataFiles& files) {
  std::string s = script_preamble(kWidth_px, 700);
  s += "set title " +
       gp_string("Roll NEES over time, mean over the runs, with its 95 % chi-square band") + "\n";
  s += "set xlabel 'time (s)'\nset ylabel 'mean roll NEES'\nset logscale y\n";
  s += "set key top right opaque box lc rgb '#c0c0c0' font ',10'\n";
  std::vector<Curve> curves;
  // The band of the first point (every point has the same runs unless some failed).
  if (!points.empty()) {
    std::vector<std::array<double, 2>> lo, hi;
    const auto& p = points.front();
    for (std::size_t k = 0; k < p.nees_over_time.size(); ++k) {
      if (p.nees_over_time_runs[k] == 0) continue;
      const double t = h.settle_s + static_cast<double>(k) * h.nees_interval_s;
      const auto [l, u] =
          campaign::chi2_mean_bounds(1.0, static_cast<double>(p.nees_over_time_runs[k]));
      lo.push_back({t, l});
      hi.push_back({t, u});
    }
    const auto lo_file = files.add_xy("band-lo", lo);
    const auto hi_file = files.add_xy("band-hi", hi);
    if (lo_file && hi_file) {
      curves.push_back({*lo_file, "1:2", line_style("#808080", 1.5, " dt 2"),
                        "95 % band of " + std::to_string(p.nees_over_time_runs.front()) + " runs"});
      curves.push_back({*hi_file, "1:2", line_style("#808080", 1.5, " dt 2"), ""});
    }
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    std::vector<std::array<double, 2>> xy;
    for (std::size_t k = 0; k < p.nees_over_time.size(); ++k)
      if (std::isfinite(p.nees_over_time[k]) && p.nees_over_time[k] > 0)
        xy.push_back(
            {h.settle_s + static_cast<double>(k) * h.nees_interval_s, p.nees_over_time[k]});
    const auto file = files.add_xy("nees", xy);
    if (!file) continue;
    curves.push_back(
        {*file, "1:2", line_style(kColours[i % 10], 2.0), i < 12 ? label_of(h, p) : ""});
  }
  if (curves.empty()) return "";
  return s + plot_command(curves) + "\n";
}

}  // namespace

Outcome draw_campaign_figures(const ResultsHeader& header, const std::vector<PointSummary>& points,
                              const TempDir& into, std::vector<std::string>& drawn) {
  TempDir data;
  if (auto e = data.create()) return Outcome::failed(*e);
  DataFiles files(data);
  const std::string rms = rms_script(header, points, files);
  const std::string nees = nees_script(header, points, files);
  if (files.error()) return Outcome::failed(*files.error());
  std::vector<std::string> warnings;
  for (const auto& [script, name] : {std::pair{rms, kRmsFigure}, std::pair{nees, kNeesFigure}}) {
    if (script.empty()) continue;  // no run gave a figure
    Outcome figure = render_script(script, data, into.file(name));
    figure.warnings.insert(figure.warnings.begin(), warnings.begin(), warnings.end());
    if (!figure.ok()) return figure;
    warnings = std::move(figure.warnings);
    drawn.emplace_back(name);
  }
  Outcome done;
  done.warnings = std::move(warnings);
  return done;
}

}  // namespace spinroll::report
