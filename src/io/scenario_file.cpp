#include "spinroll/io/scenario_file.hpp"

#include <cmath>

#include "io/toml_reader.hpp"

namespace spinroll::io {

std::optional<Error> load_scenario(const std::string& path, sim::Scenario& s) {
  detail::TomlReader r(path);
  if (!r.ok()) return r.error();
  r.sections({"simulation", "body", "torque", "gyro", "magnetometer", "output"});

  r.get("simulation", "name", s.name);
  r.get("simulation", "duration_s", s.duration_s, 0.0, 1e7, true);
  r.get("simulation", "rate_hz", s.rate_hz, 0.0, 1e7, true);
  r.get("simulation", "seed", s.seed);

  r.get("body", "inertia_kg_m2", s.body.inertia_kg_m2, 0.0, 1e300, true);
  r.get("body", "friction_n_m_s", s.body.friction_n_m_s, 0.0);
  r.get("body", "initial_rate_rad_s", s.body.initial_rate_rad_s);
  r.get("body", "initial_roll_rad", s.body.initial_roll_rad);
  r.get("body", "substeps", s.body.substeps, 1, 10000);

  std::string kind = "sine";
  r.get("torque", "kind", kind, {"constant", "sine", "steps"});
  s.torque.kind = kind == "constant" ? sim::TorqueProfile::Kind::constant
                  : kind == "steps"  ? sim::TorqueProfile::Kind::steps
                                     : sim::TorqueProfile::Kind::sine;
  r.get("torque", "mean_n_m", s.torque.mean_n_m);
  r.get("torque", "amplitude_n_m", s.torque.amplitude_n_m);
  r.get("torque", "frequency_hz", s.torque.frequency_hz, 0.0);
  r.get("torque", "phase_rad", s.torque.phase_rad);
  std::vector<double> steps;
  r.get("torque", "steps", steps);
  if (r.ok() && r.has("torque", "steps")) {
    if (steps.size() % 2 != 0) r.fail("torque", "steps", "expects [time_s, torque_n_m] pairs");
    s.torque.steps.clear();
    for (std::size_t i = 0; i + 1 < steps.size(); i += 2) s.torque.steps.push_back({steps[i], steps[i + 1]});
  }

  r.get("gyro", "rate_hz", s.gyro.rate_hz, 0.0, 1e7, true);
  r.get("gyro", "bias_rad_s", s.gyro.bias_rad_s);
  r.get("gyro", "scale_error", s.gyro.scale_error, -0.99, 10.0);
  r.get("gyro", "noise_sigma_rad_s", s.gyro.noise_sigma_rad_s, 0.0);
  std::optional<double> variance;
  r.get("gyro", "noise_variance", variance, 0.0);
  if (variance) {
    if (r.has("gyro", "noise_sigma_rad_s"))
      r.fail("gyro", "noise_variance", "and gyro.noise_sigma_rad_s are both given; keep one");
    s.gyro.noise_sigma_rad_s = std::sqrt(*variance);
  }

  r.get("magnetometer", "enabled", s.magnetometer.enabled);
  r.get("magnetometer", "rate_hz", s.magnetometer.rate_hz, 0.0, 1e7, true);
  r.get("magnetometer", "field", s.magnetometer.field);
  r.get("magnetometer", "noise_relative", s.magnetometer.noise_relative, 0.0);

  r.get("output", "truth", s.write_truth);
  r.finish();
  if (!r.ok()) return r.error();
  if (auto msg = s.validate()) {
    Error e;
    e.file = path;
    e.message = *msg;
    return e;
  }
  return std::nullopt;
}

}  // namespace spinroll::io
