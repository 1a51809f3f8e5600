// See figures.hpp: Fig. 6, the magnetometer calibration picture: the raw samples with the
// fitted ellipse and the calibrated samples with the unit circle, two square panels.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "spinroll/core/angle.hpp"
#include "spinroll/io/number_text.hpp"
#include "spinroll/report/figures.hpp"
#include "spinroll/report/gnuplot.hpp"

namespace spinroll::report {
namespace {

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

/// The key entry of a point cloud: the points are too small to show in the key.
Curve cloud_key(const std::string& title) {
  return {"", "", "with points pt 7 ps 0.9 lc rgb '#1f77b4'", title};
}

}  // namespace

Outcome draw_calibration(const eval::MagnetometerCalibrationResult& data, const std::string& title,
                         const std::string& output) {
  const CalibrationPicture& picture = data.picture;
  const MagAdequacy& q = picture.adequacy;
  const std::optional<EllipseCalibration>& cal = picture.calibration;

  TempDir dir;
  if (auto e = dir.create()) return Outcome::failed(*e);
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
  if (files.error()) return Outcome::failed(*files.error());
  return render_script(s, dir, output);
}

}  // namespace spinroll::report
