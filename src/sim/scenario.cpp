#include "spinroll/sim/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <utility>

namespace spinroll::sim {

double TorqueProfile::at(double t_s) const noexcept {
  switch (kind) {
    case Kind::constant:
      return mean_n_m;
    case Kind::sine:
      return mean_n_m +
             amplitude_n_m * std::sin(2.0 * std::numbers::pi * frequency_hz * t_s + phase_rad);
    case Kind::steps: {
      double torque = mean_n_m;
      for (const auto& [t, value] : points) {
        if (t_s < t) break;
        torque = value;
      }
      return torque;
    }
    case Kind::ramp:
    case Kind::table: {
      if (points.empty()) return mean_n_m;
      if (t_s <= points.front()[0]) return points.front()[1];
      for (std::size_t i = 1; i < points.size(); ++i) {
        if (t_s < points[i][0]) {
          const auto& a = points[i - 1];
          const auto& b = points[i];
          return a[1] + (t_s - a[0]) / (b[0] - a[0]) * (b[1] - a[1]);
        }
      }
      return points.back()[1];
    }
  }
  return mean_n_m;
}

namespace {
bool divides(double base_hz, double rate_hz) {
  if (!(rate_hz > 0.0)) return false;
  const double k = base_hz / rate_hz;
  return k >= 1.0 - 1e-9 && std::fabs(k - std::round(k)) < 1e-9 * k;
}

// The scenario keys of a chain's range and step: their names carry the gyro's and the
// accelerometer's unit (docs/formats.md section 6.2).
std::string unit_suffix(const std::string& sensor) {
  return sensor == "gyro" ? "_rad_s" : sensor == "accelerometer" ? "_m_s2" : "";
}

std::optional<std::string> check_chain(const SensorChain& c, const char* name) {
  if (!c.enabled) return std::nullopt;
  const std::string n(name);
  if (!(c.rate_hz > 0.0) || !std::isfinite(c.rate_hz)) return n + ".rate_hz must be positive";
  if (!(c.phase_s >= 0.0) || !(c.phase_s < 1.0 / c.rate_hz))
    return n + ".phase_s must be in [0, 1 / rate_hz)";
  if (!(c.latency_s >= 0.0) || c.latency_s > 1.0) return n + ".latency_s must be in [0, 1] s";
  if (!(c.lowpass_hz >= 0.0)) return n + ".lowpass_hz must be non-negative";
  const std::string u = unit_suffix(n);
  if (!(c.range > 0.0)) return n + ".range" + u + " must be positive";
  if (!(c.lsb >= 0.0)) return n + ".lsb" + u + " must be non-negative";
  return std::nullopt;
}
}  // namespace

double Scenario::rate_bound_rad_s() const noexcept {
  // The largest |torque| of the spin profile, with six sigma of the random torque.
  double spin_torque = std::fabs(torque.spin.mean_n_m);
  if (torque.spin.kind == TorqueProfile::Kind::sine)
    spin_torque += std::fabs(torque.spin.amplitude_n_m);
  if (torque.spin.kind != TorqueProfile::Kind::constant &&
      torque.spin.kind != TorqueProfile::Kind::sine)
    for (const auto& p : torque.spin.points) spin_torque = std::max(spin_torque, std::fabs(p[1]));
  spin_torque += 6.0 * torque.noise_n_m;
  const double w0 = std::fabs(body.initial_rate_rad_s);
  double spin = w0 + spin_torque / body.inertia_kg_m2[0] * duration_s;
  if (body.friction_n_m_s > 0.0)
    spin = std::min(spin, std::max(w0, spin_torque / body.friction_n_m_s));
  const double j_t = std::min(body.inertia_kg_m2[1], body.inertia_kg_m2[2]);
  const double transverse =
      std::hypot(body.initial_transverse_rate_rad_s[0], body.initial_transverse_rate_rad_s[1]) +
      std::fabs(torque.transverse_amplitude_n_m) / j_t * duration_s;
  return spin + transverse;
}

double Scenario::stiffness_per_s() const noexcept {
  const double j_t = std::min(body.inertia_kg_m2[1], body.inertia_kg_m2[2]);
  return std::max(body.friction_n_m_s / body.inertia_kg_m2[0], body.transverse_damping_n_m_s / j_t);
}

double Scenario::integration_steps() const noexcept {
  return duration_s * (rate_bound_rad_s() / body.max_step_rad + stiffness_per_s()) +
         duration_s * rate_hz;
}

namespace {

/// v in [lo, hi]; false for NaN.
bool within(double v, double lo, double hi) noexcept {
  return v >= lo && v <= hi;
}

/// Every element in [lo, hi].
template <std::size_t N>
bool all_within(const std::array<double, N>& a, double lo, double hi) noexcept {
  for (const double v : a)
    if (!within(v, lo, hi)) return false;
  return true;
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

// Bounds of docs/limits.md: beyond any physical value, far from overflow.
constexpr double kTimeS = 1e9;        // any time in a scenario (s)
constexpr double kTorqueNm = 1e6;     // torques (N m)
constexpr double kField = 1e12;       // fields and levels, in the sensor's unit
constexpr double kAngleDeg = 1e6;     // angles in degrees
constexpr double kFrequencyHz = 1e7;  // frequencies

std::optional<std::string> check_chain_bounds(const SensorChain& c, const std::string& n) {
  if (!c.enabled) return std::nullopt;
  if (!(c.lowpass_hz == 0.0 || within(c.lowpass_hz, 1e-3, 1e9)))
    return n + ".lowpass_hz must be 0 (none) or in [1e-3, 1e9] Hz";
  const std::string u = unit_suffix(n);
  if (!(c.range > 0.0) || (std::isfinite(c.range) && c.range > 1e15) || std::isnan(c.range))
    return n + ".range" + u + " must be positive, at most 1e15 (or absent: no saturation)";
  if (!(c.lsb == 0.0 || within(c.lsb, 1e-12, 1e12)))
    return n + ".lsb" + u + " must be 0 (none) or in [1e-12, 1e12]";
  return std::nullopt;
}

}  // namespace

std::optional<std::string> Scenario::validate() const {
  if (auto e = validate_basic()) return e;
  // Bounds that keep every value finite and the run bounded (docs/limits.md).
  if (!all_within(body.inertia_kg_m2, 1e-9, 1e6))
    return "body.inertia_kg_m2 must be in [1e-9, 1e6] kg m^2";
  const auto& J = body.inertia_kg_m2;
  for (int i = 0; i < 3; ++i) {
    const double others =
        J[static_cast<std::size_t>((i + 1) % 3)] + J[static_cast<std::size_t>((i + 2) % 3)];
    if (J[static_cast<std::size_t>(i)] > others * (1.0 + 1e-9))
      return "body.inertia_kg_m2 is not a rigid body's: each moment must be at most the sum of the "
             "other two";
  }
  if (!within(body.friction_n_m_s, 0.0, 1e6))
    return "body.friction_n_m_s must be in [0, 1e6] N m s";
  if (!within(body.transverse_damping_n_m_s, 0.0, 1e6))
    return "body.transverse_damping_n_m_s must be in [0, 1e6] N m s";
  if (!within(std::fabs(body.initial_rate_rad_s), 0.0, kMaxScenarioRate))
    return "body.initial_rate_rad_s must be within +-" + number(kMaxScenarioRate) + " rad/s";
  if (!all_within(body.initial_transverse_rate_rad_s, -kMaxScenarioRate, kMaxScenarioRate))
    return "body.initial_transverse_rate_rad_s must be within +-" + number(kMaxScenarioRate) +
           " rad/s";
  if (!within(body.initial_roll_rad, -1e6, 1e6))
    return "body.initial_roll_rad must be within +-1e6 rad";
  if (!(body.max_step_rad >= 1e-6)) return "body.max_step_rad must be in [1e-6, 0.5] rad";
  const auto& tq = torque.spin;
  if (!within(tq.mean_n_m, -kTorqueNm, kTorqueNm) ||
      !within(tq.amplitude_n_m, -kTorqueNm, kTorqueNm))
    return "torque.mean_n_m and torque.amplitude_n_m must be within +-1e6 N m";
  if (!within(tq.frequency_hz, 0.0, kFrequencyHz))
    return "torque.frequency_hz must be in [0, 1e7] Hz";
  if (!within(tq.phase_rad, -1e6, 1e6)) return "torque.phase_rad must be within +-1e6 rad";
  for (const auto& p : tq.points)
    if (!within(p[0], -kTimeS, kTimeS) || !within(p[1], -kTorqueNm, kTorqueNm))
      return "torque.points must hold times within +-1e9 s and torques within +-1e6 N m";
  if (!within(torque.transverse_amplitude_n_m, -kTorqueNm, kTorqueNm))
    return "torque.transverse_amplitude_n_m must be within +-1e6 N m";
  if (!within(torque.transverse_frequency_hz, -kFrequencyHz, kFrequencyHz))
    return "torque.transverse_frequency_hz must be within +-1e7 Hz";
  if (!within(torque.noise_n_m, 0.0, kTorqueNm)) return "torque.noise_n_m must be in [0, 1e6] N m";
  if (!within(torque.noise_corner_hz, 1e-9, kFrequencyHz))
    return "torque.noise_corner_hz must be in [1e-9, 1e7] Hz";

  if (const double w = rate_bound_rad_s(); !(w <= kMaxScenarioRate))
    return "the body could spin at up to " + number(w) +
           " rad/s (its initial rates and its torques over its inertia and friction for "
           "simulation.duration_s), beyond the plausible " +
           number(kMaxScenarioRate) +
           " rad/s: lower body.initial_rate_rad_s or the torques, or raise body.friction_n_m_s";
  if (const double n = integration_steps(); !(n <= kMaxIntegrationSteps))
    return "the run needs about " + number(n) +
           " integration steps (its spin rate over body.max_step_rad, " +
           "friction and damping over inertia, for simulation.duration_s), more than " +
           number(kMaxIntegrationSteps) +
           ": raise body.max_step_rad, shorten the run or lower the friction";

  for (const auto& [c, n] :
       {std::pair{&gyro.chain, "gyro"}, std::pair{&accelerometer.chain, "accelerometer"},
        std::pair{&magnetometer.chain, "magnetometer"}, std::pair{&light.chain, "light"}})
    if (auto e = check_chain_bounds(*c, n)) return e;
  if (!within(gyro.bias_rad_s, -1e4, 1e4) || !within(gyro.bias_sigma_rad_s, 0.0, 1e4))
    return "gyro.bias_rad_s and gyro.bias_sigma_rad_s must be within +-1e4 rad/s";
  if (!within(gyro.scale_error, -0.99, 10.0) || !within(gyro.scale_sigma, 0.0, 10.0))
    return "gyro.scale_error must be in [-0.99, 10] and gyro.scale_sigma in [0, 10]";
  if (!within(gyro.noise_sigma_rad_s, 0.0, 1e4) || !within(gyro.rate_random_walk, 0.0, 1e4) ||
      !within(gyro.bias_instability_rad_s, 0.0, 1e4))
    return "gyro noise, bias_rw_rad_s_sqrt_s and bias_instability_rad_s must be in [0, 1e4]";
  if (!within(gyro.bias_correlation_s, 1e-6, 1e12))
    return "gyro.bias_correlation_s must be in [1e-6, 1e12] s";
  if (!all_within(gyro.misalignment_rad, -1.0, 1.0))
    return "gyro.misalignment_rad must be within +-1 rad";
  if (!all_within(gyro.g_sensitivity_rad_s_per_m_s2, -1.0, 1.0))
    return "gyro.g_sensitivity_rad_s_per_m_s2 must be within +-1 rad/s per m/s^2";
  if (!all_within(gyro.position_m, -100.0, 100.0)) return "gyro.position_m must be within +-100 m";
  if (!within(gyro.bias_temperature_rad_s_per_k, -100.0, 100.0) ||
      !within(gyro.scale_error_temperature_per_k, -0.1, 0.1))
    return "gyro.bias_temperature_rad_s_per_k must be within +-100 rad/s/K and "
           "gyro.scale_error_temperature_per_k within +-0.1 per K";
  const auto plausible = [](double c) { return within(c, -273.15, 1000.0); };
  if (!plausible(gyro.reference_temperature_degc) || !plausible(temperature.start_degc) ||
      !plausible(temperature.end_degc.value_or(temperature.start_degc)))
    return "gyro.reference_temperature_degc, temperature.start_degc and temperature.end_degc "
           "must be in [-273.15, 1000] degC";
  for (const double t :
       {temperature.start_degc, temperature.end_degc.value_or(temperature.start_degc)}) {
    const double k = gyro.scale_error +
                     gyro.scale_error_temperature_per_k * (t - gyro.reference_temperature_degc);
    if (!within(k, -0.99, 10.0))
      return "gyro.scale_error_temperature_per_k takes the scale-factor error out of [-0.99, 10] "
             "at " +
             number(t) + " degC (temperature.start_degc, temperature.end_degc)";
  }
  if (!all_within(accelerometer.position_m, -100.0, 100.0))
    return "accelerometer.position_m must be within +-100 m";
  if (!all_within(accelerometer.bias_m_s2, -1e6, 1e6) ||
      !all_within(accelerometer.scale_error, -0.99, 10.0) ||
      !within(accelerometer.noise_sigma_m_s2, 0.0, 1e6))
    return "accelerometer.bias_m_s2 within +-1e6, scale_error in [-0.99, 10], noise_sigma_m_s2 in "
           "[0, 1e6]";
  const auto& m = magnetometer;
  if (!all_within(m.field, -kField, kField) || !all_within(m.hard_iron, -kField, kField) ||
      !all_within(m.motor_field_per_n_m, -kField, kField))
    return "magnetometer.field, hard_iron and motor_field_per_n_m must be within +-1e12";
  if (!all_within(m.soft_iron, -1e6, 1e6)) return "magnetometer.soft_iron must be within +-1e6";
  if (!within(m.unit_per_nT, 1e-12, 1e6)) return "magnetometer.unit_per_nT must be in [1e-12, 1e6]";
  if (!within(m.noise_relative, 0.0, 1e3)) return "magnetometer.noise_relative must be in [0, 1e3]";
  for (const auto& d : m.disturbances)
    if (!all_within(d.field, -kField, kField) || !within(d.start_s, -kTimeS, kTimeS) ||
        !(d.end_s <= kTimeS || d.end_s == kInf) || !within(d.period_s, 0.0, kTimeS))
      return "magnetometer.disturbances: field within +-1e12, times within +-1e9 s";
  const auto& l = light;
  if (!within(l.source_angle_deg, -kAngleDeg, kAngleDeg) ||
      !all_within(l.sensor_angles_deg, -kAngleDeg, kAngleDeg))
    return "light.source_angle_deg and light.sensor_angles_deg must be within +-1e6 deg";
  if (!within(l.amplitude, 0.0, kField) || !within(l.ambient, -kField, kField))
    return "light.amplitude must be in [0, 1e12] and light.ambient within +-1e12";
  if (!within(l.pulse_width_deg, 1e-3, 180.0))
    return "light.pulse_width_deg must be in [1e-3, 180] deg";
  if (!within(l.noise_relative, 0.0, 1e3)) return "light.noise_relative must be in [0, 1e3]";
  for (const auto& o : l.occlusions)
    if (!within(o[0], -kTimeS, kTimeS) || !within(o[1], -kTimeS, kTimeS))
      return "light.occlusions must hold times within +-1e9 s";
  for (const auto& g : l.glare)
    if (!within(g[0], -kTimeS, kTimeS) || !within(g[1], -kTimeS, kTimeS) ||
        !within(g[2], -kField, kField))
      return "light.glare must hold times within +-1e9 s and levels within +-1e12";
  if (!within(encoder.zero_deg, -kAngleDeg, kAngleDeg))
    return "encoder.zero_deg must be within +-1e6 deg";
  return std::nullopt;
}

std::optional<std::string> Scenario::validate_basic() const {
  if (!(duration_s > 0.0) || !std::isfinite(duration_s))
    return "simulation.duration_s must be positive";
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) return "simulation.rate_hz must be positive";
  if (duration_s * rate_hz > 1e9) return "simulation.duration_s * rate_hz exceeds 1e9 rows";
  if (!(timestamp_jitter_s >= 0.0) || timestamp_jitter_s > 0.1 / rate_hz)
    return "simulation.timestamp_jitter_s must be in [0, 0.1 / rate_hz]";
  for (const double j : body.inertia_kg_m2)
    if (!(j > 0.0)) return "body.inertia_kg_m2 must be positive";
  if (!(body.friction_n_m_s >= 0.0)) return "body.friction_n_m_s must be non-negative";
  if (!(body.transverse_damping_n_m_s >= 0.0))
    return "body.transverse_damping_n_m_s must be non-negative";
  if (!(body.max_step_rad > 0.0) || body.max_step_rad > 0.5)
    return "body.max_step_rad must be in (0, 0.5]";
  const auto& p = torque.spin.points;
  for (std::size_t i = 1; i < p.size(); ++i)
    if (!(p[i][0] > p[i - 1][0])) return "torque.points times must increase";
  if ((torque.spin.kind == TorqueProfile::Kind::ramp ||
       torque.spin.kind == TorqueProfile::Kind::table ||
       torque.spin.kind == TorqueProfile::Kind::steps) &&
      p.empty())
    return "torque.points are needed for kind \"steps\", \"ramp\" or \"table\"";
  if (!(torque.noise_n_m >= 0.0)) return "torque.noise_n_m must be non-negative";
  if (!(torque.noise_corner_hz > 0.0)) return "torque.noise_corner_hz must be positive";
  if (std::fabs(site.latitude_deg) > 90.0) return "site.latitude_deg must be in [-90, 90]";
  if (std::fabs(site.axis_elevation_deg) > 90.0)
    return "site.axis_elevation_deg must be in [-90, 90]";

  if (auto e = check_chain(gyro.chain, "gyro")) return e;
  if (!(gyro.scale_error > -1.0)) return "gyro.scale_error must be above -1";
  if (!(gyro.noise_sigma_rad_s >= 0.0)) return "gyro.noise_sigma_rad_s must be non-negative";
  if (!(gyro.bias_correlation_s > 0.0)) return "gyro.bias_correlation_s must be positive";
  if (!(gyro.digital_lowpass_hz >= 0.0)) return "gyro.digital_lowpass_hz must be non-negative";
  if (auto e = check_chain(accelerometer.chain, "accelerometer")) return e;
  if (!(accelerometer.noise_sigma_m_s2 >= 0.0))
    return "accelerometer.noise_sigma_m_s2 must be non-negative";
  if (auto e = check_chain(magnetometer.chain, "magnetometer")) return e;
  if (!(magnetometer.noise_relative >= 0.0))
    return "magnetometer.noise_relative must be non-negative";
  for (const auto& d : magnetometer.disturbances) {
    if (!(d.end_s > d.start_s)) return "magnetometer.disturbances: end_s must be after start_s";
    if (!(d.period_s >= 0.0) || !(d.duty >= 0.0 && d.duty <= 1.0))
      return "magnetometer.disturbances: period_s >= 0 and duty in [0, 1]";
  }
  for (const auto& f : faults) {
    if (!(f.duration_s > 0.0)) return "faults: duration_s must be positive";
    if (!std::isfinite(f.start_s)) return "faults: start_s must be finite";
    if (!std::isfinite(f.factor)) return "faults: factor must be finite";
    if (f.kind == SensorFault::Kind::swap && f.sensor == SensorFault::Sensor::gyro)
      return "gyro.faults: a gyro has one axis, kind \"swap\" is for two";
  }
  if (auto e = check_chain(light.chain, "light")) return e;
  if (!(light.fov_deg > 0.0 && light.fov_deg <= 360.0)) return "light.fov_deg must be in (0, 360]";
  if (!(light.pulse_width_deg > 0.0)) return "light.pulse_width_deg must be positive";
  if (!(light.noise_relative >= 0.0)) return "light.noise_relative must be non-negative";
  if (encoder.enabled) {
    if (encoder.counts_per_rev < 1) return "encoder.counts_per_rev must be positive";
    if (!encoder.edges && !divides(rate_hz, encoder.rate_hz))
      return "encoder.rate_hz must divide simulation.rate_hz";
    if (!(encoder.edge_jitter_s >= 0.0) || encoder.edge_jitter_s > 0.1 / rate_hz)
      return "encoder.edge_jitter_s must be in [0, 0.1 / rate_hz]";
  }
  if (host.enabled) {
    const auto& r = host.read_interval_s;
    if (!(r[0] > 0.0) || !(r[1] >= r[0]) || r[1] > 60.0)
      return "host.read_interval_s must be [min, max] with 0 < min <= max <= 60 s";
    if (!(host.sample_read_s > 0.0) || !(host.sample_read_s <= 1e-3))
      return "host.sample_read_s must be in (0, 1e-3] s";
    if (!(std::fabs(host.clock_drift_ppm) <= 1e4))
      return "host.clock_drift_ppm must be in [-1e4, 1e4]";
    if (!std::isfinite(host.clock_offset_s)) return "host.clock_offset_s must be finite";
    if (timestamp_jitter_s > 0.0)
      return "simulation.timestamp_jitter_s must be 0 with [host]: the host stamps the samples";
  }
  return std::nullopt;
}

}  // namespace spinroll::sim
