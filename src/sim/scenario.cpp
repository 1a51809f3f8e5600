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
      for (const auto& [t, value] : steps) {
        if (t_s < t) break;
        torque = value;
      }
      return torque;
    }
  }
  return mean_n_m;
}

namespace {
bool divides(double base_hz, double rate_hz) {
  const double k = base_hz / rate_hz;
  return k >= 1.0 - 1e-9 && std::fabs(k - std::round(k)) < 1e-9 * k;
}
}  // namespace

std::optional<std::string> Scenario::validate() const {
  if (!(duration_s > 0.0) || !std::isfinite(duration_s)) return "simulation.duration_s must be positive";
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) return "simulation.rate_hz must be positive";
  if (duration_s * rate_hz > 1e9) return "simulation.duration_s * rate_hz exceeds 1e9 rows";
  if (!(body.inertia_kg_m2 > 0.0)) return "body.inertia_kg_m2 must be positive";
  if (!(body.friction_n_m_s >= 0.0)) return "body.friction_n_m_s must be non-negative";
  if (body.substeps < 1) return "body.substeps must be at least 1";
  if (!divides(rate_hz, gyro.rate_hz)) return "gyro.rate_hz must divide simulation.rate_hz";
  if (!(gyro.scale_error > -1.0)) return "gyro.scale_error must be above -1";
  if (!(gyro.noise_sigma_rad_s >= 0.0)) return "gyro.noise_sigma_rad_s must be non-negative";
  if (magnetometer.enabled && !divides(rate_hz, magnetometer.rate_hz))
    return "magnetometer.rate_hz must divide simulation.rate_hz";
  if (!(magnetometer.noise_relative >= 0.0)) return "magnetometer.noise_relative must be non-negative";
  if (torque.kind == TorqueProfile::Kind::steps) {
    for (std::size_t i = 1; i < torque.steps.size(); ++i)
      if (!(torque.steps[i][0] > torque.steps[i - 1][0]))
        return "torque.steps times must increase";
  }
  return std::nullopt;
}

}  // namespace spinroll::sim
