// spinroll report, the page: HTML written by hand, every text escaped, the figures
// embedded as data URIs (see report.hpp).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "spinroll/estimation/plausibility.hpp"
#include "spinroll/io/number_text.hpp"
#include "spinroll/report/report.hpp"

namespace spinroll::report {
namespace {

/// A number of the page with `decimals` decimals; "–" where there is none (not finite).
std::string fixed(double v, int decimals) {
  return std::isfinite(v) ? io::fixed_text(v, decimals) : "–";
}
/// The page's values to four significant digits, where no other precision is asked for.
std::string general(double v, int digits = 4) {
  return io::significant_text(v, digits);
}
std::string count(std::uint64_t v) {
  return std::to_string(v);
}

/// Width and height of a PNG image from its IHDR chunk, or nothing.
std::optional<std::array<std::uint32_t, 2>> png_size(std::string_view png) {
  static constexpr std::string_view kSignature{"\x89PNG\r\n\x1a\n", 8};
  if (png.size() < 24 || png.substr(0, 8) != kSignature || png.substr(12, 4) != "IHDR")
    return std::nullopt;
  const auto be32 = [&](std::size_t at) {
    std::uint32_t v = 0;
    for (std::size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<unsigned char>(png[at + i]);
    return v;
  };
  return std::array<std::uint32_t, 2>{be32(16), be32(20)};
}

/// A piece of HTML built up in order.
class Html {
 public:
  /// Markup, written as it is.
  Html& raw(std::string_view markup) {
    out_.append(markup);
    return *this;
  }
  /// Text, escaped.
  Html& text(std::string_view t) {
    out_ += html_escape(t);
    return *this;
  }
  /// <tag attributes>escaped text</tag>.
  Html& element(std::string_view tag, std::string_view t, std::string_view attributes = {}) {
    out_ += '<';
    out_.append(tag);
    if (!attributes.empty()) {
      out_ += ' ';
      out_.append(attributes);
    }
    out_ += '>';
    text(t);
    out_ += "</";
    out_.append(tag);
    out_ += ">";
    return *this;
  }
  [[nodiscard]] std::string take() { return std::move(out_); }

 private:
  std::string out_;
};

/// ` name="escaped value"`.
std::string attribute(std::string_view name, std::string_view value) {
  return std::string(name) + "=\"" + html_escape(value) + "\"";
}

constexpr std::string_view kStyle = R"(
:root { color-scheme: light; }
body { font-family: "DejaVu Sans", system-ui, sans-serif; margin: 0 auto; max-width: 1260px;
       padding: 0 24px 48px; color: #202020; line-height: 1.45; }
h1 { font-size: 1.6em; margin: 24px 0 4px; }
h2 { font-size: 1.3em; margin-top: 40px; border-bottom: 2px solid #1f77b4; padding-bottom: 4px; }
h3 { font-size: 1.08em; margin-top: 28px; }
p.meta, p.note, figcaption, .small { color: #505050; font-size: 0.92em; }
p.warning { color: #8a1f11; border-left: 4px solid #d62728; padding-left: 8px; }
code, pre { font-family: "DejaVu Sans Mono", monospace; font-size: 0.9em; }
pre { background: #f6f6f6; border: 1px solid #ddd; padding: 10px; overflow-x: auto; }
table { border-collapse: collapse; margin: 8px 0 4px; }
th, td { border: 1px solid #d0d0d0; padding: 3px 9px; }
thead th { background: #eef3f8; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
tbody th { text-align: left; font-weight: normal; }
tr.best th { font-weight: bold; }
figure { margin: 18px 0; }
figure img { max-width: 100%; height: auto; border: 1px solid #ddd; }
.verdict { font-weight: bold; padding: 1px 8px; border-radius: 4px; color: #fff; }
.verdict.adequate { background: #2ca02c; }
.verdict.degraded { background: #d98200; }
.verdict.not-usable { background: #d62728; }
nav ul { padding-left: 20px; }
)";

const char* verdict_class(MagVerdict v) {
  switch (v) {
    case MagVerdict::adequate:
      return "adequate";
    case MagVerdict::degraded:
      return "degraded";
    case MagVerdict::not_usable:
      break;
  }
  return "not-usable";
}

void metrics_table(Html& h, const LogReport& log, std::size_t index) {
  const bool truth = log.has_truth, encoder = log.has_encoder;
  h.raw("<table class=\"metrics\" " + attribute("id", "metrics-" + std::to_string(index)) +
        ">\n<thead><tr><th rowspan=\"2\" scope=\"col\">source</th>");
  if (truth) h.raw("<th colspan=\"4\" scope=\"colgroup\">against the truth (roll_true)</th>");
  if (encoder) h.raw("<th colspan=\"4\" scope=\"colgroup\">at the encoder edges</th>");
  if (truth) h.raw("<th colspan=\"2\" scope=\"colgroup\">final gyro errors</th>");
  h.raw("</tr>\n<tr>");
  const auto reference_heads = [&](const char* samples) {
    h.raw(
        "<th scope=\"col\">rms [deg]</th><th scope=\"col\">max [deg]</th>"
        "<th scope=\"col\">offset [deg]</th><th scope=\"col\">");
    h.text(samples).raw("</th>");
  };
  if (truth) reference_heads("rows");
  if (encoder) reference_heads("edges");
  if (truth) h.raw("<th scope=\"col\">bias [rad/s]</th><th scope=\"col\">scale factor</th>");
  h.raw("</tr></thead>\n<tbody>\n");
  const auto cell = [&](const std::string& v) { h.raw("<td class=\"num\">").text(v).raw("</td>"); };
  const auto reference_cells = [&](const std::optional<eval::Evaluation>& s) {
    if (!s || s->samples == 0) {
      for (int i = 0; i < 4; ++i) cell("–");
      return;
    }
    cell(fixed(s->rms_deg, 4));
    cell(fixed(s->max_deg, 4));
    cell(fixed(s->offset_deg, 4));
    cell(std::to_string(s->samples));
  };
  for (const SourceScores& s : log.sources) {
    h.raw("<tr " + attribute("data-source", file_stem(s.source)) +
          (s.source == ReportSource::filter ? " class=\"best\"" : "") + "><th scope=\"row\">")
        .text(to_string(s.source))
        .raw("</th>");
    if (truth) reference_cells(s.truth);
    if (encoder) reference_cells(s.encoder);
    if (truth) {
      std::string bias = "–", scale = "–";
      if (s.truth && s.truth->gyro_bias_error)
        bias = io::exponent_text(*s.truth->gyro_bias_error, 2);
      if (s.truth && s.truth->gyro_scale_error_error)
        scale = io::exponent_text(*s.truth->gyro_scale_error_error, 2);
      cell(bias);
      cell(scale);
    }
    h.raw("</tr>\n");
  }
  h.raw("</tbody></table>\n");
}

void calibration_rows(Html& h, const std::string& what, const CalibrationPicture& p) {
  const MagAdequacy& q = p.adequacy;
  h.raw("<tr><th scope=\"row\">").text(what).raw("</th><td><span ");
  h.raw(attribute("class", std::string("verdict ") + verdict_class(q.verdict)) + ">")
      .text(to_string(q.verdict))
      .raw("</span> ");
  h.text(q.reason);
  h.raw("</td><td class=\"num\">").text(fixed(q.score, 2)).raw("</td>");
  h.raw("<td class=\"num\">").text(std::to_string(p.samples)).raw("</td>");
  if (p.calibration) {
    const EllipseCalibration& c = *p.calibration;
    h.raw("<td>").text("[" + general(c.offset[0]) + ", " + general(c.offset[1]) + "]").raw("</td>");
    h.raw("<td class=\"num\">").text(fixed(c.axis_ratio(), 3)).raw("</td>");
    h.raw("<td class=\"num\">").text(fixed(c.tilt_deg, 1)).raw("</td>");
    h.raw("<td class=\"num\">").text(general(c.field_strength())).raw("</td>");
  } else {
    h.raw("<td colspan=\"4\">")
        .text(p.failure ? to_string(*p.failure) : "no calibration")
        .raw("</td>");
  }
  h.raw("<td class=\"num\">").text(fixed(q.radius_rms, 4)).raw("</td>");
  h.raw("<td class=\"num\">").text(fixed(q.noise_radius_rms, 4)).raw("</td>");
  h.raw("<td class=\"num\">").text(fixed(100.0 * q.coverage, 0) + " %").raw("</td></tr>\n");
}

void calibration_section(Html& h, const LogSection& section) {
  const LogReport& log = *section.log;
  const auto& estimator_picture = log.summary.tuning.mag_picture;
  if (!section.calibration && !estimator_picture) return;
  h.raw("<h3>Magnetometer calibration</h3>\n");
  h.raw("<p class=\"note\">")
      .text(
          "The transverse samples trace an ellipse; the calibration maps it onto the unit circle "
          "and the picture it makes decides how far to trust the magnetometer (adequate: used; "
          "degraded: used with a larger variance; not usable: dropped).");
  h.raw(
      "</p>\n<table class=\"calibration\">\n<thead><tr><th scope=\"col\">fit</th>"
      "<th scope=\"col\">verdict</th><th scope=\"col\">score</th><th scope=\"col\">samples</th>"
      "<th scope=\"col\">hard iron [y, z]</th><th scope=\"col\">axis ratio</th>"
      "<th scope=\"col\">tilt [deg]</th><th scope=\"col\">field</th>"
      "<th scope=\"col\">radius rms</th><th scope=\"col\">noise part</th>"
      "<th scope=\"col\">coverage</th></tr></thead>\n<tbody>\n");
  if (estimator_picture)
    calibration_rows(h, "the estimator's, on its first rows", *estimator_picture);
  if (section.calibration)
    calibration_rows(h, "whole log (the figure)", section.calibration->picture);
  h.raw("</tbody></table>\n");
  if (estimator_picture && log.summary.tuning.mag_variance_scale > 1.0)
    h.raw("<p class=\"note\">")
        .text("Degraded: the magnetometer's variance is multiplied by " +
              general(log.summary.tuning.mag_variance_scale) + ".")
        .raw("</p>\n");
}

void allan_section(Html& h, const LogSection& section) {
  h.raw("<h3>Gyro noise: Allan deviation</h3>\n<p class=\"note\">");
  if (!section.allan) {
    h.text(
         "The gyro has no steady part long enough for an Allan deviation: no stretch of the "
         "log of " +
         std::to_string(eval::GyroAllanOptions{}.min_samples) +
         " samples or more is without a trend in its rate (a spin that changes all the "
         "time).")
        .raw("</p>\n");
    return;
  }
  const eval::GyroAllan& a = *section.allan;
  h.text("The overlapping Allan deviation of gyro_x over " + eval::part_text(a) +
         ", its mean rate removed. The spin's own change of rate is no sensor noise, so only "
         "a part without a trend in the rate is used. " +
         eval::arw_text(a.noise) + " (the −½ slope at τ = 1 s); " +
         eval::bias_instability_text(a.noise) + " (the minimum over 0.664).")
      .raw("</p>\n");
}

void settings_section(Html& h, const LogReport& log, std::size_t index) {
  const std::vector<SettingLine> lines = effective_settings(log.settings, log.summary.tuning);
  h.raw("<h3>Configuration</h3>\n<p class=\"note\">")
      .text(
          "The full filter's effective settings (the baselines run the same settings in "
          "their own mode). Noise levels, the magnetometer calibration and its delay that "
          "are not configured the estimator determines from the log: they are marked "
          "measured (or fallback, where the log did not allow a measurement).")
      .raw("</p>\n");
  h.raw("<table class=\"settings\" " + attribute("id", "settings-" + std::to_string(index)) +
        ">\n<thead><tr><th scope=\"col\">key</th><th scope=\"col\">value</th>"
        "<th scope=\"col\">origin</th></tr></thead>\n<tbody>\n");
  for (const SettingLine& l : lines) {
    h.raw("<tr " + attribute("data-origin", l.origin) + "><th scope=\"row\"><code>")
        .text(l.section + "." + l.key)
        .raw("</code></th><td><code>")
        .text(l.value.empty() ? "(not set)" : l.value)
        .raw("</code></td><td>")
        .text(l.origin)
        .raw("</td></tr>\n");
  }
  h.raw("</tbody></table>\n<details><summary>")
      .text("as an estimator configuration (TOML) for --config")
      .raw("</summary>\n<pre>")
      .text(settings_toml(lines))
      .raw("</pre></details>\n");
}

void run_section(Html& h, const LogReport& log) {
  const Tuning& t = log.summary.tuning;
  const EstimatorCounts& c = log.summary.counts;
  h.raw("<h3>Estimator run (full filter)</h3>\n<table class=\"run\"><tbody>\n");
  const auto row = [&](const std::string& what, const std::string& value) {
    h.raw("<tr><th scope=\"row\">").text(what).raw("</th><td>").text(value).raw("</td></tr>\n");
  };
  row("rows, gyro rows", count(c.rows) + ", " + count(c.gyro_rows));
  row("gyro noise", general(t.gyro_sigma_rad_s) + " rad/s per sample (" +
                        to_string(t.gyro_sigma_source) + "), dt " + general(t.gyro_dt_s) + " s");
  if (const auto& r = log.summary.restamp) {
    for (std::size_t i = 0; i < timing::kSensorCount; ++i) {
      const timing::StreamReport& st = r->streams[i];
      if (st.samples == 0) continue;
      row(std::string(timing::sensor_name(static_cast<timing::Sensor>(i))) + " stamps",
          std::string(st.bursty ? "bursty" : "regular") + "; " +
              (st.restamped ? "instants rebuilt from the arrivals" : "taken as the instants") +
              "; nominal rate " + general(st.nominal_rate_hz) + " Hz (" +
              (st.rate_given ? "configured" : "measured") + "); largest correction " +
              general(1e3 * st.largest_correction_s) + " ms");
    }
  }
  if (c.mag_samples > 0) {
    row("magnetometer noise", general(t.mag_sigma) + " per component (" +
                                  to_string(t.mag_sigma_source) + "), field " +
                                  general(t.mag_field_strength));
    row("gyro delay", general(1e3 * t.gyro_delay_s) + " ms (" + to_string(t.gyro_delay_source) +
                          (t.gyro_delay_refined ? ", against the light sensors' roll" : "") + ")");
    row("accelerometer delay",
        general(1e3 * t.acc_delay_s) + " ms (" + to_string(t.acc_delay_source) + ")");
    row("magnetometer delay",
        general(1e3 * t.mag_delay_s) + " ms (" + to_string(t.mag_delay_source) +
            (t.mag_delay_refined ? ", against the light sensors' roll" : "") + ")");
    row("magnetometer samples", count(c.mag_samples) + ": " + count(c.mag_accepted) + " used, " +
                                    count(c.mag_rejected) + " rejected, " + count(c.mag_weak) +
                                    " weak, " + count(c.mag_disturbed) + " disturbed; " +
                                    count(c.reacquisitions) + " re-acquisitions, " +
                                    count(c.mag_recalibrations) + " re-calibrations, " +
                                    count(c.mag_refinements) + " refinements");
  }
  if (c.optical_events > 0 || c.resolver_updates > 0) {
    row("light noise", general(t.light_sigma[0]) + ", " + general(t.light_sigma[1]) + " (" +
                           to_string(t.light_sigma_source) + ")");
    row("optical", count(c.optical_events) + " events, " + count(c.resolver_updates) +
                       " resolver samples; " + count(c.optical_accepted) + " used, " +
                       count(c.optical_rejected) + " rejected");
  }
  if (c.acc_samples > 0) {
    row("accelerometer noise",
        general(t.acc_sigma_m_s2) + " m/s² (" + to_string(t.acc_sigma_source) + ")");
    row("accelerometer", count(c.acc_samples) + " samples, " + count(c.acc_accepted) + " used, " +
                             count(c.acc_rejected) + " rejected, " + count(c.acc_saturated) +
                             " clipped, " + count(c.acc_rate_updates) + " rate updates");
  }
  if (c.saturations > 0)
    row("gyro saturated", count(c.gyro_saturated) + " rows in " + count(c.saturations) +
                              " episodes (the rate carried by the other sources)");
  const auto& e = log.summary.final_errors;
  row("final state", "bias " + general(e.bias_rad_s, 6) + " rad/s, scale-factor error " +
                         general(e.scale_error, 6) + ", roll sigma " +
                         general(log.summary.final_roll_sigma_rad, 3) + " rad");
  h.raw("</tbody></table>\n");
}

void figure(Html& h, const ReportFigure& f) {
  h.raw("<figure>\n<img " + attribute("src", "data:image/png;base64," + base64_encode(f.png)) +
        " " + attribute("alt", f.alt));
  if (const auto size = png_size(f.png))
    h.raw(" width=\"" + std::to_string((*size)[0]) + "\" height=\"" + std::to_string((*size)[1]) +
          "\"");
  h.raw(">\n<figcaption>").text(f.caption).raw(" (");
  h.raw("<a " + attribute("href", f.file) + ">")
      .text(f.file)
      .raw("</a>)</figcaption>\n</figure>\n");
}

/// Warnings on the full filter's scores against the truth: a roll NEES far from 1 (the
/// filter's sigma does not describe its error: over 3 overconfident, under 1/3 too
/// cautious; the rows are correlated, so the chi-square bounds of independent samples would
/// be far too tight), and a final bias or scale-factor estimate further from the truth than
/// no estimate (zero) is.
void warnings(Html& h, const LogReport& log) {
  const SourceScores* f = log.find(ReportSource::filter);
  if (f == nullptr || !f->truth) return;
  const eval::Evaluation& t = *f->truth;
  std::vector<std::string> lines;
  if (t.roll_nees_mean && (*t.roll_nees_mean > 3.0 || *t.roll_nees_mean < 1.0 / 3.0))
    lines.push_back("The full filter's roll NEES is " + fixed(*t.roll_nees_mean, 2) +
                    " (1 for a consistent filter): its roll_sigma " +
                    (*t.roll_nees_mean > 1.0 ? "understates" : "overstates") +
                    " its error, and the 3-sigma band is not to be trusted.");
  const auto worse = [&](const char* what, const std::optional<double>& final_value,
                         const std::optional<double>& error, const char* unit) {
    if (!final_value || !error) return;
    const double truth = *final_value - *error;
    if (std::fabs(*error) > std::fabs(truth))
      lines.push_back(std::string("The final ") + what + " estimate " + general(*final_value, 3) +
                      unit + " is further from the truth " + general(truth, 3) + unit +
                      " than no estimate (0) would be.");
  };
  worse("gyro bias", t.final_gyro_bias, t.gyro_bias_error, " rad/s");
  worse("scale-factor error", t.final_gyro_scale_error, t.gyro_scale_error_error, "");
  for (const std::string& l : lines) h.raw("<p class=\"note warning\">").text(l).raw("</p>\n");
}

/// What the full filter said of itself: the fraction of its rows in each health state
/// (the bands behind Fig. 3's whole-run panels) and the plausibility checks that failed,
/// each with the key to check.
void health_notes(Html& h, const LogReport& log) {
  const EstimatorCounts& c = log.summary.counts;
  const double rows = static_cast<double>(std::max<std::uint64_t>(c.gyro_rows, 1));
  std::string states;
  for (std::size_t i = 0; i < kHealthStates; ++i) {
    if (c.health_rows[i] == 0) continue;
    const auto state = static_cast<Health>(i);
    states += std::string(states.empty() ? "" : ", ") + std::string(to_string(state)) + " " +
              fixed(100.0 * static_cast<double>(c.health_rows[i]) / rows, 2) + " %";
    if (state != Health::ok) states += " (from t = " + general(c.health_first_t_s[i], 6) + " s)";
  }
  if (!states.empty()) {
    const bool all_ok = c.health_rows[0] == c.gyro_rows;
    h.raw(std::string("<p class=\"note") + (all_ok ? "" : " warning") + "\">")
        .text("Health of the full filter's rows: " + states + "." +
              (all_ok ? std::string()
                      : " The stretches that were not ok are shaded behind Fig. 3's whole-run "
                        "panels (grey coasting, red inconsistent, violet lost)."))
        .raw("</p>\n");
  }
  // What the body did over the log (docs/filter.md "Segments").
  if (log.summary.segments.size() > 1 || log.summary.mag_calibrated_on_spin) {
    const std::string list = describe_segments(log.summary.segments, log.summary.segments_dropped);
    h.raw("<p class=\"note\">")
        .text("Segments of the log: " + list + "." +
              (log.summary.mag_calibrated_on_spin
                   ? " The magnetometer was calibrated on the spinning segments alone and "
                     "corrects the roll only while the body spins."
                   : ""))
        .raw("</p>\n");
  }
  for (const PlausibilityWarning& w : plausibility_warnings(log.summary))
    h.raw("<p class=\"note warning\">").text(w.message + " (check " + w.key + ")").raw("</p>\n");
}

}  // namespace

std::string html_escape(std::string_view text) {
  static constexpr std::string_view kReplacement = "\xEF\xBF\xBD";  // U+FFFD
  std::string out;
  out.reserve(text.size() + text.size() / 8);
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(text[i]); };
  std::size_t i = 0;
  while (i < text.size()) {
    const unsigned char c = byte(i);
    if (c < 0x80) {
      switch (c) {
        case '&':
          out += "&amp;";
          break;
        case '<':
          out += "&lt;";
          break;
        case '>':
          out += "&gt;";
          break;
        case '"':
          out += "&quot;";
          break;
        case '\'':
          out += "&#39;";
          break;
        case '\t':
        case '\n':
          out += static_cast<char>(c);
          break;
        default:
          if (c < 0x20 || c == 0x7f)
            out += kReplacement;
          else
            out += static_cast<char>(c);
      }
      ++i;
      continue;
    }
    // A UTF-8 sequence: its length from the lead byte, the allowed range of its second
    // byte (no overlong forms, no surrogates, nothing above U+10FFFF), then continuations.
    std::size_t length = 0;
    unsigned char lo = 0x80, hi = 0xBF;
    if (c >= 0xC2 && c <= 0xDF) {
      length = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      length = 3;
      if (c == 0xE0) lo = 0xA0;
      if (c == 0xED) hi = 0x9F;
    } else if (c >= 0xF0 && c <= 0xF4) {
      length = 4;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;
    }
    bool valid = length > 0 && i + length <= text.size();
    for (std::size_t k = 1; valid && k < length; ++k) {
      const unsigned char b = byte(i + k);
      valid = k == 1 ? (b >= lo && b <= hi) : (b >= 0x80 && b <= 0xBF);
    }
    if (!valid) {
      out += kReplacement;
      ++i;
      continue;
    }
    out.append(text.substr(i, length));
    i += length;
  }
  return out;
}

std::string base64_encode(std::string_view bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  const auto at = [&](std::size_t k) -> std::uint32_t {
    return static_cast<unsigned char>(bytes[k]);
  };
  for (; i + 3 <= bytes.size(); i += 3) {
    const std::uint32_t v = (at(i) << 16) | (at(i + 1) << 8) | at(i + 2);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  const std::size_t left = bytes.size() - i;
  if (left > 0) {
    const std::uint32_t v = (at(i) << 16) | (left == 2 ? at(i + 1) << 8 : 0u);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += left == 2 ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string report_html(const ReportPage& page) {
  Html h;
  h.raw("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
  h.raw("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
  h.raw("<meta name=\"generator\" " + attribute("content", "spinroll " + page.version) + ">\n");
  h.raw("<link rel=\"icon\" href=\"data:,\">\n");
  h.element("title", page.title).raw("\n<style>").raw(kStyle).raw("</style>\n</head>\n<body>\n");
  h.raw("<header>\n").element("h1", page.title).raw("\n<p class=\"meta\">");
  h.text("spinroll " + page.version + " · ").raw("<code>").text(page.command).raw("</code>");
  h.raw("</p>\n<p class=\"note\">")
      .text("Roll errors are scored from each log's first time stamp plus " +
            general(page.settle_s, 6) +
            " s on, as spinroll evaluate scores them: the offset is the constant difference "
            "between the estimate's zero and the reference's (circular mean of the error); rms "
            "and max are the error with it removed. At an encoder edge the estimate is "
            "interpolated to the edge's time and compared with the edge's angle.")
      .raw("</p>\n</header>\n");
  if (page.logs.size() > 1) {
    h.raw("<nav><ul>\n");
    for (std::size_t i = 0; i < page.logs.size(); ++i)
      h.raw("<li><a " + attribute("href", "#log-" + std::to_string(i + 1)) + ">")
          .text(page.logs[i].log->label)
          .raw("</a></li>\n");
    h.raw("</ul></nav>\n");
  }
  for (std::size_t i = 0; i < page.logs.size(); ++i) {
    const LogSection& section = page.logs[i];
    const LogReport& log = *section.log;
    const std::size_t index = i + 1;
    h.raw("<section class=\"log\" " + attribute("id", "log-" + std::to_string(index)) + ">\n");
    h.element("h2", log.label).raw("\n<p class=\"meta\">");
    std::string references;
    if (log.has_truth) references = "the truth (roll_true)";
    if (log.has_encoder)
      references += std::string(references.empty() ? "" : " and ") + "the encoder";
    h.text("log ").raw("<code>").text(log.log_path).raw("</code>");
    if (references.empty()) {
      h.text(", " + count(log.summary.counts.rows) +
             " rows; no truth and no encoder: nothing to score against.")
          .raw("</p>\n");
      h.raw("<p class=\"note\" id=\"no-reference-" + std::to_string(index) + "\">")
          .text(
              "Without a reference there are no error metrics. The figures show whether the "
              "filter is consistent with itself: each source's innovations against their "
              "3-sigma bounds and their normalised squares (NIS) against the chi-square "
              "bounds, which sources corrected the filter when, and the gyro error estimates "
              "with their 3-sigma bands.")
          .raw("</p>\n");
    } else {
      h.text(", " + count(log.summary.counts.rows) + " rows; scored against " + references + ".")
          .raw("</p>\n");
      h.raw("<h3>Metrics</h3>\n");
      metrics_table(h, log, index);
      warnings(h, log);
      for (const SourceScores& x : log.sources)
        if ((x.truth && x.truth->shorter_than_settle) ||
            (x.encoder && x.encoder->shorter_than_settle)) {
          h.raw("<p class=\"note warning\">")
              .text("The log is shorter than the settling time of " + general(page.settle_s, 6) +
                    " s: every row is scored, the start-up transient included.")
              .raw("</p>\n");
          break;
        }
    }
    health_notes(h, log);
    if (const SourceScores* f = log.find(ReportSource::filter);
        f != nullptr && f->encoder && f->encoder->edge_uncertainty_deg &&
        *f->encoder->edge_uncertainty_deg > 0)
      h.raw("<p class=\"note\">")
          .text(
              "The encoder is sampled, not captured at its edges: an edge's time is the "
              "midpoint between two samples, which makes its angle uncertain by " +
              fixed(*f->encoder->edge_uncertainty_deg, 4) +
              " deg on average (the errors at the edges include it).")
          .raw("</p>\n");
    if (log.find(ReportSource::smoothed) != nullptr)
      h.raw("<p class=\"note\">")
          .text(
              "The smoothed filter is the full filter smoothed over the whole log (Rauch-Tung-"
              "Striebel, offline): each row's roll from the measurements before and after it. "
              "It is drawn beside the forward one in Fig. 7.")
          .raw("</p>\n");
    if (!log.has_magnetometer)
      h.raw("<p class=\"note\">")
          .text("The log has no magnetometer (or it is disabled): no magnetometer-alone row.")
          .raw("</p>\n");
    h.raw("<h3>Figures</h3>\n");
    for (const ReportFigure& f : section.figures) figure(h, f);
    calibration_section(h, section);
    allan_section(h, section);
    settings_section(h, log, index);
    run_section(h, log);
    h.raw("</section>\n");
  }
  h.raw("</body>\n</html>\n");
  return h.take();
}

}  // namespace spinroll::report
