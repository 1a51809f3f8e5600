// See allan.hpp.
#include "spinroll/eval/allan.hpp"

#include <algorithm>
#include <cmath>

#include "spinroll/io/number_text.hpp"
#include "spinroll/io/sensor_log.hpp"

namespace spinroll::eval {

std::vector<AllanPoint> overlapping_allan(const std::vector<double>& rate, double rate_hz,
                                          int points_per_decade) {
  std::vector<AllanPoint> curve;
  const std::size_t n = rate.size();
  if (n < 8 || !(rate_hz > 0) || points_per_decade < 1) return curve;
  // The angle, theta_k = sum_{i<k} (y_i - mean) / f: the deviation ignores a constant rate,
  // and removing it keeps the sums small.
  double mean = 0;
  for (const double y : rate) mean += y;
  mean /= static_cast<double>(n);
  const double dt = 1.0 / rate_hz;
  std::vector<double> theta(n + 1, 0.0);
  double sum = 0, carry = 0;  // Kahan: millions of samples
  for (std::size_t i = 0; i < n; ++i) {
    const double term = (rate[i] - mean) * dt - carry;
    const double next = sum + term;
    carry = (next - sum) - term;
    sum = next;
    theta[i + 1] = sum;
  }
  const std::size_t max_m = n / 3;
  std::size_t last = 0;
  for (int k = 0;; ++k) {
    const auto m = static_cast<std::size_t>(
        std::floor(std::pow(10.0, static_cast<double>(k) / points_per_decade) + 1e-9));
    if (m > max_m) break;
    if (m == last) continue;
    last = m;
    const double tau = static_cast<double>(m) * dt;
    const std::size_t terms = n + 1 - 2 * m;  // k = 0 .. N - 2m over the N + 1 angles
    double acc = 0;
    for (std::size_t j = 0; j < terms; ++j) {
      const double d = theta[j + 2 * m] - 2.0 * theta[j + m] + theta[j];
      acc += d * d;
    }
    const double avar = acc / (2.0 * tau * tau * static_cast<double>(terms));
    // Equivalent degrees of freedom of the overlapping estimator for white rate noise
    // (NIST SP 1065, Table 12, white FM), N the number of angles.
    const auto N = static_cast<double>(n + 1);
    const auto md = static_cast<double>(m);
    const double edf = std::max(1.0, (3.0 * (N - 1.0) / (2.0 * md) - 2.0 * (N - 2.0) / N) * 4.0 *
                                         md * md / (4.0 * md * md + 5.0));
    curve.push_back({tau, std::sqrt(avar), m, 1.0 / std::sqrt(2.0 * edf)});
  }
  return curve;
}

std::optional<AllanNoise> read_noise(const std::vector<AllanPoint>& curve) {
  if (curve.empty()) return std::nullopt;
  AllanNoise r;
  std::size_t at_min = 0;
  for (std::size_t i = 1; i < curve.size(); ++i)
    if (curve[i].adev_rad_s < curve[at_min].adev_rad_s) at_min = i;
  r.min_tau_s = curve[at_min].tau_s;
  r.min_adev_rad_s = curve[at_min].adev_rad_s;
  r.bias_instability_rad_s = r.min_adev_rad_s / std::sqrt(2.0 * std::log(2.0) / M_PI);
  r.min_at_end = at_min + 1 == curve.size() && curve.size() > 1;
  // ARW: the points before the minimum whose local slope (to the next point) lies within
  // [-0.75, -0.25], each giving N = sigma sqrt(tau); their mean in logarithms, each point
  // weighted by its estimate's precision (1 / relative sigma^2: the short clusters, where
  // white noise dominates and the estimate is sharp). Without any such point, the first
  // point's.
  double log_sum = 0, weights = 0;
  for (std::size_t i = 0; i + 1 < curve.size() && i < at_min; ++i) {
    const double slope = std::log(curve[i + 1].adev_rad_s / curve[i].adev_rad_s) /
                         std::log(curve[i + 1].tau_s / curve[i].tau_s);
    if (!(slope >= -0.75 && slope <= -0.25)) continue;
    const double w = 1.0 / std::max(1e-12, curve[i].relative_sigma * curve[i].relative_sigma);
    log_sum += w * std::log(curve[i].adev_rad_s * std::sqrt(curve[i].tau_s));
    weights += w;
  }
  r.arw_rad_sqrt_s = weights > 0 ? std::exp(log_sum / weights)
                                 : curve.front().adev_rad_s * std::sqrt(curve.front().tau_s);
  return r;
}

namespace {

/// A trend: a line fit's slope beyond this many standard errors (5: a steady block of a
/// long still log is hardly ever taken for one, p = 6e-7).
constexpr double kTrendSigmas = 5.0;

/// Whether the rates [begin, end) show a trend.
bool trending(const std::vector<double>& t, const std::vector<double>& y, std::size_t begin,
              std::size_t end) {
  const auto n = static_cast<double>(end - begin);
  double mt = 0, my = 0;
  for (std::size_t i = begin; i < end; ++i) {
    mt += t[i];
    my += y[i];
  }
  mt /= n;
  my /= n;
  double stt = 0, sty = 0;
  for (std::size_t i = begin; i < end; ++i) {
    stt += (t[i] - mt) * (t[i] - mt);
    sty += (t[i] - mt) * (y[i] - my);
  }
  if (!(stt > 0)) return false;
  const double slope = sty / stt;
  double ssr = 0;
  for (std::size_t i = begin; i < end; ++i) {
    const double r = y[i] - my - slope * (t[i] - mt);
    ssr += r * r;
  }
  const double sigma2 = ssr / std::max(1.0, n - 2.0);
  const double slope_se = std::sqrt(sigma2 / stt);
  return std::fabs(slope) > kTrendSigmas * slope_se;
}

}  // namespace

std::optional<GyroAllan> gyro_allan(const std::vector<double>& t_s, const std::vector<double>& rate,
                                    const GyroAllanOptions& options) {
  const std::size_t n = std::min(t_s.size(), rate.size());
  if (n < std::max<std::size_t>(options.min_samples, 8)) return std::nullopt;
  std::vector<double> steps(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) steps[i] = t_s[i + 1] - t_s[i];
  std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2),
                   steps.end());
  const double dt = steps[steps.size() / 2];
  if (!(dt > 0)) return std::nullopt;
  const auto block = std::max<std::size_t>(64, static_cast<std::size_t>(options.block_s / dt));
  // The longest run of consecutive blocks without a trend (the last block takes the rest).
  const std::size_t blocks = std::max<std::size_t>(1, n / block);
  std::size_t best_begin = 0, best_len = 0, run_begin = 0;
  for (std::size_t b = 0; b <= blocks; ++b) {
    const bool steady =
        b < blocks && !trending(t_s, rate, b * block, b + 1 == blocks ? n : (b + 1) * block);
    if (steady) continue;
    if (b - run_begin > best_len) {
      best_len = b - run_begin;
      best_begin = run_begin;
    }
    run_begin = b + 1;
  }
  if (best_len == 0) return std::nullopt;
  const std::size_t begin = best_begin * block;
  const std::size_t end = best_begin + best_len == blocks ? n : (best_begin + best_len) * block;
  if (end - begin < options.min_samples) return std::nullopt;
  GyroAllan r;
  r.begin_s = t_s[begin];
  r.end_s = t_s[end - 1];
  r.whole_log = begin == 0 && end == n;
  r.samples = end - begin;
  r.log_samples = n;
  r.rate_hz = 1.0 / dt;
  const std::vector<double> part(rate.begin() + static_cast<std::ptrdiff_t>(begin),
                                 rate.begin() + static_cast<std::ptrdiff_t>(end));
  double mean = 0;
  for (const double y : part) mean += y;
  r.mean_rate_rad_s = mean / static_cast<double>(part.size());
  r.curve = overlapping_allan(part, r.rate_hz, options.points_per_decade);
  const auto noise = read_noise(r.curve);
  if (!noise) return std::nullopt;
  r.noise = *noise;
  return r;
}

namespace {

constexpr double kDeg = 180.0 / M_PI;

}  // namespace

std::string part_text(const GyroAllan& a) {
  if (a.whole_log)
    return "the whole log (steady throughout), " + io::significant_text(a.end_s - a.begin_s, 4) +
           " s, " + std::to_string(a.samples) + " samples at " +
           io::significant_text(a.rate_hz, 4) + " Hz";
  return "the steady part " + io::significant_text(a.begin_s, 6) + "–" +
         io::significant_text(a.end_s, 6) + " s (" + std::to_string(a.samples) + " of the log's " +
         std::to_string(a.log_samples) + " gyro samples at " + io::significant_text(a.rate_hz, 4) +
         " Hz)";
}

std::string arw_text(const AllanNoise& n) {
  return "ARW " + io::significant_text(n.arw_rad_sqrt_s * kDeg * 60.0, 3) + " °/√h (" +
         io::significant_text(n.arw_rad_sqrt_s, 3) + " rad/√s)";
}

std::string bias_instability_text(const AllanNoise& n) {
  return std::string("bias instability ") + (n.min_at_end ? "at most " : "") +
         io::significant_text(n.bias_instability_rad_s * kDeg * 3600.0, 3) + " °/h (" +
         io::significant_text(n.bias_instability_rad_s, 3) +
         " rad/s) at τ = " + io::significant_text(n.min_tau_s, 3) + " s" +
         (n.min_at_end ? ", the curve's end" : "");
}

std::optional<io::Error> log_gyro_allan(const std::string& log_path,
                                        const GyroAllanOptions& options,
                                        std::optional<GyroAllan>& result) {
  result.reset();
  io::SensorLogReader log;
  if (auto e = log.open(log_path)) return e;
  if (!log.has_column(io::Channel::gyro_x)) {
    io::Error e;
    e.kind = io::Error::Kind::data;
    e.file = log_path;
    e.message = "the log has no gyro_x column: no Allan deviation";
    return e;
  }
  std::vector<double> t, rate;
  io::LogRow row;
  for (;;) {
    const io::ReadStatus st = log.next(row);
    if (st == io::ReadStatus::error) return log.error();
    if (st == io::ReadStatus::end) break;
    if (!row.has(io::Channel::gyro_x)) continue;
    t.push_back(row.t_s);
    rate.push_back(row[io::Channel::gyro_x]);
  }
  result = gyro_allan(t, rate, options);
  return std::nullopt;
}

}  // namespace spinroll::eval
