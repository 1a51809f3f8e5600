// The self-consistency figure of `spinroll report` for a log without truth or encoder:
// each source's innovations with their 3-sigma bounds and their block-mean NIS against
// its chi-square bounds, the sources used over time, and the gyro error estimates with
// their 3-sigma bands (eval/consistency_data.hpp).
#include <algorithm>
#include <cmath>
#include <string>

#include "spinroll/io/number_text.hpp"
#include "spinroll/report/figures.hpp"
#include "spinroll/report/gnuplot.hpp"

namespace spinroll::report {

namespace {

/// A constant line across the run, as a two-point series.
Series level(const TimeWindow& run, double v) {
  Series s;
  s.t_s = {run.begin_s, run.end_s};
  s.value = {v, v};
  return s;
}

}  // namespace

Outcome draw_consistency(const eval::ConsistencyFigure& data, const std::string& title,
                         const std::string& output) {
  TempDir dir;
  if (auto e = dir.create()) return Outcome::failed(*e);
  DataFiles files(dir);
  Figure fig;
  fig.title = title;
  for (const eval::InnovationConsistency& c : data.sources) {
    {  // the innovations and their bounds
      Panel p = panel("Innovation of the " + c.name + " (" + std::to_string(c.samples) +
                          " updates, " + std::to_string(c.rejected) +
                          " rejected by the gate) and its ±3√S bounds (y axis fitted to the last "
                          "90 % of the run)",
                      "innovation (deg)", data.run);
      // The axis over the last nine tenths of the run: the first innovations, against a
      // roll not known yet, would flatten the rest.
      const double from = data.run.begin_s + 0.1 * data.run.length_s();
      Extent y;
      y.add(c.bound_deg, from, true);
      y.add(c.innovation_deg, from, true);
      p.y = y.axis();
      if (auto f = files.add(c.name + "_bound", c.bound_deg))
        p.curves.push_back(
            {*f, "1:(-$2):2", std::string("with filledcurves lc rgb '") + kThird + "'", "±3√S"});
      if (auto f = files.add(c.name + "_innovation", c.innovation_deg))
        p.curves.push_back({*f, "1:2",
                            "with points pt 7 ps 0.25 lc rgb '" + std::string(kEstimate) + "'",
                            "innovation ν"});
      fig.panels.push_back(std::move(p));
    }
    if (!c.nis_block_mean.empty()) {  // NIS against its chi-square bounds
      std::string t = "NIS ν²/S of the " + c.name + ", mean of " + std::to_string(c.block) +
                      " samples, and its 99 % χ² bounds [" + io::fixed_text(c.block_lo, 2) + ", " +
                      io::fixed_text(c.block_hi, 2) + "]";
      if (c.nis_mean)
        t += "; whole run " + io::fixed_text(*c.nis_mean, 2) + " (bounds " +
             io::fixed_text(c.nis_lo, 3) + "–" + io::fixed_text(c.nis_hi, 3) + ")";
      Panel p = panel(t, "NIS", data.run);
      // From 0 to the upper bound's double, or to the block means' largest (at most 10x
      // the bound: a wildly inconsistent source is clipped, the title gives its mean).
      double top = 2.0 * c.block_hi;
      for (const double v : c.nis_block_mean.value)
        top = std::max(top, std::min(v, 10.0 * c.block_hi));
      p.y = nice_axis(0.0, top);
      if (auto f = files.add(c.name + "_nis_lo", level(data.run, c.block_lo)))
        p.curves.push_back({*f, "1:2", line_style(kTruth, 1.2, " dt 2"), "99 % χ² bounds"});
      if (auto f = files.add(c.name + "_nis_hi", level(data.run, c.block_hi)))
        p.curves.push_back({*f, "1:2", line_style(kTruth, 1.2, " dt 2"), ""});
      if (auto f = files.add(c.name + "_nis", c.nis_block_mean))
        p.curves.push_back({*f, "1:2", line_style(kEstimate, 1.2), "block mean of NIS"});
      fig.panels.push_back(std::move(p));
    }
  }
  {  // the sources used over time
    Panel p = panel(
        "Sources: share of the rows in each time bin with each source's correction (sat.: gyro "
        "saturated)",
        "source", data.run);
    p.y = Axis{0, 4, 1};
    p.setup.push_back("set ytics ('mag' 0.5, 'optical' 1.5, 'acc' 2.5, 'sat.' 3.5)");
    const char* names[] = {"magnetometer", "optical", "accelerometer", "gyro_saturated"};
    const char* colours[] = {kMagnetometer, kEstimate, kThird, kSecond};
    for (std::size_t k = 0; k < 4; ++k) {
      if (data.source_rows[k] == 0) continue;
      Series lane = data.source_share[k];
      for (double& v : lane.value) v = static_cast<double>(k) + 0.1 + 0.8 * v;
      if (auto f = files.add(names[k], lane))
        p.curves.push_back(
            {*f, "1:(" + number(static_cast<double>(k) + 0.1) + "):2",
             std::string("with filledcurves lc rgb '") + colours[k] + "'",
             std::string(names[k]) + " (" + std::to_string(data.source_rows[k]) + " rows)"});
    }
    fig.panels.push_back(std::move(p));
  }
  const auto state_panel = [&](const std::string& what, const std::string& ylabel, const char* stem,
                               const Series& estimate, const Series& three_sigma) {
    if (estimate.empty()) return;
    Panel p = panel(what, ylabel, data.run);
    const bool have_band = three_sigma.size() == estimate.size();
    Extent y;
    // the axis: the estimate over the last nine tenths of the run, with its band
    const double from = data.run.begin_s + 0.1 * data.run.length_s();
    y.add(estimate, from);
    if (have_band) {
      Series lo = estimate, hi = estimate;
      for (std::size_t i = 0; i < estimate.size(); ++i) {
        lo.value[i] -= three_sigma.value[i];
        hi.value[i] += three_sigma.value[i];
      }
      y.add(lo, from);
      y.add(hi, from);
      if (auto f = files.add(std::string(stem) + "_lo", lo)) {
        const std::string lo_file = *f;
        if (auto g2 = files.add(std::string(stem) + "_hi", hi)) {
          p.curves.push_back({lo_file, "1:2", line_style(kEstimate, 0.8, " dt 3"), "±3σ"});
          p.curves.push_back({*g2, "1:2", line_style(kEstimate, 0.8, " dt 3"), ""});
        }
      }
    }
    p.y = y.axis();
    if (auto f = files.add(stem, estimate))
      p.curves.push_back(
          {*f, "1:2", line_style(kEstimate, 1.4), std::string("estimate (") + stem + ")"});
    fig.panels.push_back(std::move(p));
  };
  state_panel("Gyro zero bias b with its 3σ band (y axis fitted to the last 90 % of the run)",
              "gyro bias (rad/s)", "gyro_bias", data.bias_rad_s, data.bias_3sigma_rad_s);
  state_panel(
      "Gyro scale-factor error k with its 3σ band (y axis fitted to the last 90 % of the run)",
      "scale-factor error (1)", "gyro_scale_error", data.scale, data.scale_3sigma);
  if (files.error()) return Outcome::failed(*files.error());
  return render(fig, dir, output);
}

}  // namespace spinroll::report
