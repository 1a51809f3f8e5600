#include "spinroll/io/estimator_config.hpp"

#include "io/toml_reader.hpp"

namespace spinroll::io {
namespace {

using In = detail::TomlReader::In;

// Other names of configuration keys (docs/formats.md section 6): the names the
// configuration used first, and the scenario's names of the same quantities.
constexpr detail::TomlReader::Alias kAliases[] = {
    {"gyro", "bias_rw_rad_s", "bias_rw_rad_s_sqrt_s"},
    {"gyro", "rate_random_walk", "bias_rw_rad_s_sqrt_s"},
    {"gyro", "scale_rw", "scale_rw_per_sqrt_s"},
    {"gyro", "saturated_rate_rw", "saturated_rate_rw_rad_s_sqrt_s"},
    {"gyro", "range", "range_rad_s"},
    {"accelerometer", "range", "range_m_s2"},
    {"gyro", "arw", "arw_rad_s_sqrt_hz", true},
};

}  // namespace

std::optional<Error> load_estimator_config(const std::string& path, EstimatorSettings& s) {
  detail::TomlReader r(path);
  if (!r.ok()) return r.error();
  r.aliases(kAliases);
  r.sections({"estimator", "gyro", "magnetometer", "gate", "warmup", "accelerometer", "optical",
              "encoder", "limits", "timing"});

  std::string mode = "filter";
  r.get("estimator", "mode", mode, {"filter", "gyro_only", "magnetometer_only"});
  s.mode = mode == "gyro_only"           ? EstimatorMode::gyro_only
           : mode == "magnetometer_only" ? EstimatorMode::magnetometer_only
                                         : EstimatorMode::filter;

  std::string output = "rate";
  r.get("gyro", "output", output, {"rate", "interval_mean"});
  s.gyro.output = output == "interval_mean" ? GyroSettings::Output::interval_mean : GyroSettings::Output::rate;
  r.get("gyro", "delay_s", s.gyro.delay_s, -kMaxDelayS, kMaxDelayS);
  r.get("gyro", "noise_sigma_rad_s", s.gyro.noise_sigma_rad_s, In{"rad/s"}, 0.0, 1e4, true);
  r.get("gyro", "arw_rad_s_sqrt_hz", s.gyro.arw_rad_s_sqrt_hz, In{"rad/s/sqrt(Hz)"}, 0.0, 1e4,
        true);
  r.get("gyro", "scale_rw_per_sqrt_s", s.gyro.scale_rw, In{"1/sqrt(s)"}, 0.0, 10.0);
  r.get("gyro", "bias_rw_rad_s_sqrt_s", s.gyro.bias_rw_rad_s, In{"rad/s/sqrt(s)"}, 0.0, 1e4);
  r.get("gyro", "initial_bias_rad_s", s.gyro.initial_bias_rad_s, In{"rad/s"}, -1e4, 1e4);
  r.get("gyro", "initial_scale_error", s.gyro.initial_scale_error, In{"1"}, -0.9, 10.0);
  r.get("gyro", "initial_bias_sigma_rad_s", s.gyro.initial_bias_sigma_rad_s, In{"rad/s"}, 0.0, 1e4,
        true);
  r.get("gyro", "initial_scale_sigma", s.gyro.initial_scale_sigma, In{"1"}, 0.0, 10.0, true);
  r.get("gyro", "range_rad_s", s.gyro.range_rad_s, In{"rad/s"}, 0.0, 1e8, true);
  r.get("gyro", "detect_saturation", s.gyro.detect_saturation);
  r.get("gyro", "saturated_rate_rw_rad_s_sqrt_s", s.gyro.saturated_rate_rw, In{"rad/s/sqrt(s)"},
        0.0, 1e8, true);

  r.get("magnetometer", "enabled", s.magnetometer.enabled);
  r.get("magnetometer", "noise_sigma", s.magnetometer.noise_sigma, 0.0, 1e15, true);
  r.get("magnetometer", "offset", s.magnetometer.offset);
  r.get("magnetometer", "soft_iron", s.magnetometer.soft_iron);
  std::string calibration = (r.has("magnetometer", "offset") || r.has("magnetometer", "soft_iron")) ? "fixed" : "auto";
  r.get("magnetometer", "calibration", calibration, {"auto", "fixed", "none"});
  s.magnetometer.calibration = calibration == "fixed" ? MagnetometerSettings::Calibration::fixed
                               : calibration == "none" ? MagnetometerSettings::Calibration::none
                                                       : MagnetometerSettings::Calibration::automatic;
  r.get("magnetometer", "expected_strength", s.magnetometer.expected_strength, 0.0, 1e15, true);
  r.get("magnetometer", "disturbance_fraction", s.magnetometer.disturbance_fraction, 0.0, 10.0, true);
  r.get("magnetometer", "recalibrate_after_s", s.magnetometer.recalibrate_after_s, 0.0, 1e10);
  r.get("magnetometer", "refine_every_s", s.magnetometer.refine_every_s, 0.0, 1e10);
  r.get("magnetometer", "refine_window_s", s.magnetometer.refine_window_s, 0.0, 1e10, true);
  r.get("magnetometer", "delay_s", s.magnetometer.delay_s, -1.0, 1.0);
  r.get("magnetometer", "min_field_fraction", s.magnetometer.min_field_fraction, 0.0, 1.0);

  r.get("gate", "sigma", s.gate.sigma, 0.0, 1e6);
  r.get("gate", "reacquire_after_s", s.gate.reacquire_after_s, 0.0, 1e10);

  r.get("warmup", "gyro_samples", s.warmup.gyro_samples, 0, 10000000L);
  r.get("warmup", "mag_samples", s.warmup.mag_samples, 0, 10000000L);
  r.get("warmup", "max_rows", s.warmup.max_rows, 0, 10000000L);

  r.get("accelerometer", "radius_m", s.geometry.accelerometer_radius_m, 0.0, 1e3);
  r.get("accelerometer", "enabled", s.accelerometer.enabled);
  r.get("accelerometer", "noise_sigma_m_s2", s.accelerometer.noise_sigma_m_s2, In{"m/s^2"}, 0.0,
        1e12, true);
  r.get("accelerometer", "range_m_s2", s.accelerometer.range_m_s2, In{"m/s^2"}, 0.0, 1e12, true);
  r.get("accelerometer", "delay_s", s.accelerometer.delay_s, -1.0, 1.0, true);
  r.get("optical", "sensor_angles_deg", s.geometry.light_sensor_angles_deg);
  r.get("optical", "enabled", s.optical.enabled);
  std::string optical_mode = "auto";
  r.get("optical", "mode", optical_mode, {"auto", "events", "resolver"});
  s.optical.mode = optical_mode == "events"     ? OpticalSourceSettings::Mode::events
                   : optical_mode == "resolver" ? OpticalSourceSettings::Mode::resolver
                                                : OpticalSourceSettings::Mode::automatic;
  r.get("optical", "noise_sigma", s.optical.noise_sigma, 0.0, 1e15, true);
  r.get("optical", "delay_s", s.optical.delay_s, -1.0, 1.0);
  r.get("optical", "max_offset_rad", s.optical.max_offset_rad, In{"rad"}, 0.0, 3.0, true);
  std::vector<double> sensors;
  r.get("optical", "sensors", sensors);
  if (r.ok() && r.has("optical", "sensors")) {
    s.optical.use_sensor = {false, false};
    for (const double v : sensors) {
      if (v != 1.0 && v != 2.0) {
        r.fail("optical", "sensors", "lists light sensors by number: [1], [2] or [1, 2]");
        break;
      }
      s.optical.use_sensor[v == 1.0 ? 0 : 1] = true;
    }
  }
  r.get("optical", "source_angle_deg", s.geometry.light_source_angle_deg);
  r.get("encoder", "counts_per_rev", s.geometry.encoder_counts_per_rev, 1, 1000000000L);

  // Plausibility limits of the log's values (docs/limits.md).
  auto& l = s.limits;
  r.get("limits", "time_s", l.time_s, 0.0, 9007199254740992.0, true);
  r.get("limits", "rate_rad_s", l.rate_rad_s, In{"rad/s"}, 0.0, 1e8, true);
  r.get("limits", "acceleration_m_s2", l.acceleration_m_s2, In{"m/s^2"}, 0.0, 1e12, true);
  r.get("limits", "magnetic", l.magnetic, 0.0, 1e15, true);
  r.get("limits", "light", l.light, 0.0, 1e15, true);
  r.get("limits", "encoder_counts", l.encoder_counts, 0.0, 9007199254740992.0, true);
  r.get("limits", "roll_rad", l.roll_rad, 0.0, 1e18, true);
  r.get("limits", "scale_error", l.scale_error, 0.0, 1e6, true);
  // Sample instants from arrival stamps (docs/timing.md).
  auto& t = s.timing;
  std::string restamp(timing::restamp_mode_name(t.mode));
  r.get("timing", "restamp", restamp, {"auto", "on", "off"});
  t.mode = timing::restamp_mode_from_name(restamp).value_or(timing::RestampMode::automatic);
  r.get("timing", "lookahead_s", t.lookahead_s, 1e-3, 3600.0);
  int bursts = static_cast<int>(t.lookahead_bursts);
  r.get("timing", "lookahead_reads", bursts, 1, 1000000L);
  t.lookahead_bursts = static_cast<std::size_t>(bursts);
  r.get("timing", "detect_s", t.detect_s, 1e-3, 3600.0);
  for (std::size_t i = 0; i < timing::kSensorCount; ++i) {
    const std::string key =
        std::string(timing::sensor_name(static_cast<timing::Sensor>(i))) + "_rate_hz";
    r.get("timing", key, t.nominal_rate_hz[i], 0.0, 1e7, true);
  }
  r.finish();
  if (!r.ok()) return r.error();

  if (auto msg = t.validate()) {
    r.fail_check(*msg);
    return r.error();
  }
  if (auto msg = s.validate()) {
    r.fail_check(*msg);
    return r.error();
  }
  return std::nullopt;
}

}  // namespace spinroll::io
