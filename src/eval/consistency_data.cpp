#include "spinroll/eval/consistency_data.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "spinroll/io/csv_reader.hpp"

namespace spinroll::eval {
namespace {

constexpr double kDeg = 180.0 / 3.14159265358979323846;
// NIS block length: long enough for the chi-square bounds of its mean to be tight.
constexpr std::size_t kBlock = 64;
// Time bins of the sources' timeline.
constexpr std::size_t kShareBins = 400;

/// The standard normal quantile (Acklam's rational approximation, |error| < 1.2e-9).
double normal_quantile(double p) {
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,
                                 -2.759285104469687e+02, 1.383577518672690e+02,
                                 -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02,
                                 -1.556989798598866e+02, 6.680131188771972e+01,
                                 -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01,
                                 -2.400758277161838e+00, -2.549732539343734e+00,
                                 4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01,
                                 2.445134137142996e+00, 3.754408661907416e+00};
  const double lo = 0.02425;
  if (p < lo) {
    const double q = std::sqrt(-2 * std::log(p));
    return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
           ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  if (p > 1 - lo) return -normal_quantile(1 - p);
  const double q = p - 0.5, r = q * q;
  return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
         (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
}

io::Error data_error(const std::string& path, std::size_t line, std::string message) {
  io::Error e;
  e.file = path;
  e.line = line;
  e.message = std::move(message);
  return e;
}

struct Columns {
  std::size_t t{0}, sources{0};
  std::optional<std::size_t> bias, scale, bias_sigma, scale_sigma;
  std::array<std::optional<std::size_t>, 2> innovation, ratio;  // magnetometer, optical
};

/// The share of rows with each bit set, per time bin.
class ShareBins {
 public:
  ShareBins(TimeWindow run, std::size_t bins) : run_(run), bins_(bins) {}
  void add(double t, unsigned bits, std::array<Series, 4>& out) {
    const double span = run_.length_s() > 0 ? run_.length_s() : 1.0;
    const auto bin = std::min(bins_ - 1, static_cast<std::size_t>((t - run_.begin_s) / span *
                                                                  static_cast<double>(bins_)));
    if (bin != bin_ && n_ > 0) flush(out);
    bin_ = bin;
    ++n_;
    for (unsigned k = 0; k < 4; ++k)
      if (bits & (1u << k)) ++set_[k];
  }
  void flush(std::array<Series, 4>& out) {
    if (n_ == 0) return;
    const double span = run_.length_s() > 0 ? run_.length_s() : 1.0;
    const double t =
        run_.begin_s + (static_cast<double>(bin_) + 0.5) / static_cast<double>(bins_) * span;
    for (std::size_t k = 0; k < 4; ++k) {
      out[k].t_s.push_back(t);
      out[k].value.push_back(static_cast<double>(set_[k]) / static_cast<double>(n_));
      set_[k] = 0;
    }
    n_ = 0;
  }

 private:
  TimeWindow run_;
  std::size_t bins_;
  std::size_t bin_{0};
  std::size_t n_{0};
  std::array<std::size_t, 4> set_{};
};

}  // namespace

double chi_square_quantile(double p, double dof) {
  const double z = normal_quantile(p);
  const double h = 2.0 / (9.0 * dof);
  const double c = 1.0 - h + z * std::sqrt(h);
  return dof * std::max(0.0, c * c * c);
}

std::optional<io::Error> read_consistency_figure(const std::string& path, double gate_sigma,
                                                 const PlotOptions& options,
                                                 ConsistencyFigure& fig) {
  fig = ConsistencyFigure{};
  fig.gate_sigma = gate_sigma;
  Columns col;
  const auto open = [&](io::CsvReader& csv, bool select_all) -> std::optional<io::Error> {
    if (auto e = csv.open(path)) return e;
    const auto t = csv.find("t");
    const auto sources = csv.find("sources");
    if (!t || !sources)
      return data_error(path, csv.line(),
                        "not a spinroll estimate: it needs the columns 't' and 'sources'");
    col.t = *t;
    col.sources = *sources;
    csv.select(col.t);
    if (!select_all) return std::nullopt;
    csv.select(col.sources);
    const auto opt = [&](const char* name) {
      const auto c = csv.find(name);
      if (c) csv.select(*c);
      return c;
    };
    col.bias = opt("gyro_bias");
    col.scale = opt("gyro_scale_error");
    col.bias_sigma = opt("gyro_bias_sigma");
    col.scale_sigma = opt("gyro_scale_error_sigma");
    col.innovation = {opt("mag_innovation"), opt("optical_innovation")};
    // Without a gate the test ratios are infinite: no NIS (the columns are not parsed).
    if (gate_sigma > 0.0) col.ratio = {opt("mag_test_ratio"), opt("optical_test_ratio")};
    if (!col.innovation[0] && !col.innovation[1])
      return data_error(path, csv.line(),
                        "the estimate has no innovation columns: write it with --diagnostics");
    return std::nullopt;
  };

  {  // Pass 1: the time span.
    io::CsvReader csv;
    if (auto e = open(csv, false)) return e;
    std::optional<double> first;
    double last = 0;
    for (;;) {
      const io::ReadStatus s = csv.next();
      if (s == io::ReadStatus::error) return csv.error();
      if (s == io::ReadStatus::end) break;
      if (!csv.present(col.t)) continue;
      if (!first) first = csv.value(col.t);
      last = csv.value(col.t);
      ++fig.rows;
    }
    if (!first) return data_error(path, csv.line(), "the estimate has no data rows");
    fig.run = {*first, std::max(last, *first)};
  }

  io::CsvReader csv;
  if (auto e = open(csv, true)) return e;
  const auto decimator = [&] { return EnvelopeDecimator(fig.run, options.max_points); };
  EnvelopeDecimator bias = decimator(), bias3 = decimator(), scale = decimator(),
                    scale3 = decimator();
  std::array<EnvelopeDecimator, 2> nu = {decimator(), decimator()},
                                   bound = {decimator(), decimator()};
  std::array<double, 2> block_sum{}, total_nis{};
  std::array<std::size_t, 2> block_n{}, total_n{}, attempted{}, rejected{};
  std::array<Series, 2> block_means;
  ShareBins share(fig.run, kShareBins);
  const double g2 = gate_sigma * gate_sigma;
  for (;;) {
    const io::ReadStatus s = csv.next();
    if (s == io::ReadStatus::error) return csv.error();
    if (s == io::ReadStatus::end) break;
    const double t = csv.value(col.t);
    const auto bits = csv.present(col.sources) ? static_cast<unsigned>(csv.value(col.sources)) : 0u;
    share.add(t, bits, fig.source_share);
    for (unsigned k = 0; k < 4; ++k)
      if (bits & (1u << k)) ++fig.source_rows[k];
    const auto val = [&](const std::optional<std::size_t>& c) -> std::optional<double> {
      if (!c || !csv.present(*c)) return std::nullopt;
      return csv.value(*c);
    };
    if (const auto b = val(col.bias)) bias.add(t, *b);
    if (const auto b = val(col.bias_sigma)) bias3.add(t, 3.0 * *b);
    if (const auto k = val(col.scale)) scale.add(t, *k);
    if (const auto k = val(col.scale_sigma)) scale3.add(t, 3.0 * *k);
    for (std::size_t i = 0; i < 2; ++i) {
      const auto z = val(col.innovation[i]);
      if (!z) continue;
      ++attempted[i];
      nu[i].add(t, *z * kDeg);
      const auto r = val(col.ratio[i]);
      if (!r) continue;
      if (gate_sigma > 0 && *r > 1.0) ++rejected[i];
      if (!(g2 > 0) || !(*r > 0) || !std::isfinite(*r)) continue;
      const double S = *z * *z / (g2 * *r);
      bound[i].add(t, 3.0 * std::sqrt(S) * kDeg);
      const double nis = g2 * *r;
      block_sum[i] += nis;
      total_nis[i] += nis;
      ++total_n[i];
      if (++block_n[i] == kBlock) {
        block_means[i].t_s.push_back(t);
        block_means[i].value.push_back(block_sum[i] / static_cast<double>(kBlock));
        block_sum[i] = 0;
        block_n[i] = 0;
      }
    }
  }
  share.flush(fig.source_share);
  fig.bias_rad_s = bias.finish();
  fig.bias_3sigma_rad_s = bias3.finish();
  fig.scale = scale.finish();
  fig.scale_3sigma = scale3.finish();
  const char* names[] = {"magnetometer", "optical"};
  for (std::size_t i = 0; i < 2; ++i) {
    if (!col.innovation[i] || attempted[i] == 0) continue;
    InnovationConsistency c;
    c.name = names[i];
    c.samples = attempted[i];
    c.rejected = rejected[i];
    c.innovation_deg = nu[i].finish();
    c.bound_deg = bound[i].finish();
    c.nis_block_mean = std::move(block_means[i]);
    c.block = kBlock;
    const auto b = static_cast<double>(kBlock);
    c.block_lo = chi_square_quantile(0.005, b) / b;
    c.block_hi = chi_square_quantile(0.995, b) / b;
    if (total_n[i] > 0) {
      const auto n = static_cast<double>(total_n[i]);
      c.nis_mean = total_nis[i] / n;
      c.nis_lo = chi_square_quantile(0.005, n) / n;
      c.nis_hi = chi_square_quantile(0.995, n) / n;
    }
    fig.sources.push_back(std::move(c));
  }
  return std::nullopt;
}

}  // namespace spinroll::eval
