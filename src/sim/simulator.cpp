#include "spinroll/sim/simulator.hpp"

#include <cmath>

namespace spinroll::sim {

using io::Channel;

namespace {
// Noise streams: separate generators so that enabling one sensor never changes another.
enum Stream : std::uint64_t { kGyroNoise = 1, kMagNoise = 2 };
}  // namespace

SpinState spin_derivative(const Scenario& s, double t_s, const SpinState& x) noexcept {
  const double torque = s.torque.at(t_s) - s.body.friction_n_m_s * x.rate_rad_s;
  return {x.rate_rad_s, torque / s.body.inertia_kg_m2};
}

SpinState rk4_step(const Scenario& s, double t, const SpinState& x, double h) noexcept {
  const auto add = [](const SpinState& a, const SpinState& d, double f) {
    return SpinState{a.roll_rad + f * d.roll_rad, a.rate_rad_s + f * d.rate_rad_s};
  };
  const SpinState k1 = spin_derivative(s, t, x);
  const SpinState k2 = spin_derivative(s, t + 0.5 * h, add(x, k1, 0.5 * h));
  const SpinState k3 = spin_derivative(s, t + 0.5 * h, add(x, k2, 0.5 * h));
  const SpinState k4 = spin_derivative(s, t + h, add(x, k3, h));
  return {x.roll_rad + h / 6.0 * (k1.roll_rad + 2.0 * k2.roll_rad + 2.0 * k3.roll_rad + k4.roll_rad),
          x.rate_rad_s +
              h / 6.0 * (k1.rate_rad_s + 2.0 * k2.rate_rad_s + 2.0 * k3.rate_rad_s + k4.rate_rad_s)};
}

Simulator::Simulator(const Scenario& scenario, std::uint64_t seed)
    : s_(scenario),
      gyro_noise_(seed, kGyroNoise),
      mag_noise_(seed, kMagNoise),
      x_{scenario.body.initial_roll_rad, scenario.body.initial_rate_rad_s} {
  gyro_every_ = static_cast<std::uint64_t>(std::llround(s_.rate_hz / s_.gyro.rate_hz));
  mag_every_ = static_cast<std::uint64_t>(std::llround(s_.rate_hz / s_.magnetometer.rate_hz));
  rows_ = static_cast<std::uint64_t>(std::floor(s_.duration_s * s_.rate_hz + 1e-9)) + 1;
  const auto& f = s_.magnetometer.field;
  mag_sigma_ = s_.magnetometer.noise_relative * std::hypot(f[0], f[1]);
}

std::vector<Channel> Simulator::columns() const {
  std::vector<Channel> c{Channel::gyro_x};
  if (s_.magnetometer.enabled) {
    c.push_back(Channel::mag_y);
    c.push_back(Channel::mag_z);
  }
  if (s_.write_truth) {
    c.push_back(Channel::roll_true);
    c.push_back(Channel::rate_true);
    c.push_back(Channel::gyro_bias_true);
    c.push_back(Channel::gyro_scale_error_true);
  }
  return c;
}

bool Simulator::next(io::LogRow& row) {
  if (index_ >= rows_) return false;
  const double dt = 1.0 / s_.rate_hz;
  const double t = static_cast<double>(index_) * dt;
  if (index_ > 0) {
    // Integrate from the previous sample time to this one.
    const double t0 = static_cast<double>(index_ - 1) * dt;
    const double h = dt / s_.body.substeps;
    for (int i = 0; i < s_.body.substeps; ++i) x_ = rk4_step(s_, t0 + i * h, x_, h);
  }
  row.t_s = t;
  row.mask = 0;
  const double omega = x_.rate_rad_s;
  const double alpha = x_.roll_rad;
  if (index_ % gyro_every_ == 0) {
    const auto& g = s_.gyro;
    row.set(Channel::gyro_x, (1.0 + g.scale_error) * omega + g.bias_rad_s +
                                 g.noise_sigma_rad_s * gyro_noise_.gaussian());
  }
  if (s_.magnetometer.enabled && index_ % mag_every_ == 0) {
    // A field fixed in the reference frame seen in the body (CONTRACT.md section 1).
    const auto& f = s_.magnetometer.field;
    const double c = std::cos(alpha);
    const double sn = std::sin(alpha);
    row.set(Channel::mag_y, c * f[0] + sn * f[1] + mag_sigma_ * mag_noise_.gaussian());
    row.set(Channel::mag_z, -sn * f[0] + c * f[1] + mag_sigma_ * mag_noise_.gaussian());
  }
  if (s_.write_truth) {
    row.set(Channel::roll_true, alpha);
    row.set(Channel::rate_true, omega);
    row.set(Channel::gyro_bias_true, s_.gyro.bias_rad_s);
    row.set(Channel::gyro_scale_error_true, s_.gyro.scale_error);
  }
  ++index_;
  return true;
}

}  // namespace spinroll::sim
