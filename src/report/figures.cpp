// See figures.hpp: Fig. 2 (a log's signals), Fig. 3 (an estimate against the truth) and
// Fig. 7 (the magnetometer alone and the complex sensor against the reference) as panels
// of curves over time.
#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <optional>
#include <string>
#include <vector>

#include "spinroll/io/number_text.hpp"
#include "spinroll/report/figures.hpp"
#include "spinroll/report/gnuplot.hpp"

namespace spinroll::report {

// ---------------------------------------------------------------------------------------
// Fig. 2: signals

Outcome draw_signals(const eval::SignalsFigure& data, const eval::PlotOptions& options,
                     const std::string& title, const std::string& output) {
  TempDir dir;
  if (auto e = dir.create()) return Outcome::failed(*e);
  DataFiles files(dir);
  Figure fig;
  fig.title = title;
  std::string zoom_title = "zoom on " + window_text(data.zoom);
  if (!options.zoom && data.median_rate_rad_s && *data.median_rate_rad_s > 0)
    zoom_title += " (" + g(options.zoom_revolutions) + " revolutions at the median rate of " +
                  g(*data.median_rate_rad_s, 4) + " rad/s)";

  struct Component {
    const Series* series;
    const char* name;
    const char* colour;
  };
  // A panel of zoomed curves, when the log has any of them.
  bool zoom_explained = false;
  const auto zoom_panel = [&](const std::string& what, const std::string& ylabel,
                              std::initializer_list<Component> components, bool steps = false) {
    // The first zoom panel says how the window was chosen; the others give the window only.
    Panel p =
        panel(what + ", " + (zoom_explained ? "zoom on " + window_text(data.zoom) : zoom_title),
              ylabel, data.zoom);
    Extent y;
    for (const Component& c : components) {
      const auto f = files.add(c.name, *c.series);
      if (!f) continue;
      y.add(*c.series);
      const std::string style = steps ? "with steps" : "with linespoints pt 7 ps 0.45";
      p.curves.push_back({*f, "1:2", style + " lc rgb '" + c.colour + "' lw 1.5", c.name});
    }
    p.y = y.axis(steps ? 1.0 : 0.0);
    if (p.curves.empty()) return;
    fig.panels.push_back(std::move(p));
    zoom_explained = true;
  };

  {
    Panel p = panel("Angular rate, whole run", "angular rate (rad/s)", data.run);
    Extent y;
    if (auto f = files.add("gyro_x", data.gyro_x_rad_s)) {
      p.curves.push_back({*f, "1:2", line_style(kEstimate, 1.2), "gyro_x (measured)"});
      y.add(data.gyro_x_rad_s);
    }
    if (auto f = files.add("rate_true", data.rate_true_rad_s)) {
      p.curves.push_back({*f, "1:2", line_style(kTruth, 1.6), "rate_true"});
      y.add(data.rate_true_rad_s);
    }
    p.y = y.axis();
    p.setup = zoom_marker(data.zoom, data.run);
    if (!p.curves.empty()) fig.panels.push_back(std::move(p));
  }
  zoom_panel("Magnetometer", "magnetic field (log units)",
             {{&data.mag_y, "mag_y", kEstimate},
              {&data.mag_z, "mag_z", kSecond},
              {&data.mag_x, "mag_x", kThird}});
  zoom_panel("Accelerometer", "specific force (m/s²)",
             {{&data.acc_y_m_s2, "acc_y", kEstimate}, {&data.acc_z_m_s2, "acc_z", kSecond}});
  zoom_panel("Light sensors", "light sensor output (arb. units)",
             {{&data.light_1, "light_1", kEstimate}, {&data.light_2, "light_2", kSecond}});
  zoom_panel("Encoder", "encoder (counts)", {{&data.encoder_counts, "encoder", kThird}}, true);
  if (files.error()) return Outcome::failed(*files.error());
  if (fig.panels.empty()) {
    return Outcome::failed("nothing to plot in the zoom window " + window_text(data.zoom),
                           Status::invalid_data);
  }
  return render(fig, dir, output);
}

// ---------------------------------------------------------------------------------------
// Fig. 3: estimate against the truth

Outcome draw_estimate(const eval::EstimateFigure& data, const eval::PlotOptions& options,
                      const std::string& baseline_name, const std::string& title,
                      const std::string& output) {
  const double settle_s = options.settle_s;
  TempDir dir;
  if (auto e = dir.create()) return Outcome::failed(*e);
  DataFiles files(dir);
  Figure fig;
  fig.title = title;
  // Whole-run y axes are fitted to the data after the settling time (when there are any),
  // so that the start-up transient does not flatten the converged part.
  const double settled = data.settle_time_s;
  const bool fit_after_settle = settled > data.run.begin_s && settled < data.run.end_s;
  const std::string fitted =
      fit_after_settle ? " (y axis fitted to t ≥ " + g(settled) + " s)" : std::string();
  std::vector<std::string> settle = settle_marker(settled, settle_s, data.run);
  // Whole-run panels show where the estimate was not ok behind their curves.
  const std::vector<std::string> bands = health_marker(data.unhealthy, data.run);
  settle.insert(settle.end(), bands.begin(), bands.end());
  const std::vector<Curve> health_key = health_keys(data.unhealthy);
  const auto add_health_key = [&](Panel& p) {
    p.curves.insert(p.curves.end(), health_key.begin(), health_key.end());
  };

  {  // (1) roll over the zoom window
    Panel p =
        panel("Roll, zoom on " + window_text(data.zoom) +
                  (data.roll_mag_deg.empty() ? "" : "; magnetometer roll = atan2(-mag_z, mag_y)"),
              "roll (deg)", data.zoom);
    p.y = Axis{-180, 180, 90};
    if (auto f = files.add("roll_true", data.roll_true_deg, 180.0))
      p.curves.push_back({*f, "1:2", line_style(kTruth, 4.0), "truth (roll_true)"});
    if (auto f = files.add("roll", data.roll_deg, 180.0))
      p.curves.push_back({*f, "1:2", line_style(kEstimate, 1.6), "estimate (roll)"});
    if (auto f = files.add("roll_mag", data.roll_mag_deg, 180.0))
      p.curves.push_back({*f, "1:2",
                          std::string("with points pt 7 ps 0.5 lc rgb '") + kMagnetometer + "'",
                          "magnetometer"});
    fig.panels.push_back(std::move(p));
  }
  const auto error_axis = [&](double settled_extent_deg, std::initializer_list<const Series*> all) {
    if (settled_extent_deg > 0)
      return std::optional<Axis>(nice_axis(-settled_extent_deg, settled_extent_deg));
    Extent y;  // nothing scored after the settling time: fit everything
    for (const Series* s : all) y.add(*s, -HUGE_VAL, true);
    return y.axis();
  };
  const auto error_file = files.add("roll_error", data.roll_error_deg);
  if (data.has_truth && data.has_baseline) {  // (2a) the estimate's error against the baseline's
    Panel p = panel("Roll error (estimate − truth, wrapped) against the baseline, whole run",
                    "roll error (deg)", data.run);
    p.y = error_axis(std::max(data.error.max_abs_deg, data.baseline_error.max_abs_deg),
                     {&data.roll_error_deg, &data.baseline_roll_error_deg});
    p.setup = settle;
    if (auto f = files.add("baseline_error", data.baseline_roll_error_deg))
      p.curves.push_back({*f, "1:2", line_style(kMagnetometer, 1.0),
                          error_title(baseline_name, data.baseline_error, settle_s)});
    if (const auto& f = error_file)
      p.curves.push_back(
          {*f, "1:2", line_style(kEstimate, 1.2), error_title("estimate", data.error, settle_s)});
    add_health_key(p);
    fig.panels.push_back(std::move(p));
  }
  if (data.has_truth) {  // (2) the estimate's error and its 3-sigma band
    Panel p = panel("Roll error (estimate − truth, wrapped) and its 3σ band, whole run" + fitted,
                    "roll error (deg)", data.run);
    p.y = error_axis(std::max(data.error.max_abs_deg, data.roll_3sigma_max_deg),
                     {&data.roll_error_deg, &data.roll_3sigma_deg});
    p.setup = settle;
    if (auto f = files.add("roll_3sigma", data.roll_3sigma_deg))
      p.curves.push_back({*f, "1:(-$2):2",
                          std::string("with filledcurves lc rgb '") + kEstimate + "'",
                          "±3σ (3 roll_sigma)"});
    if (const auto& f = error_file)
      p.curves.push_back(
          {*f, "1:2", line_style(kEstimate, 1.2), error_title("estimate", data.error, settle_s)});
    add_health_key(p);
    fig.panels.push_back(std::move(p));
  }
  // (3), (4) the gyro error states against their truth
  const auto state_panel = [&](const std::string& what, const std::string& ylabel, const char* stem,
                               const Series& estimate, const Series& truth,
                               const char* truth_name) {
    if (estimate.empty()) return;
    Panel p = panel(what + fitted, ylabel, data.run);
    p.setup = settle;
    Extent y;
    const double from = fit_after_settle ? settled : -HUGE_VAL;
    y.add(estimate, from);
    y.add(truth, from);
    p.y = y.axis();
    if (auto f = files.add(std::string(stem) + "_true", truth))
      p.curves.push_back({*f, "1:2", line_style(kTruth, 1.6, " dt 2"), truth_name});
    if (auto f = files.add(stem, estimate))
      p.curves.push_back(
          {*f, "1:2", line_style(kEstimate, 1.4), std::string("estimate (") + stem + ")"});
    add_health_key(p);
    fig.panels.push_back(std::move(p));
  };
  state_panel("Gyro zero bias b", "gyro bias (rad/s)", "gyro_bias", data.gyro_bias_rad_s,
              data.gyro_bias_true_rad_s, "truth (gyro_bias_true)");
  state_panel("Gyro scale-factor error k", "scale-factor error (1)", "gyro_scale_error",
              data.gyro_scale_error, data.gyro_scale_error_true, "truth (gyro_scale_error_true)");
  if (files.error()) return Outcome::failed(*files.error());
  return render(fig, dir, output);
}

// ---------------------------------------------------------------------------------------
// Fig. 7: the magnetometer alone and the complex sensor against the reference

namespace {

/// "complex sensor: rms 0.0357°, max 0.117° after 10 s" for a key.
std::string score_title(const std::string& what, const std::optional<eval::ReferenceScore>& s,
                        double settle_s) {
  if (!s || s->samples == 0) return what;
  return what + ": rms " + g(s->rms_deg, 3) + "°, max " + g(s->max_deg, 3) + "° after " +
         g(settle_s) + " s";
}

/// "+62.35°" for the offsets in titles.
std::string signed_deg(double v) {
  return (v >= 0 ? "+" : "−") + io::fixed_text(std::fabs(v), 2) + "°";
}

}  // namespace

Outcome draw_complex(const eval::ComplexFigure& data, const eval::PlotOptions& options,
                     const std::string& title, const std::string& output) {
  const double settle_s = options.settle_s;
  TempDir dir;
  if (auto e = dir.create()) return Outcome::failed(*e);
  DataFiles files(dir);
  Figure fig;
  fig.title = title;
  const eval::ComplexCurves& complex = data.complex;
  const eval::ComplexCurves* mag = data.magnetometer ? &*data.magnetometer : nullptr;
  const eval::ComplexCurves* smoothed = data.smoothed ? &*data.smoothed : nullptr;
  const std::vector<std::string> settle = settle_marker(data.settle_time_s, settle_s, data.run);

  {  // (1) the roll over the zoom window, the references moved onto the complex sensor's zero
    std::string what = "Roll, zoom on " + window_text(data.zoom);
    if (!options.zoom && data.median_rate_rad_s && *data.median_rate_rad_s > 0)
      what += " (" + g(options.zoom_revolutions) + " revolutions at the median rate of " +
              g(*data.median_rate_rad_s, 4) + " rad/s)";
    Panel p =
        panel(what + "; references moved by the complex sensor's offset", "roll (deg)", data.zoom);
    p.y = Axis{-180, 180, 90};
    if (complex.truth)
      if (auto f = files.add("roll_true", data.roll_true_deg, 180.0))
        p.curves.push_back(
            {*f, "1:2", line_style(kTruth, 4.0),
             "reference: truth (roll_true " + signed_deg(complex.truth->offset_deg) + ")"});
    if (complex.encoder)
      if (auto f = files.add("encoder", data.encoder_deg))
        p.curves.push_back(
            {*f, "1:2", std::string("with points pt 9 ps 1.3 lc rgb '") + kThird + "'",
             "reference: encoder edges (" + signed_deg(complex.encoder->offset_deg) + ")"});
    if (mag != nullptr)
      if (auto f = files.add("roll_mag", mag->roll_deg, 180.0))
        p.curves.push_back({*f, "1:2", line_style(kMagnetometer, 1.6), "magnetometer alone"});
    if (auto f = files.add("roll", complex.roll_deg, 180.0))
      p.curves.push_back(
          {*f, "1:2", line_style(kEstimate, 1.6), "complex sensor (gyro + all sources)"});
    if (smoothed != nullptr)
      if (auto f = files.add("roll_smoothed", smoothed->roll_deg, 180.0))
        p.curves.push_back(
            {*f, "1:2", line_style(kSecond, 1.2), "complex sensor, smoothed offline"});
    fig.panels.push_back(std::move(p));
  }
  // Error axes fitted to the settled errors of both estimates (everything when none).
  using Score = std::optional<eval::ReferenceScore> eval::ComplexCurves::*;
  using ErrorCurve = Series eval::ComplexCurves::*;
  const auto error_panel = [&](const std::string& heading, Score score, ErrorCurve error,
                               const std::string& name) {
    Panel p = panel(heading, "roll error (deg)", data.run);
    double extent = 0;
    Extent all;
    for (const eval::ComplexCurves* c : {&complex, mag, smoothed}) {
      if (c == nullptr) continue;
      if (const auto& sc = c->*score; sc && sc->samples > 0) extent = std::max(extent, sc->max_deg);
      all.add(c->*error, -HUGE_VAL, true);
    }
    p.y = extent > 0 ? std::optional<Axis>(nice_axis(-extent, extent)) : all.axis();
    p.setup = settle;
    if (mag != nullptr)
      if (auto f = files.add("mag_" + name, mag->*error))
        p.curves.push_back({*f, "1:2", line_style(kMagnetometer, 1.0),
                            score_title("magnetometer alone", mag->*score, settle_s)});
    if (auto f = files.add(name, complex.*error))
      p.curves.push_back({*f, "1:2", line_style(kEstimate, 1.2),
                          score_title("complex sensor", complex.*score, settle_s)});
    if (smoothed != nullptr)
      if (auto f = files.add("smoothed_" + name, smoothed->*error))
        p.curves.push_back({*f, "1:2", line_style(kSecond, 1.0),
                            score_title("smoothed offline", smoothed->*score, settle_s)});
    fig.panels.push_back(std::move(p));
  };
  if (data.has_truth)  // (2) the errors against the truth
    error_panel("Roll error against the truth (each with its offset removed), whole run",
                &eval::ComplexCurves::truth, &eval::ComplexCurves::truth_error_deg, "truth_error");
  if (data.has_encoder)  // (3) the errors at the encoder edges
    error_panel("Roll error at the encoder edges (" + std::to_string(data.encoder_edges) +
                    " edges, each estimate with its offset removed), whole run",
                &eval::ComplexCurves::encoder, &eval::ComplexCurves::edge_error_deg, "edge_error");
  if (files.error()) return Outcome::failed(*files.error());
  return render(fig, dir, output);
}

}  // namespace spinroll::report
