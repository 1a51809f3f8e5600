#include "spinroll/sim/scenario.hpp"

#include <cmath>
#include <numbers>

namespace spinroll::sim {

double TorqueProfile::at(double t_s) const noexcept {
  switch (kind) {
    case Kind::constant: return mean_n_m;
    case Kind::sine:
      return mean_n_m + amplitude_n_m * std::sin(2.0 * std::numbers::pi * frequency_hz * t_s + phase_rad);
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

std::optional<std::string> check_chain(const SensorChain& c, const char* name) {
  if (!c.enabled) return std::nullopt;
  const std::string n(name);
  if (!(c.rate_hz > 0.0) || !std::isfinite(c.rate_hz)) return n + ".rate_hz must be positive";
  if (!(c.phase_s >= 0.0) || !(c.phase_s < 1.0 / c.rate_hz))
    return n + ".phase_s must be in [0, 1 / rate_hz)";
  if (!(c.latency_s >= 0.0) || c.latency_s > 1.0) return n + ".latency_s must be in [0, 1] s";
  if (!(c.lowpass_hz >= 0.0)) return n + ".lowpass_hz must be non-negative";
  if (!(c.range > 0.0)) return n + ".range must be positive";
  if (!(c.lsb >= 0.0)) return n + ".lsb must be non-negative";
  return std::nullopt;
}
}  // namespace

std::optional<std::string> Scenario::validate() const {
  if (!(duration_s > 0.0) || !std::isfinite(duration_s)) return "simulation.duration_s must be positive";
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) return "simulation.rate_hz must be positive";
  if (duration_s * rate_hz > 1e9) return "simulation.duration_s * rate_hz exceeds 1e9 rows";
  if (!(timestamp_jitter_s >= 0.0) || timestamp_jitter_s > 0.1 / rate_hz)
    return "simulation.timestamp_jitter_s must be in [0, 0.1 / rate_hz]";
  for (const double j : body.inertia_kg_m2)
    if (!(j > 0.0)) return "body.inertia_kg_m2 must be positive";
  if (!(body.friction_n_m_s >= 0.0)) return "body.friction_n_m_s must be non-negative";
  if (!(body.transverse_damping_n_m_s >= 0.0)) return "body.transverse_damping_n_m_s must be non-negative";
  if (!(body.max_step_rad > 0.0) || body.max_step_rad > 0.5) return "body.max_step_rad must be in (0, 0.5]";
  const auto& p = torque.spin.points;
  for (std::size_t i = 1; i < p.size(); ++i)
    if (!(p[i][0] > p[i - 1][0])) return "torque.points times must increase";
  if ((torque.spin.kind == TorqueProfile::Kind::ramp || torque.spin.kind == TorqueProfile::Kind::table ||
       torque.spin.kind == TorqueProfile::Kind::steps) && p.empty())
    return "torque.points are needed for kind \"steps\", \"ramp\" or \"table\"";
  if (!(torque.noise_n_m >= 0.0)) return "torque.noise_n_m must be non-negative";
  if (!(torque.noise_corner_hz > 0.0)) return "torque.noise_corner_hz must be positive";
  if (std::fabs(site.latitude_deg) > 90.0) return "site.latitude_deg must be in [-90, 90]";
  if (std::fabs(site.axis_elevation_deg) > 90.0) return "site.axis_elevation_deg must be in [-90, 90]";

  if (auto e = check_chain(gyro.chain, "gyro")) return e;
  if (!(gyro.scale_error > -1.0)) return "gyro.scale_error must be above -1";
  if (!(gyro.noise_sigma_rad_s >= 0.0)) return "gyro.noise_sigma_rad_s must be non-negative";
  if (!(gyro.bias_correlation_s > 0.0)) return "gyro.bias_correlation_s must be positive";
  if (!(gyro.digital_lowpass_hz >= 0.0)) return "gyro.digital_lowpass_hz must be non-negative";
  if (auto e = check_chain(accelerometer.chain, "accelerometer")) return e;
  if (!(accelerometer.noise_sigma_m_s2 >= 0.0)) return "accelerometer.noise_sigma_m_s2 must be non-negative";
  if (auto e = check_chain(magnetometer.chain, "magnetometer")) return e;
  if (!(magnetometer.noise_relative >= 0.0)) return "magnetometer.noise_relative must be non-negative";
  for (const auto& d : magnetometer.disturbances) {
    if (!(d.end_s > d.start_s)) return "magnetometer.disturbances: end_s must be after start_s";
    if (!(d.period_s >= 0.0) || !(d.duty >= 0.0 && d.duty <= 1.0))
      return "magnetometer.disturbances: period_s >= 0 and duty in [0, 1]";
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
