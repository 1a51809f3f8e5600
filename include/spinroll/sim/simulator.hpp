// The trajectory-conditions builder: integrates the spin dynamics and produces the
// sensor samples of a scenario, one log row at a time (constant memory).
#pragma once

#include <cstdint>

#include "spinroll/io/sensor_log.hpp"
#include "spinroll/sim/random.hpp"
#include "spinroll/sim/scenario.hpp"

namespace spinroll::sim {

/// The true state of the body.
struct SpinState {
  double roll_rad{0};
  double rate_rad_s{0};
};

/// Derivative of the spin state at time t (the right-hand side of the dynamics).
[[nodiscard]] SpinState spin_derivative(const Scenario& s, double t_s, const SpinState& x) noexcept;
/// One classical Runge-Kutta step of length h.
[[nodiscard]] SpinState rk4_step(const Scenario& s, double t_s, const SpinState& x, double h) noexcept;

class Simulator {
 public:
  /// `seed` chooses the noise; the scenario (validated) is copied.
  Simulator(const Scenario& scenario, std::uint64_t seed);

  /// The next row; false after the last one.
  bool next(io::LogRow& row);

  /// Columns this simulator writes, in order.
  [[nodiscard]] std::vector<io::Channel> columns() const;
  [[nodiscard]] std::uint64_t row_count() const noexcept { return rows_; }

 private:
  Scenario s_;
  Random gyro_noise_;
  Random mag_noise_;
  SpinState x_;
  std::uint64_t index_{0};
  std::uint64_t rows_{0};
  std::uint64_t gyro_every_{1};
  std::uint64_t mag_every_{1};
  double mag_sigma_{0};
};

}  // namespace spinroll::sim
