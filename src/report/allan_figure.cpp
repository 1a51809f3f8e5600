// See figures.hpp: the gyro's Allan deviation.
#include <algorithm>
#include <cmath>
#include <string>

#include "spinroll/io/number_format.hpp"
#include "spinroll/report/figures.hpp"
#include "spinroll/report/gnuplot.hpp"

namespace spinroll::report {
namespace {

constexpr int kAllanWidth_px = 1100;
constexpr int kAllanHeight_px = 800;

}  // namespace

Outcome draw_allan(const eval::GyroAllan& data, const std::string& title,
                   const std::string& output) {
  TempDir dir;
  if (auto e = dir.create()) return Outcome::failed(*e);
  // tau, adev, and the 1-sigma bar's ends.
  std::string points;
  double lo = HUGE_VAL, hi = 0;
  for (const eval::AllanPoint& p : data.curve) {
    const double down = p.adev_rad_s * std::max(0.05, 1.0 - p.relative_sigma);
    const double up = p.adev_rad_s * (1.0 + p.relative_sigma);
    for (const double v : {p.tau_s, p.adev_rad_s, down, up}) {
      io::append_shortest(points, v);
      points += ' ';
    }
    points.back() = '\n';
    lo = std::min(lo, down);
    hi = std::max(hi, up);
  }
  if (auto e = write_file(dir.file("allan.dat"), points)) return Outcome::failed(*e);
  const eval::AllanNoise& n = data.noise;
  const double tau_lo = data.curve.front().tau_s, tau_hi = data.curve.back().tau_s;
  lo = std::min(lo, n.arw_rad_sqrt_s / std::sqrt(tau_hi));
  hi = std::max(hi, n.arw_rad_sqrt_s / std::sqrt(tau_lo));

  std::string s = script_preamble(kAllanWidth_px, kAllanHeight_px);
  const auto line = [&s](const std::string& text) {
    s += text;
    s += '\n';
  };
  line("set title " +
       gp_lines({title, "from " + eval::part_text(data) + ", mean rate " +
                            g(data.mean_rate_rad_s, 5) + " rad/s removed"}) +
       " font ',12'");
  line("set logscale xy");
  line("set format x '%g'");
  line("set format y '%.0e'");
  line("set xlabel 'cluster time τ (s)'");
  line("set ylabel 'Allan deviation σ(τ) (rad/s)'");
  line("set grid xtics ytics mxtics mytics ls 100, ls 100");
  line("set xrange [" + number(tau_lo / 1.3) + ":" + number(tau_hi * 1.3) + "]");
  line("set yrange [" + number(lo / 2.0) + ":" + number(hi * 2.0) + "]");
  line("set key bottom left opaque box lc rgb '#c0c0c0' font ',11'");
  line("N = " + number(n.arw_rad_sqrt_s));
  // The readings, marked on the curve (N on the -1/2 line at tau = 1 s, the minimum) and
  // written in the top right corner, clear of the curve that falls from the top left.
  line("set object 1 circle at " + number(n.min_tau_s) + "," + number(n.min_adev_rad_s) +
       " size screen 0.006 fc rgb '" + kSecond + "' fs solid front");
  line("set label 1 " + gp_string(eval::bias_instability_text(n)) +
       " at graph 0.98, graph 0.95 right font ',11' textcolor rgb '" + kSecond + "' front");
  if (tau_lo <= 1.0 && tau_hi >= 1.0)
    line("set object 2 circle at 1," + number(n.arw_rad_sqrt_s) + " size screen 0.006 fc rgb '" +
         kMagnetometer + "' fs solid front");
  line("set label 2 " + gp_string(eval::arw_text(n) + " (the −½ line at τ = 1 s)") +
       " at graph 0.98, graph 0.9 right font ',11' textcolor rgb '" + kMagnetometer + "' front");
  line("plot d('allan.dat') using 1:2:3:4 with yerrorbars pt 7 ps 0.8 lc rgb '" +
       std::string(kEstimate) + "' title 'overlapping Allan deviation, 1σ bars', \\");
  line("     d('allan.dat') using 1:2 with lines lc rgb '" + std::string(kEstimate) +
       "' lw 1.5 notitle, \\");
  line("     N / sqrt(x) with lines dt 2 lw 1.5 lc rgb '" + std::string(kMagnetometer) +
       "' title 'angle random walk, slope −½'");
  return render_script(s, dir, output);
}

}  // namespace spinroll::report
