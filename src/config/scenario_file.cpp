#include "spinroll/config/scenario_file.hpp"

#include <array>
#include <cmath>
#include <utility>

#include "config/scenario_overrides.hpp"
#include "io/toml_reader.hpp"

namespace spinroll::config {
namespace {

using io::detail::TomlReader;

// Other names of scenario keys (docs/formats.md section 6): the names without a unit that
// the scenarios used first, and datasheet names that take a value with its unit.
constexpr TomlReader::Alias kAliases[] = {
    {"gyro", "range", "range_rad_s"},
    {"gyro", "lsb", "lsb_rad_s"},
    {"gyro", "rate_random_walk", "bias_rw_rad_s_sqrt_s"},
    {"gyro", "noise_variance", "noise_variance_rad2_s2"},
    {"accelerometer", "range", "range_m_s2"},
    {"accelerometer", "lsb", "lsb_m_s2"},
    {"gyro", "bias", "bias_rad_s", true},
    {"gyro", "arw", "arw_rad_s_sqrt_hz", true},
    {"gyro", "bias_instability", "bias_instability_rad_s", true},
    {"gyro", "g_sensitivity", "g_sensitivity_rad_s_per_m_s2", true},
    {"gyro", "bias_temperature", "bias_temperature_rad_s_per_k", true},
    {"gyro", "scale_error_temperature", "scale_error_temperature_per_k", true},
};

// A sensor's sampling and chain; `unit`: the unit of its range and step, in their names
// ("range_rad_s"); empty: the sensor's own output unit ("range").
void read_chain(TomlReader& r, std::string_view section, sim::SensorChain& c,
                std::string_view unit = {}, std::string_view suffix = {}) {
  r.get(section, "enabled", c.enabled);
  r.get(section, "rate_hz", c.rate_hz, 0.0, 1e7, true);
  r.get(section, "phase_s", c.phase_s, 0.0, 1.0);
  r.get(section, "latency_s", c.latency_s, 0.0, 1.0);
  r.get(section, "lowpass_hz", c.lowpass_hz, 0.0);
  const std::string range = "range" + std::string(suffix), lsb = "lsb" + std::string(suffix);
  r.get(section, range, c.range, TomlReader::In{unit}, 0.0, 1e300, true);
  r.get(section, lsb, c.lsb, TomlReader::In{unit}, 0.0);
}

void read_torque(TomlReader& r, sim::TorqueProfile& t) {
  std::string kind = "sine";
  r.get("torque", "kind", kind, {"constant", "sine", "steps", "ramp", "table"});
  using K = sim::TorqueProfile::Kind;
  t.kind = kind == "constant" ? K::constant
           : kind == "steps"  ? K::steps
           : kind == "ramp"   ? K::ramp
           : kind == "table"  ? K::table
                              : K::sine;
  r.get("torque", "mean_n_m", t.mean_n_m);
  r.get("torque", "amplitude_n_m", t.amplitude_n_m);
  r.get("torque", "frequency_hz", t.frequency_hz, 0.0);
  r.get("torque", "phase_rad", t.phase_rad);
  r.get("torque", "points", t.points);
}

}  // namespace

std::optional<io::Error> load_scenario(const std::string& path, sim::Scenario& s) {
  return load_scenario(path, {}, s);
}

std::optional<io::Error> load_scenario(const std::string& path, ScenarioOverrides overrides,
                                       sim::Scenario& s) {
  TomlReader r(path);
  if (!r.ok()) return r.error();
  r.aliases(kAliases);
  for (auto& [key, value] : overrides)
    if (!r.set(key, std::move(*value))) return r.error();
  r.sections({"simulation", "body", "torque", "site", "gyro", "accelerometer", "magnetometer",
              "light", "encoder", "host", "output", "temperature"});

  r.get("simulation", "name", s.name);
  r.get("simulation", "duration_s", s.duration_s, 0.0, 1e7, true);
  r.get("simulation", "rate_hz", s.rate_hz, 0.0, 1e7, true);
  r.get("simulation", "timestamp_jitter_s", s.timestamp_jitter_s, 0.0);
  r.get("simulation", "seed", s.seed);
  std::uint64_t seed = 0;
  if (r.has("simulation", "parameter_seed")) {
    r.get("simulation", "parameter_seed", seed);
    s.parameter_seed = seed;
  }
  if (r.has("simulation", "truth_seed")) {
    r.get("simulation", "truth_seed", seed);
    s.truth_seed = seed;
  }

  auto& b = s.body;
  r.get("body", "inertia_kg_m2", b.inertia_kg_m2);
  r.get("body", "friction_n_m_s", b.friction_n_m_s, 0.0);
  r.get("body", "transverse_damping_n_m_s", b.transverse_damping_n_m_s, 0.0);
  r.get("body", "initial_rate_rad_s", b.initial_rate_rad_s, TomlReader::In{"rad/s"});
  r.get("body", "initial_transverse_rate_rad_s", b.initial_transverse_rate_rad_s,
        TomlReader::In{"rad/s"});
  r.get("body", "initial_roll_rad", b.initial_roll_rad, TomlReader::In{"rad"});
  r.get("body", "max_step_rad", b.max_step_rad, 0.0, 0.5, true);

  read_torque(r, s.torque.spin);
  r.get("torque", "transverse_amplitude_n_m", s.torque.transverse_amplitude_n_m);
  r.get("torque", "transverse_frequency_hz", s.torque.transverse_frequency_hz);
  r.get("torque", "noise_n_m", s.torque.noise_n_m, 0.0);
  r.get("torque", "noise_corner_hz", s.torque.noise_corner_hz, 0.0, 1e300, true);

  r.get("site", "latitude_deg", s.site.latitude_deg, -90.0, 90.0);
  r.get("site", "longitude_deg", s.site.longitude_deg, -360.0, 360.0);
  r.get("site", "height_m", s.site.height_m, -1e4, 1e6);
  r.get("site", "decimal_year", s.site.decimal_year, 1900.0, 2100.0);
  r.get("site", "axis_azimuth_deg", s.site.axis_azimuth_deg, -360.0, 360.0);
  r.get("site", "axis_elevation_deg", s.site.axis_elevation_deg, -90.0, 90.0);
  r.get("site", "gravity", s.gravity);

  auto& g = s.gyro;
  using In = TomlReader::In;
  read_chain(r, "gyro", g.chain, "rad/s", "_rad_s");
  std::string output = "rate";
  r.get("gyro", "output", output, {"rate", "interval_mean"});
  g.output = output == "interval_mean" ? sim::GyroModel::Output::interval_mean
                                       : sim::GyroModel::Output::rate;
  r.get("gyro", "digital_lowpass_hz", g.digital_lowpass_hz, 0.0);
  r.get("gyro", "bias_rad_s", g.bias_rad_s, In{"rad/s"});
  r.get("gyro", "bias_sigma_rad_s", g.bias_sigma_rad_s, In{"rad/s"}, 0.0);
  r.get("gyro", "scale_error", g.scale_error, In{"1"}, -0.99, 10.0);
  r.get("gyro", "scale_sigma", g.scale_sigma, In{"1"}, 0.0);
  r.get("gyro", "noise_sigma_rad_s", g.noise_sigma_rad_s, In{"rad/s"}, 0.0);
  std::optional<double> variance, arw;
  r.get("gyro", "noise_variance_rad2_s2", variance, 0.0);
  r.get("gyro", "arw_rad_s_sqrt_hz", arw, In{"rad/s/sqrt(Hz)"}, 0.0);
  if ((variance.has_value() + arw.has_value() + r.has("gyro", "noise_sigma_rad_s")) > 1)
    r.fail("gyro", variance ? "noise_variance_rad2_s2" : "arw_rad_s_sqrt_hz",
           "and the other gyro noise keys are exclusive: give one of noise_sigma_rad_s, "
           "noise_variance_rad2_s2, arw_rad_s_sqrt_hz");
  if (variance) g.noise_sigma_rad_s = std::sqrt(*variance);
  // Angle random walk N: the per-sample sigma at rate f is N sqrt(f) (Allan deviation N/sqrt(tau)).
  if (arw) g.noise_sigma_rad_s = *arw * std::sqrt(g.chain.rate_hz);
  r.get("gyro", "bias_rw_rad_s_sqrt_s", g.rate_random_walk, In{"rad/s/sqrt(s)"}, 0.0);
  r.get("gyro", "bias_instability_rad_s", g.bias_instability_rad_s, In{"rad/s"}, 0.0);
  r.get("gyro", "bias_correlation_s", g.bias_correlation_s, 0.0, 1e300, true);
  r.get("gyro", "misalignment_rad", g.misalignment_rad, In{"rad"});
  r.get("gyro", "g_sensitivity_rad_s_per_m_s2", g.g_sensitivity_rad_s_per_m_s2,
        In{"rad/s/(m/s^2)"});
  r.get("gyro", "position_m", g.position_m);
  r.get("gyro", "bias_temperature_rad_s_per_k", g.bias_temperature_rad_s_per_k, In{"rad/s/K"});
  r.get("gyro", "scale_error_temperature_per_k", g.scale_error_temperature_per_k, In{"1/K"});
  r.get("gyro", "reference_temperature_degc", g.reference_temperature_degc, In{"degC"});
  r.get("temperature", "start_degc", s.temperature.start_degc, In{"degC"});
  r.get("temperature", "end_degc", s.temperature.end_degc, In{"degC"});

  auto& a = s.accelerometer;
  read_chain(r, "accelerometer", a.chain, "m/s^2", "_m_s2");
  if (!r.has("accelerometer", "enabled")) a.chain.enabled = r.has("accelerometer");
  r.get("accelerometer", "position_m", a.position_m);
  std::optional<double> radius;
  r.get("accelerometer", "radius_m", radius, 0.0);
  if (radius) {
    if (r.has("accelerometer", "position_m"))
      r.fail("accelerometer", "radius_m", "and accelerometer.position_m are exclusive");
    a.position_m = {0.0, *radius, 0.0};
  }
  r.get("accelerometer", "bias_m_s2", a.bias_m_s2, In{"m/s^2"});
  r.get("accelerometer", "scale_error", a.scale_error, In{"1"});
  r.get("accelerometer", "noise_sigma_m_s2", a.noise_sigma_m_s2, In{"m/s^2"}, 0.0);

  auto& m = s.magnetometer;
  read_chain(r, "magnetometer", m.chain);
  r.get("magnetometer", "axial", m.axial);
  std::string source = "explicit";
  r.get("magnetometer", "field_source", source, {"explicit", "wmm"});
  m.field_source = source == "wmm" ? sim::MagnetometerModel::FieldSource::wmm
                                   : sim::MagnetometerModel::FieldSource::explicit_vector;
  r.get("magnetometer", "field", m.field);
  r.get("magnetometer", "wmm_file", m.wmm_file);
  if (!m.wmm_file.empty() && m.wmm_file.front() != '/') {
    // Relative to the scenario file's folder.
    const auto slash = path.find_last_of('/');
    if (slash != std::string::npos) m.wmm_file = path.substr(0, slash + 1) + m.wmm_file;
  }
  r.get("magnetometer", "unit_per_nT", m.unit_per_nT, 0.0, 1e300, true);
  r.get("magnetometer", "hard_iron", m.hard_iron);
  r.get("magnetometer", "soft_iron", m.soft_iron);
  r.get("magnetometer", "noise_relative", m.noise_relative, 0.0);
  r.get("magnetometer", "motor_field_per_n_m", m.motor_field_per_n_m);
  r.each_table("magnetometer", "disturbances", [&m](TomlReader& t, const std::string& p) {
    sim::FieldDisturbance d;
    std::string frame = "reference";
    t.get(p, "frame", frame, {"reference", "body"});
    d.body_fixed = frame == "body";
    t.get(p, "field", d.field);
    t.get(p, "start_s", d.start_s);
    t.get(p, "end_s", d.end_s);
    t.get(p, "period_s", d.period_s, 0.0);
    t.get(p, "duty", d.duty, 0.0, 1.0);
    m.disturbances.push_back(d);
  });

  auto& l = s.light;
  read_chain(r, "light", l.chain);
  if (!r.has("light", "enabled")) l.chain.enabled = r.has("light");
  r.get("light", "source_angle_deg", l.source_angle_deg);
  r.get("light", "source_elevation_deg", l.source_elevation_deg, -90.0, 90.0);
  r.get("light", "sensor_angles_deg", l.sensor_angles_deg);
  std::string response = "sinusoid";
  r.get("light", "response", response, {"sinusoid", "cosine", "pulse"});
  l.response = response == "cosine"  ? sim::LightModel::Response::cosine
               : response == "pulse" ? sim::LightModel::Response::pulse
                                     : sim::LightModel::Response::sinusoid;
  r.get("light", "amplitude", l.amplitude, 0.0);
  r.get("light", "ambient", l.ambient);
  r.get("light", "fov_deg", l.fov_deg, 0.0, 360.0, true);
  r.get("light", "pulse_width_deg", l.pulse_width_deg, 0.0, 180.0, true);
  r.get("light", "noise_relative", l.noise_relative, 0.0);
  r.get("light", "occlusions", l.occlusions);
  r.get("light", "glare", l.glare);

  auto& e = s.encoder;
  e.enabled = r.has("encoder");
  r.get("encoder", "enabled", e.enabled);
  r.get("encoder", "counts_per_rev", e.counts_per_rev, 1, 1000000);
  r.get("encoder", "zero_deg", e.zero_deg);
  std::string mode = "sampled";
  r.get("encoder", "mode", mode, {"sampled", "edges"});
  e.edges = mode == "edges";
  r.get("encoder", "rate_hz", e.rate_hz, 0.0, 1e7, true);
  r.get("encoder", "edge_jitter_s", e.edge_jitter_s, 0.0);

  auto& h = s.host;
  h.enabled = r.has("host");
  r.get("host", "enabled", h.enabled);
  r.get("host", "read_interval_s", h.read_interval_s);
  r.get("host", "sample_read_s", h.sample_read_s, 0.0, 1e-3, true);
  r.get("host", "clock_drift_ppm", h.clock_drift_ppm, In{"ppm"}, -1e4, 1e4);
  r.get("host", "clock_offset_s", h.clock_offset_s, -1e9, 1e9);

  // Faults injected into each sensor's samples (docs/scenario.md, "Faults").
  using Fault = sim::SensorFault;
  const std::array<std::pair<const char*, Fault::Sensor>, 4> faulty{{
      {"gyro", Fault::Sensor::gyro},
      {"accelerometer", Fault::Sensor::accelerometer},
      {"magnetometer", Fault::Sensor::magnetometer},
      {"light", Fault::Sensor::light},
  }};
  for (const auto& entry : faulty) {
    const Fault::Sensor sensor = entry.second;
    r.each_table(entry.first, "faults", [&s, sensor](TomlReader& t, const std::string& p) {
      Fault f;
      f.sensor = sensor;
      std::string kind = "gap";
      t.get(p, "kind", kind, {"gap", "stuck", "scale", "invert", "swap"});
      f.kind = kind == "stuck"    ? Fault::Kind::stuck
               : kind == "scale"  ? Fault::Kind::scale
               : kind == "invert" ? Fault::Kind::invert
               : kind == "swap"   ? Fault::Kind::swap
                                  : Fault::Kind::gap;
      t.get(p, "start_s", f.start_s, -1e9, 1e9);
      t.get(p, "duration_s", f.duration_s, 0.0, 1e9, true);
      t.get(p, "factor", f.factor, -1e6, 1e6);
      s.faults.push_back(f);
    });
  }

  r.get("output", "truth", s.write_truth);
  if (r.has("output", "t_true")) {
    bool t_true = false;
    r.get("output", "t_true", t_true);
    s.write_sample_time = t_true;
  }
  r.finish();
  if (!r.ok()) return r.error();
  if (auto msg = s.validate()) {
    r.fail_check(*msg);
    return r.error();
  }
  return std::nullopt;
}

}  // namespace spinroll::config
