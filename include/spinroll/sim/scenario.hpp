// A simulation scenario: the body's spin dynamics, the torque that drives it, the
// Earth's (or a bench's) field and the sensors with their error models. Read from
// TOML by io/scenario_file.hpp; every key is documented in docs/scenario.md.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace spinroll::sim {

/// Torque about the spin axis, N m, as a function of time.
struct TorqueProfile {
  enum class Kind { constant, sine, steps };
  Kind kind{Kind::sine};
  double mean_n_m{0.15};
  double amplitude_n_m{0.03};  ///< sine: amplitude; steps: ignored
  double frequency_hz{0.1};    ///< sine frequency
  double phase_rad{0.0};
  /// steps: [time_s, torque_n_m] pairs, each torque held from its time on.
  std::vector<std::array<double, 2>> steps;

  [[nodiscard]] double at(double t_s) const noexcept;
};

/// Rigid-body spin about x: J domega/dt = torque(t) - c omega.
struct SpinDynamics {
  double inertia_kg_m2{1e-3};     ///< J, moment of inertia about the spin axis
  double friction_n_m_s{1e-3};    ///< c, viscous friction and drag coefficient
  double initial_rate_rad_s{150.0};
  double initial_roll_rad{0.0};
  int substeps{4};                ///< RK4 steps per output sample
};

struct GyroModel {
  double rate_hz{1000.0};
  double bias_rad_s{0.01};          ///< zero bias b
  double scale_error{-0.05};        ///< scale-factor error k
  double noise_sigma_rad_s{0.0316227766016838};  ///< per-sample white noise 1-sigma
};

struct MagnetometerModel {
  bool enabled{true};
  double rate_hz{1000.0};
  /// Transverse field in the reference frame [y, z], any unit (uT for a real field).
  std::array<double, 2> field{1.0, 0.0};
  /// Per-component white noise 1-sigma, as a fraction of the transverse field strength.
  double noise_relative{0.01};
};

struct Scenario {
  std::string name;
  double duration_s{60.0};
  double rate_hz{1000.0};  ///< base sample rate: every sensor rate divides it
  std::uint64_t seed{0};
  SpinDynamics body;
  TorqueProfile torque;
  GyroModel gyro;
  MagnetometerModel magnetometer;
  bool write_truth{true};

  [[nodiscard]] std::optional<std::string> validate() const;
};

}  // namespace spinroll::sim
