// spinroll plot signals LOG.csv -o FIG.png [--title T] [--zoom T0:T1]
// spinroll plot estimate EST.csv --truth LOG.csv -o FIG.png [--baseline EST2.csv] [--title T]
//                        [--settle S] [--zoom T0:T1]
// spinroll plot calibration LOG.csv -o FIG.png [--title T] [--max-points N]
// spinroll plot complex EST.csv --truth LOG.csv -o FIG.png [--baseline MAG.csv] [--title T]
//                       [--settle S] [--zoom T0:T1] [--counts-per-rev N]
// spinroll plot allan LOG.csv -o FIG.png [--title T]
// The seed paper's figures, drawn by gnuplot: Fig. 2 (a log's signals), Fig. 3 (an
// estimate against the truth), Fig. 6 (the magnetometer calibration picture) and Fig. 7
// (the magnetometer alone and the complex sensor against the reference), and the gyro's
// Allan deviation (plot_allan.cpp). FIG's extension (.png, .svg, .pdf) picks the format. The eval
// library reads, decimates and calibrates; this file turns the data into panels of curves, and
// gnuplot.cpp writes them with a gnuplot script to a temporary directory, runs gnuplot,
// and moves the PNG into place only when gnuplot has finished it.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common.hpp"
#include "files.hpp"
#include "gnuplot.hpp"
#include "plot_allan.hpp"
#include "spinroll/core/angle.hpp"
#include "spinroll/eval/calibration_data.hpp"
#include "spinroll/eval/plot_data.hpp"
#include "spinroll/io/number_text.hpp"

namespace spinroll::cli::plot {
namespace {

// ---------------------------------------------------------------------------------------
// Options

struct SignalsOptions {
  std::string log;
  std::string output;
  std::string title;
  std::string zoom;
};

struct EstimatePlotOptions {
  std::string estimate;
  std::string truth;
  std::string baseline;
  std::string output;
  std::string title;
  std::string zoom;
  double settle_s{10.0};
};

// ---------------------------------------------------------------------------------------
// Fig. 2: signals

}  // namespace

int draw_signals(const eval::SignalsFigure& data, const eval::PlotOptions& options,
                 const std::string& title, const std::string& output) {
  TempDir dir;
  if (auto e = dir.create()) {
    print_error(*e);
    return kFailure;
  }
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
  if (files.error()) {
    print_error(*files.error());
    return kFailure;
  }
  if (fig.panels.empty()) {
    print_error("nothing to plot in the zoom window " + window_text(data.zoom));
    return kInvalidData;
  }
  return render(fig, dir, output);
}

namespace {

int run_signals(const SignalsOptions& given) {
  if (const int status = check_figure_files({given.log}, given.output); status != kOk)
    return status;
  SignalsOptions o = given;  // read more than once: standard input is copied once
  if (const int status = copy_stdin({&o.log}); status != kOk) return status;
  eval::PlotOptions options;
  if (!o.zoom.empty()) options.zoom = parse_zoom(o.zoom);
  eval::SignalsFigure data;
  if (auto e = eval::read_signals_figure(o.log, options, data)) return report(*e);
  warn_unknown(o.log, data.unknown_columns);
  if (auto e = zoom_range_error(data.zoom, data.run)) {
    print_error(*e);
    return kUsage;
  }
  const std::string title = o.title.empty() ? "Sensor log " + basename(o.log) + " (" +
                                                  std::to_string(data.rows) + " rows, " +
                                                  window_text(data.run) + ")"
                                            : o.title;
  return draw_signals(data, options, title, o.output);
}

// ---------------------------------------------------------------------------------------
// Fig. 3: estimate against the truth

}  // namespace

int draw_estimate(const eval::EstimateFigure& data, const eval::PlotOptions& options,
                  const std::string& baseline_name, const std::string& title,
                  const std::string& output) {
  const double settle_s = options.settle_s;
  TempDir dir;
  if (auto e = dir.create()) {
    print_error(*e);
    return kFailure;
  }
  DataFiles files(dir);
  Figure fig;
  fig.title = title;
  // Whole-run y axes are fitted to the data after the settling time (when there are any),
  // so that the start-up transient does not flatten the converged part.
  const double settled = data.settle_time_s;
  const bool fit_after_settle = settled > data.run.begin_s && settled < data.run.end_s;
  const std::string fitted =
      fit_after_settle ? " (y axis fitted to t ≥ " + g(settled) + " s)" : std::string();
  const std::vector<std::string> settle = settle_marker(settled, settle_s, data.run);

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
    fig.panels.push_back(std::move(p));
  };
  state_panel("Gyro zero bias b", "gyro bias (rad/s)", "gyro_bias", data.gyro_bias_rad_s,
              data.gyro_bias_true_rad_s, "truth (gyro_bias_true)");
  state_panel("Gyro scale-factor error k", "scale-factor error (1)", "gyro_scale_error",
              data.gyro_scale_error, data.gyro_scale_error_true, "truth (gyro_scale_error_true)");
  if (files.error()) {
    print_error(*files.error());
    return kFailure;
  }
  return render(fig, dir, output);
}

namespace {

int run_estimate(const EstimatePlotOptions& given) {
  if (const int status =
          check_figure_files({given.estimate, given.truth, given.baseline}, given.output);
      status != kOk)
    return status;
  EstimatePlotOptions o = given;  // read more than once: standard input is copied once
  if (const int status = copy_stdin({&o.estimate, &o.truth, &o.baseline}); status != kOk)
    return status;
  eval::PlotOptions options;
  options.settle_s = o.settle_s;
  if (!o.zoom.empty()) options.zoom = parse_zoom(o.zoom);
  eval::EstimateFigure data;
  if (auto e = eval::read_estimate_figure(o.estimate, o.truth, o.baseline, options, data))
    return report(*e);
  warn_unknown(o.truth, data.unknown_columns);
  if (!o.baseline.empty() && !data.has_baseline)
    print_warning("--baseline " + o.baseline +
                  " not drawn: the log has no roll_true to score it against");
  if (auto e = zoom_range_error(data.zoom, data.run)) {
    print_error(*e);
    return kUsage;
  }
  const std::string title =
      o.title.empty()
          ? "Roll estimate " + basename(o.estimate) +
                (data.has_truth ? " against the truth in " : " with the log ") + basename(o.truth)
          : o.title;
  return draw_estimate(data, options, "baseline " + basename(o.baseline), title, o.output);
}

// ---------------------------------------------------------------------------------------
// Fig. 6: the magnetometer calibration picture

struct CalibrationPlotOptions {
  std::string log;
  std::string output;
  std::string title;
  std::size_t max_points{eval::kCalibrationPlotPoints};
};

using Points = std::vector<std::array<double, 2>>;

// Layout in pixels: two square panels side by side.
constexpr int kCalWidth_px = 1400;
constexpr int kCalHeight_px = 840;
constexpr int kCalSquare_px = 560;  // each panel's plot area
constexpr int kCalLeft_px = 100;    // the left panel's tic labels and y label
constexpr int kCalGap_px = 135;     // between the panels: the right panel's tic labels, y label
constexpr int kCalBottom_px = 140;  // x tic labels, x label and two rows of key

/// A square view [cx - half, cx + half] x [cy - half, cy + half].
struct SquareView {
  double cx{0};
  double cy{0};
  double half{1};
};

/// The bounding box of the finite points; empty (lo > hi) without any.
struct Box {
  double lo_y{HUGE_VAL}, hi_y{-HUGE_VAL}, lo_z{HUGE_VAL}, hi_z{-HUGE_VAL};

  void add(const Points& points) {
    for (const auto& p : points) {
      if (!std::isfinite(p[0]) || !std::isfinite(p[1])) continue;
      lo_y = std::min(lo_y, p[0]);
      hi_y = std::max(hi_y, p[0]);
      lo_z = std::min(lo_z, p[1]);
      hi_z = std::max(hi_z, p[1]);
    }
  }
  [[nodiscard]] bool empty() const noexcept { return !(hi_y >= lo_y); }

  /// The square around the box, `margin` of its larger side added on each side.
  [[nodiscard]] SquareView square(double margin) const {
    if (empty()) return {};
    SquareView v;
    v.cx = 0.5 * (lo_y + hi_y);
    v.cy = 0.5 * (lo_z + hi_z);
    v.half = 0.5 * std::max(hi_y - lo_y, hi_z - lo_z) * (1.0 + 2.0 * margin);
    // All points at one place: a view of a per cent of their distance from zero.
    if (!(v.half > 0)) v.half = std::max({0.01 * std::fabs(v.cx), 0.01 * std::fabs(v.cy), 1e-6});
    return v;
  }
};

/// Decimals that resolve a thousandth of `scale` (3 for a unit field, 2 for 20 uT).

const char* verdict_colour(MagVerdict v) {
  switch (v) {
    case MagVerdict::adequate:
      return "#2ca02c";
    case MagVerdict::degraded:
      return "#d98200";
    case MagVerdict::not_usable:
      break;
  }
  return "#d62728";
}

/// The fitted ellipse {h + W^-1 u : |u| = 1}, closed, or nothing for a singular W.
Points ellipse_points(const EllipseCalibration& cal, int steps = 360) {
  const auto& w = cal.soft_iron;
  const double det = w[0] * w[3] - w[1] * w[2];
  if (!(std::fabs(det) > 0) || !std::isfinite(det)) return {};
  Points points;
  points.reserve(static_cast<std::size_t>(steps) + 1);
  for (int i = 0; i <= steps; ++i) {
    const double a = kTwoPi<double> * i / steps;
    const double u = std::cos(a), v = std::sin(a);
    points.push_back({cal.offset[0] + (w[3] * u - w[1] * v) / det,
                      cal.offset[1] + (-w[2] * u + w[0] * v) / det});
  }
  return points;
}

/// The ellipse's two axes through its centre, as two segments.
Points axis_points(const EllipseCalibration& cal) {
  const double t = cal.tilt_deg * kTwoPi<double> / 360.0;
  const double c = std::cos(t), s = std::sin(t);
  const double hy = cal.offset[0], hz = cal.offset[1];
  const double a = cal.semi_major, b = cal.semi_minor;
  const double gap = std::numeric_limits<double>::quiet_NaN();
  return {{hy - a * c, hz - a * s},
          {hy + a * c, hz + a * s},
          {gap, gap},
          {hy + b * s, hz - b * c},
          {hy - b * s, hz + b * c}};
}

Points unit_circle(int steps = 360) {
  Points points;
  for (int i = 0; i <= steps; ++i) {
    const double a = kTwoPi<double> * i / steps;
    points.push_back({std::cos(a), std::sin(a)});
  }
  return points;
}

/// "set xrange/yrange" of a square view.
std::string view_ranges(const SquareView& v) {
  return "set xrange [" + number(v.cx - v.half) + ":" + number(v.cx + v.half) + "]\n" +
         "set yrange [" + number(v.cy - v.half) + ":" + number(v.cy + v.half) + "]";
}

/// Screen margins of a square plot area from `left_px` across, `kCalBottom_px` up, and
/// its key centred under it.
std::string panel_margins(int left_px) {
  const double w = kCalWidth_px, h = kCalHeight_px;
  return "set lmargin at screen " + number(left_px / w) + "\nset rmargin at screen " +
         number((left_px + kCalSquare_px) / w) + "\nset bmargin at screen " +
         number(kCalBottom_px / h) + "\nset tmargin at screen " +
         number((kCalBottom_px + kCalSquare_px) / h) + "\nset key at screen " +
         number((left_px + 0.5 * kCalSquare_px) / w) + ", screen " +
         number((kCalBottom_px - 62) / h);
}

/// The plot command of a panel; a curve without a title stays out of the key.

/// The key entry of a point cloud: the points are too small to show in the key.
Curve cloud_key(const std::string& title) {
  return {"", "", "with points pt 7 ps 0.9 lc rgb '#1f77b4'", title};
}

}  // namespace

int draw_calibration(const eval::MagnetometerCalibrationResult& data, const std::string& title,
                     const std::string& output) {
  const CalibrationPicture& picture = data.picture;
  const MagAdequacy& q = picture.adequacy;
  const std::optional<EllipseCalibration>& cal = picture.calibration;

  TempDir dir;
  if (auto e = dir.create()) {
    print_error(*e);
    return kFailure;
  }
  DataFiles files(dir);
  const std::string raw_title = "Raw samples [mag_y, mag_z] (" +
                                std::to_string(data.raw_points.size()) + " of " +
                                std::to_string(data.samples) + ")";
  // Small, translucent points for a dense cloud; larger, opaque ones for a few samples.
  const std::size_t n_points = std::max<std::size_t>(data.raw_points.size(), 1);
  const bool dense = n_points >= 1000;
  const double point_size =
      std::clamp(0.35 * std::sqrt(2000.0 / static_cast<double>(n_points)), 0.35, 1.0);
  const std::string points_style = "with points pt 7 ps " + g(point_size, 2) + " lc rgb '" +
                                   (dense ? "#701f77b4" : "#1f77b4") + "'";

  std::string s = script_preamble(kCalWidth_px, kCalHeight_px);
  const auto line = [&s](const std::string& text) {
    s += text;
    s += '\n';
  };
  // Each panel's key goes under its x label, clear of the samples: rows of two entries.
  line(
      "set key horizontal maxcols 2 center top Left reverse noopaque nobox samplen 2 width 0 "
      "font ',11'");
  line("set format x '%g'");
  line("set format y '%g'");
  line("set size ratio -1");
  line("set multiplot title " + gp_string(title) + " font 'DejaVu Sans:Bold,15'");

  // Left: the raw samples and the fitted ellipse.
  // A tilt means nothing when the axes are (nearly) equal: then no axes are drawn.
  constexpr double kRoundAxisRatio = 1.005;
  const bool round = cal && cal->axis_ratio() < kRoundAxisRatio;
  Points ellipse, axes, centre;
  if (cal) {
    ellipse = ellipse_points(*cal);
    if (!round) axes = axis_points(*cal);
    centre = {cal->offset};
  }
  Box raw_box;
  raw_box.add(data.raw_points);
  Box view_box = raw_box;
  view_box.add(ellipse);
  const SquareView raw_view = view_box.square(0.07);
  line(panel_margins(kCalLeft_px));
  line("set xlabel 'mag_y (log units)' offset 0,0.3");
  line("set ylabel 'mag_z (log units)' offset 0.5,0");
  line(view_ranges(raw_view));
  std::vector<Curve> left;
  if (auto f = files.add_xy("raw", data.raw_points)) {
    left.push_back({*f, "1:2", points_style, ""});
    left.push_back(cloud_key("samples"));
  }
  if (cal) {
    const double field = cal->field_strength();
    const int dec = decimals_for(field);
    line("set title " +
         gp_lines({raw_title + " and the fitted ellipse",
                   "centre h = (" + io::fixed_text(cal->offset[0], dec) + ", " +
                       io::fixed_text(cal->offset[1], dec) + "), semi-axes " +
                       io::fixed_text(cal->semi_major, dec) + " and " +
                       io::fixed_text(cal->semi_minor, dec),
                   "axis ratio " + io::fixed_text(cal->axis_ratio(), 3) + ", tilt " +
                       io::fixed_text(cal->tilt_deg, 1) +
                       (round ? "° (arbitrary: a circle)" : "° from +y") + ", field strength " +
                       io::fixed_text(field, dec) + " (log units)"}) +
         " font ',11'");
    if (auto f = files.add_xy("ellipse", ellipse))
      left.push_back({*f, "1:2", line_style(kSecond, 2.5), "fitted ellipse"});
    if (auto f = files.add_xy("axes", axes))
      left.push_back({*f, "1:2", line_style(kSecond, 1.2, " dt 2"), "its axes"});
    if (auto f = files.add_xy("centre", centre))
      left.push_back({*f, "1:2",
                      std::string("with points pt 2 ps 2.2 lw 2.5 lc rgb '") + kTruth + "'",
                      "centre h"});
  } else {
    const int dec = decimals_for(raw_view.half);
    const auto span = [&](double lo, double hi) {
      return io::fixed_text(lo, dec) + " to " + io::fixed_text(hi, dec);
    };
    line("set title " +
         gp_lines({raw_title, "no ellipse fitted",
                   "spread: mag_y " + span(raw_box.lo_y, raw_box.hi_y) + ", mag_z " +
                       span(raw_box.lo_z, raw_box.hi_z)}) +
         " font ',11'");
    // Where the calibrated picture would be: the statement, in a frame.
    const double w = kCalWidth_px, h = kCalHeight_px;
    const int x0 = kCalLeft_px + kCalSquare_px + kCalGap_px;
    const double mid_x = (x0 + 0.5 * kCalSquare_px) / w;
    const double mid_y = (kCalBottom_px + 0.5 * kCalSquare_px) / h;
    line("set object 1 rect from screen " + number(x0 / w) + "," + number(kCalBottom_px / h) +
         " to screen " + number((x0 + kCalSquare_px) / w) + "," +
         number((kCalBottom_px + kCalSquare_px) / h) +
         " behind fc rgb '#f6f6f6' fs solid 1.0 border lc rgb '#c0c0c0' dt 2");
    const std::string colour = verdict_colour(q.verdict);
    line("set label 1 'not usable:' at screen " + number(mid_x) + "," + number(mid_y + 40 / h) +
         " center font 'DejaVu Sans:Bold,16' textcolor rgb '" + colour + "' front");
    line("set label 2 " + gp_string(to_string(*picture.failure)) + " at screen " + number(mid_x) +
         "," + number(mid_y + 8 / h) + " center font ',13' textcolor rgb '" + colour + "' front");
    const std::string why =
        *picture.failure == FitFailure::too_few_samples
            ? "The fit needs at least " + g(EllipseFitter::kMinSamples) + " samples, the log has " +
                  std::to_string(data.samples) + ","
            : "No ellipse fits the " + std::to_string(picture.samples) + " samples,";
    line("set label 3 " + gp_lines({why, "so there is no calibration and no calibrated picture."}) +
         " at screen " + number(mid_x) + "," + number(mid_y - 36 / h) +
         " center font ',12' textcolor rgb '#404040' front");
  }
  line(plot_command(left));
  line("unset object");
  line("unset label");

  // Right: the calibrated samples and the unit circle.
  if (cal) {
    Points calibrated;
    calibrated.reserve(data.raw_points.size());
    double extent = 1.0;
    for (const auto& p : data.raw_points) {
      const auto m = cal->apply(p[0], p[1]);
      calibrated.push_back(m);
      if (std::isfinite(m[0]) && std::isfinite(m[1]))
        extent = std::max({extent, std::fabs(m[0]), std::fabs(m[1])});
    }
    const SquareView unit_view{0.0, 0.0, std::max(1.3, 1.08 * extent)};
    const double excess = std::sqrt(
        std::max(0.0, q.radius_rms * q.radius_rms - q.noise_radius_rms * q.noise_radius_rms));
    std::string roughness = "radius RMS " + g(q.radius_rms, 3);
    if (q.radius_rms > 0)
      roughness += ": noise " + g(q.noise_radius_rms, 3) + " (" +
                   percent(q.noise_radius_rms / q.radius_rms) + "), excess " + g(excess, 3);
    roughness += "; coverage " + percent(q.coverage);
    std::string verdict = std::string("verdict: ") + to_string(q.verdict) + " (" + q.reason +
                          "), score " + io::fixed_text(q.score, 2);
    if (q.strength_ratio) verdict += ", strength ratio " + io::fixed_text(*q.strength_ratio, 3);
    line(panel_margins(kCalLeft_px + kCalSquare_px + kCalGap_px));
    line("set title " +
         gp_lines({"Calibrated samples W (m − h) and the unit circle", verdict, roughness}) +
         " font ',11'");
    line("set xlabel 'calibrated y (field = 1)' offset 0,0.3");
    line("set ylabel 'calibrated z (field = 1)' offset 0.5,0");
    line(view_ranges(unit_view));
    line("set label 1 " + gp_string(to_string(q.verdict)) +
         " at graph 0.97, graph 0.955 right font 'DejaVu Sans:Bold,14' textcolor rgb '" +
         verdict_colour(q.verdict) + "' front");
    std::vector<Curve> right;
    if (auto f = files.add_xy("calibrated", calibrated)) {
      right.push_back({*f, "1:2", points_style, ""});
      right.push_back(cloud_key("calibrated samples"));
    }
    if (auto f = files.add_xy("unit_circle", unit_circle()))
      right.push_back({*f, "1:2", line_style(kTruth, 2.0), "unit circle"});
    line(plot_command(right));
    line("unset label");
  }
  line("unset multiplot");
  if (files.error()) {
    print_error(*files.error());
    return kFailure;
  }
  return render_script(s, dir, output);
}

namespace {

int run_calibration(const CalibrationPlotOptions& given) {
  if (const int status = check_figure_files({given.log}, given.output); status != kOk)
    return status;
  CalibrationPlotOptions o = given;  // read more than once: standard input is copied once
  if (const int status = copy_stdin({&o.log}); status != kOk) return status;
  eval::MagnetometerCalibrationResult data;
  if (auto e = eval::magnetometer_calibration(o.log, eval::kCalibrationSamples, o.max_points, data))
    return report(*e);
  if (!data.picture.calibration)
    print_warning(o.log + ": no calibration: " + to_string(*data.picture.failure) +
                  "; the figure shows the raw samples only");
  const std::string title =
      o.title.empty() ? "Magnetometer calibration of " + basename(o.log) : o.title;
  return draw_calibration(data, title, o.output);
}

// ---------------------------------------------------------------------------------------
// Fig. 7: the magnetometer alone and the complex sensor against the reference

struct ComplexPlotOptions {
  std::string estimate;
  std::string truth;
  std::string baseline;
  std::string smoothed;
  std::string output;
  std::string title;
  std::string zoom;
  double settle_s{10.0};
  int counts_per_rev{24};
};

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

int draw_complex(const eval::ComplexFigure& data, const eval::PlotOptions& options,
                 const std::string& title, const std::string& output) {
  const double settle_s = options.settle_s;
  TempDir dir;
  if (auto e = dir.create()) {
    print_error(*e);
    return kFailure;
  }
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
  if (files.error()) {
    print_error(*files.error());
    return kFailure;
  }
  return render(fig, dir, output);
}

namespace {

int run_complex(const ComplexPlotOptions& given) {
  if (const int status =
          check_figure_files({given.estimate, given.baseline, given.truth}, given.output);
      status != kOk)
    return status;
  ComplexPlotOptions o = given;  // read more than once: standard input is copied once
  if (const int status = copy_stdin({&o.estimate, &o.baseline, &o.truth}); status != kOk)
    return status;
  eval::PlotOptions options;
  options.settle_s = o.settle_s;
  options.encoder_counts_per_rev = o.counts_per_rev;
  if (!o.zoom.empty()) options.zoom = parse_zoom(o.zoom);
  eval::ComplexFigure data;
  if (auto e =
          eval::read_complex_figure(o.estimate, o.baseline, o.smoothed, o.truth, options, data))
    return report(*e);
  warn_unknown(o.truth, data.unknown_columns);
  if (auto e = zoom_range_error(data.zoom, data.run)) {
    print_error(*e);
    return kUsage;
  }
  const std::string title =
      o.title.empty()
          ? "Roll from the magnetometer and the complex sensor against the reference: " +
                basename(o.truth)
          : o.title;
  return draw_complex(data, options, title, o.output);
}

// ---------------------------------------------------------------------------------------
// The gyro's Allan deviation

struct AllanPlotOptions {
  std::string log;
  std::string output;
  std::string title;
};

int run_allan(const AllanPlotOptions& o) {
  if (const int status = check_figure_files({o.log}, o.output); status != kOk) return status;
  std::optional<eval::GyroAllan> data;
  if (auto e = eval::log_gyro_allan(o.log, {}, data)) return report(*e);
  if (!data) {
    print_error(display_name(o.log) +
                ": no steady part of the gyro long enough for an Allan deviation (at least " +
                std::to_string(eval::GyroAllanOptions{}.min_samples) +
                " samples without a trend in the rate)");
    return kInvalidData;
  }
  const std::string title =
      o.title.empty() ? "Gyro Allan deviation of " + basename(display_name(o.log)) : o.title;
  return draw_allan(*data, title, o.output);
}

}  // namespace

}  // namespace spinroll::cli::plot

namespace spinroll::cli {

void add_plot(CLI::App& app, int& exit_code) {
  using namespace plot;
  CLI::App* plot = app.add_subcommand(
      "plot", "Draw the seed paper's figures as PNG, SVG or PDF (needs gnuplot)");
  plot->require_subcommand(1);

  auto s = std::make_shared<SignalsOptions>();
  CLI::App* signals = plot->add_subcommand(
      "signals", "Fig. 2: a log's angular rate over the run and its sensors over a zoom window");
  signals->add_option("LOG", s->log, "Sensor log (CSV, docs/formats.md section 2)")->required();
  signals->add_option("-o,--output", s->output, kFigureOutputHelp)->required();
  signals->add_option("--title", s->title, "Figure title (default: from the file name)");
  signals
      ->add_option("--zoom", s->zoom,
                   "Zoom window T0:T1 in seconds (default: 3 revolutions at the median "
                   "rate, from 1 s after the start)")
      ->check(zoom_validator());
  signals->callback([s, &exit_code] { exit_code = run_signals(*s); });

  auto e = std::make_shared<EstimatePlotOptions>();
  CLI::App* estimate = plot->add_subcommand(
      "estimate", "Fig. 3: roll, roll error with its 3-sigma band, gyro bias and scale factor");
  estimate->add_option("ESTIMATE", e->estimate, "Estimate (CSV) written by spinroll estimate")
      ->required();
  estimate->add_option("--truth", e->truth, "The sensor log the estimate was made from")
      ->required();
  estimate->add_option("-o,--output", e->output, kFigureOutputHelp)->required();
  estimate->add_option("--baseline", e->baseline,
                       "A second estimate whose roll error is drawn for comparison, e.g. "
                       "spinroll estimate --baseline magnetometer");
  estimate->add_option("--title", e->title, "Figure title (default: from the file names)");
  estimate
      ->add_option("--settle", e->settle_s,
                   "Seconds from the log's first time stamp until the filter counts as "
                   "settled: the error is summarised, the y axes fitted and the zoom "
                   "window starts from then on")
      ->check(finite_number())
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  estimate
      ->add_option("--zoom", e->zoom,
                   "Zoom window T0:T1 in seconds for the roll panel (default: 3 "
                   "revolutions at the median rate, from the settling time)")
      ->check(zoom_validator());
  estimate->callback([e, &exit_code] { exit_code = run_estimate(*e); });

  auto c = std::make_shared<CalibrationPlotOptions>();
  CLI::App* calibration = plot->add_subcommand(
      "calibration",
      "Fig. 6: the magnetometer calibration picture, raw samples with the fitted ellipse and "
      "the calibrated samples with the unit circle");
  calibration->add_option("LOG", c->log, "Sensor log (CSV) with mag_y and mag_z")->required();
  calibration->add_option("-o,--output", c->output, kFigureOutputHelp)->required();
  calibration->add_option("--title", c->title, "Figure title (default: from the file name)");
  calibration
      ->add_option("--max-points", c->max_points,
                   "Samples drawn in each panel, taken evenly over the log (the fit uses "
                   "up to " +
                       std::to_string(eval::kCalibrationSamples) + ")")
      ->check(count_validator())
      ->capture_default_str();
  calibration->callback([c, &exit_code] { exit_code = run_calibration(*c); });

  auto x = std::make_shared<ComplexPlotOptions>();
  CLI::App* complex = plot->add_subcommand(
      "complex",
      "Fig. 7: the roll from the magnetometer alone and from the complex sensor against the "
      "reference (truth and/or encoder) over a zoom window, and their errors over the run");
  complex->add_option("ESTIMATE", x->estimate, "The complex sensor's estimate (spinroll estimate)")
      ->required();
  complex->add_option("--truth", x->truth, "The sensor log: roll_true when simulated, encoder")
      ->required();
  complex->add_option("-o,--output", x->output, kFigureOutputHelp)->required();
  complex->add_option(
      "--baseline", x->baseline,
      "The magnetometer-alone estimate (spinroll estimate --baseline magnetometer)");
  complex->add_option(
      "--smoothed", x->smoothed,
      "The smoothed estimate (spinroll estimate --smooth), drawn beside the forward one");
  complex->add_option("--title", x->title, "Figure title (default: from the file name)");
  complex
      ->add_option("--settle", x->settle_s,
                   "Seconds from the log's first time stamp until the errors are scored, "
                   "the offsets measured and the zoom window starts")
      ->check(finite_number())
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  complex
      ->add_option("--zoom", x->zoom,
                   "Zoom window T0:T1 in seconds for the roll panel (default: 3 "
                   "revolutions at the median rate, from the settling time)")
      ->check(zoom_validator());
  complex->add_option("--counts-per-rev", x->counts_per_rev, "Encoder counts per revolution")
      ->check(CLI::Range(1, 1000000000))
      ->capture_default_str();
  complex->callback([x, &exit_code] { exit_code = run_complex(*x); });

  auto a = std::make_shared<AllanPlotOptions>();
  CLI::App* allan = plot->add_subcommand(
      "allan",
      "The gyro's overlapping Allan deviation from the log's still or steady part, with the "
      "angle random walk (-1/2 slope at tau = 1 s) and the bias instability (the minimum)");
  allan->add_option("LOG", a->log, "Sensor log (CSV) with gyro_x; - for standard input")
      ->required();
  allan->add_option("-o,--output", a->output, kFigureOutputHelp)->required();
  allan->add_option("--title", a->title, "Figure title (default: from the file name)");
  allan->callback([a, &exit_code] { exit_code = run_allan(*a); });
}

}  // namespace spinroll::cli