// spinroll report, the configuration: the effective estimator settings, each key's value
// as a TOML literal with its origin, and the TOML text `--config` reads back (see
// report.hpp).
#include <algorithm>
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "spinroll/config/estimator_keys.hpp"
#include "spinroll/io/number_format.hpp"
#include "spinroll/io/number_text.hpp"
#include "spinroll/report/report.hpp"

namespace spinroll::report {
namespace {

std::string toml_float(double v) {
  std::string s;
  io::append_shortest(s, v);
  // A TOML float needs a fraction or an exponent: 5 -> 5.0.
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}
template <std::size_t N>
std::string toml_floats(const std::array<double, N>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < N; ++i) s += (i > 0 ? ", " : "") + toml_float(v[i]);
  return s + "]";
}
std::string toml_bool(bool v) {
  return v ? "true" : "false";
}
/// A measured value: six significant digits say all the measurement does.
std::string measured_float(double v) {
  std::string s = io::significant_text(v, 6);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}
template <std::size_t N>
std::string measured_floats(const std::array<double, N>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < N; ++i) s += (i > 0 ? ", " : "") + measured_float(v[i]);
  return s + "]";
}
std::string toml_quoted(const char* v) {
  return std::string("\"") + v + "\"";
}

std::string sensors_list(const std::array<bool, 2>& use) {
  std::string s = "[";
  for (std::size_t i = 0; i < use.size(); ++i)
    if (use[i]) s += (s.size() > 1 ? ", " : "") + std::to_string(i + 1);
  return s + "]";
}

/// A key's value as a TOML literal; "" for an optional key that is not set.
std::string key_text(const config::KeyValue& v) {
  return std::visit(
      [](const auto& x) -> std::string {
        using T = std::remove_cvref_t<decltype(x)>;
        if constexpr (std::is_same_v<T, double>) {
          return toml_float(x);
        } else if constexpr (std::is_same_v<T, std::optional<double>>) {
          return x ? toml_float(*x) : std::string();
        } else if constexpr (std::is_same_v<T, int>) {
          return std::to_string(x);
        } else if constexpr (std::is_same_v<T, bool>) {
          return toml_bool(x);
        } else if constexpr (std::is_same_v<T, std::string>) {
          return toml_quoted(x.c_str());
        } else if constexpr (std::is_same_v<T, std::array<bool, 2>>) {
          return sensors_list(x);
        } else {
          return toml_floats(x);
        }
      },
      v);
}

/// The line of a key that the estimator determines from the log when it is not
/// configured (the noise levels, the delays, a fitted magnetometer calibration); nothing
/// for the other keys and for a configured value.
std::optional<SettingLine> determined_line(const config::EstimatorKey& k,
                                           const EstimatorSettings& s, const Tuning& t) {
  const auto line = [&](std::string value, std::string origin) {
    return SettingLine{std::string(k.section), std::string(k.name), std::move(value),
                       std::move(origin)};
  };
  const auto from_log = [&](const std::optional<double>& configured, std::string measured,
                            TuningSource source) -> std::optional<SettingLine> {
    if (configured) return std::nullopt;
    return line(std::move(measured), to_string(source));
  };
  const std::string key = k.dotted();
  if (key == "gyro.delay_s")
    return from_log(s.gyro.delay_s, measured_float(t.gyro_delay_s), t.gyro_delay_source);
  if (key == "gyro.noise_sigma_rad_s") {
    // The configured angle random walk, and the per-sample sigma it gave as a comment.
    if (s.gyro.arw_rad_s_sqrt_hz)
      return line(measured_float(t.gyro_sigma_rad_s), "from arw_rad_s_sqrt_hz");
    return from_log(s.gyro.noise_sigma_rad_s, measured_float(t.gyro_sigma_rad_s),
                    t.gyro_sigma_source);
  }
  const MagnetometerSettings& m = s.magnetometer;
  if ((key == "magnetometer.offset" || key == "magnetometer.soft_iron") &&
      m.calibration == MagnetometerSettings::Calibration::automatic && t.mag_picture) {
    // Fitted on the first rows: what the estimator started with.
    return line(key == "magnetometer.offset" ? measured_floats(t.mag_calibration.offset)
                                             : measured_floats(t.mag_calibration.soft_iron),
                "measured");
  }
  if (key == "magnetometer.noise_sigma")
    return from_log(m.noise_sigma, measured_float(t.mag_sigma), t.mag_sigma_source);
  if (key == "magnetometer.delay_s")
    return from_log(m.delay_s, measured_float(t.mag_delay_s), t.mag_delay_source);
  // The configuration takes one noise level for both sensors; the estimator measures each.
  if (key == "optical.noise_sigma")
    return from_log(s.optical.noise_sigma, measured_floats(t.light_sigma), t.light_sigma_source);
  if (key == "accelerometer.noise_sigma_m_s2")
    return from_log(s.accelerometer.noise_sigma_m_s2, measured_float(t.acc_sigma_m_s2),
                    t.acc_sigma_source);
  if (key == "accelerometer.delay_s")
    return from_log(s.accelerometer.delay_s, measured_float(t.acc_delay_s), t.acc_delay_source);
  return std::nullopt;
}

}  // namespace

std::vector<SettingLine> effective_settings(const EstimatorSettings& s, const Tuning& t) {
  const EstimatorSettings d;  // the defaults
  // The keys of the table that the report lists, in its order.
  std::vector<const config::EstimatorKey*> keys;
  for (const config::EstimatorKey& k : config::estimator_keys())
    if (k.report_order > 0) keys.push_back(&k);
  std::sort(keys.begin(), keys.end(),
            [](const config::EstimatorKey* a, const config::EstimatorKey* b) {
              return a->report_order < b->report_order;
            });
  std::vector<SettingLine> lines;
  for (const config::EstimatorKey* k : keys) {
    if (auto line = determined_line(*k, s, t)) {
      lines.push_back(std::move(*line));
      continue;
    }
    std::string value = key_text(k->get(s));
    const char* origin = value == key_text(k->get(d)) ? "default" : "configured";
    lines.push_back({std::string(k->section), std::string(k->name), std::move(value), origin});
  }
  return lines;
}

std::string settings_toml(const std::vector<SettingLine>& lines) {
  std::string out;
  std::string section;
  for (const SettingLine& l : lines) {
    if (l.section != section) {
      out += (out.empty() ? "[" : "\n[") + l.section + "]\n";
      section = l.section;
    }
    if (l.value.empty()) {
      out += "# " + l.key + ": not set\n";
    } else if (l.origin == "configured" || l.origin == "default") {
      out += l.key + " = " + l.value + "  # " + l.origin + "\n";
    } else {
      // Determined from the log: configuring it would stop the estimator from doing so.
      out += "# " + l.key + " = " + l.value + "  # " + l.origin + "\n";
    }
  }
  return out;
}

}  // namespace spinroll::report
