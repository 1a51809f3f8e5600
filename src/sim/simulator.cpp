#include "spinroll/sim/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "spinroll/core/angle.hpp"

namespace spinroll::sim {

using io::Channel;

namespace {

// Random streams: truth, parameters and each sensor's noise are separate, so switching
// one sensor on or off never changes the noise of another.
enum Stream : std::uint64_t {
  kTruth = 1,
  kParameters = 2,
  kGyro = 10,
  kAccelerometer = 11,
  kMagnetometer = 12,
  kLight = 13,
  kEncoder = 14,
  kStamps = 15,
  kHost = 16,
};

// Samples closer than this to a logger tick are taken on the tick's row.
constexpr double kSameInstant_s = 1e-9;

bool on_ticks(const SensorChain& c, double base_hz) {
  const double k = base_hz / c.rate_hz;
  return c.phase_s == 0.0 && k >= 1.0 - 1e-9 && std::fabs(k - std::round(k)) < 1e-9 * k;
}

// The host device whose FIFO holds a channel: 0 gyro and accelerometer, 1 magnetometer,
// 2 light sensors, 3 encoder; -1 for truth columns.
int device_of(Channel c) {
  switch (c) {
    case Channel::gyro_x:
    case Channel::acc_y:
    case Channel::acc_z:
      return 0;
    case Channel::mag_x:
    case Channel::mag_y:
    case Channel::mag_z:
      return 1;
    case Channel::light_1:
    case Channel::light_2:
      return 2;
    case Channel::encoder:
      return 3;
    default:
      return -1;
  }
}

std::uint64_t every(double base_hz, double rate_hz) {
  return std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(base_hz / rate_hz)));
}

constexpr double kDeg = std::numbers::pi / 180.0;

bool disturbance_on(const FieldDisturbance& d, double t) {
  if (t < d.start_s || t >= d.end_s) return false;
  if (d.period_s <= 0.0) return true;
  const double phase = std::fmod(t - d.start_s, d.period_s) / d.period_s;
  return phase < d.duty;
}

}  // namespace

Simulator::Simulator(const Scenario& scenario, std::uint64_t seed)
    : Simulator(scenario, seed, [&] {
        ReferenceFields f;
        Scenario explicit_field = scenario;
        explicit_field.magnetometer.field_source = MagnetometerModel::FieldSource::explicit_vector;
        (void)reference_fields(explicit_field, std::string(), f);  // cannot fail without a file
        return f;
      }()) {}

Simulator::Simulator(const Scenario& scenario, std::uint64_t seed, const ReferenceFields& fields)
    : s_(scenario),
      fields_(fields),
      truth_rng_(scenario.truth_seed.value_or(seed), kTruth),
      gyro_noise_(seed, kGyro),
      acc_noise_(seed, kAccelerometer),
      mag_noise_(seed, kMagnetometer),
      light_noise_(seed, kLight),
      encoder_noise_(seed, kEncoder),
      stamp_noise_(seed, kStamps),
      host_rng_(seed, kHost) {
  inertia_ =
      Eigen::Vector3d(s_.body.inertia_kg_m2[0], s_.body.inertia_kg_m2[1], s_.body.inertia_kg_m2[2]);
  body_.attitude =
      Eigen::Quaterniond(Eigen::AngleAxisd(s_.body.initial_roll_rad, Eigen::Vector3d::UnitX()));
  body_.rate_rad_s =
      Eigen::Vector3d(s_.body.initial_rate_rad_s, s_.body.initial_transverse_rate_rad_s[0],
                      s_.body.initial_transverse_rate_rad_s[1]);
  roll_unwrapped_ = s_.body.initial_roll_rad;
  last_twist_ = twist_about_x(body_.attitude);

  // Sensor parameters, perturbed with the parameter seed.
  Random params(scenario.parameter_seed.value_or(seed), kParameters);
  gyro_bias_ = s_.gyro.bias_rad_s + s_.gyro.bias_sigma_rad_s * params.gaussian();
  gyro_scale_ = s_.gyro.scale_error + s_.gyro.scale_sigma * params.gaussian();
  if (s_.gyro.bias_instability_rad_s > 0.0)
    gyro_gm_ = s_.gyro.bias_instability_rad_s * params.gaussian();

  const bool interval_mean = s_.gyro.output == GyroModel::Output::interval_mean;
  gyro_chain_.configure(s_.gyro.chain, interval_mean ? 1.0 / s_.gyro.chain.rate_hz : 0.0);
  gyro_g_chain_.configure(s_.gyro.chain, interval_mean ? 1.0 / s_.gyro.chain.rate_hz : 0.0);
  acc_chain_.configure(s_.accelerometer.chain);
  mag_chain_.configure(s_.magnetometer.chain);
  light_chain_.configure(s_.light.chain);
  {
    const auto& lm = s_.light;
    const double el = lm.source_elevation_deg * kDeg;
    const double az = lm.source_angle_deg * kDeg;
    light_source_ref_ =
        Eigen::Vector3d(std::sin(el), std::cos(el) * std::cos(az), std::cos(el) * std::sin(az));
    for (std::size_t i = 0; i < 2; ++i) {
      const double phi = lm.sensor_angles_deg[i] * kDeg;
      light_normals_b_[i] = Eigen::Vector3d(0.0, std::cos(phi), std::sin(phi));
    }
  }

  gyro_every_ = every(s_.rate_hz, s_.gyro.chain.rate_hz);
  acc_every_ = every(s_.rate_hz, s_.accelerometer.chain.rate_hz);
  mag_every_ = every(s_.rate_hz, s_.magnetometer.chain.rate_hz);
  light_every_ = every(s_.rate_hz, s_.light.chain.rate_hz);
  encoder_every_ = every(s_.rate_hz, s_.encoder.rate_hz);
  ticks_ = static_cast<std::uint64_t>(std::floor(s_.duration_s * s_.rate_hz + 1e-9)) + 1;
  for (std::size_t i = 0; i < kSensors; ++i) {
    const SensorChain& c = chain(i);
    own_[i] = OwnSchedule{c.enabled && !on_ticks(c, s_.rate_hz), 0, c.rate_hz, c.phase_s};
  }
  if (s_.host.enabled) {
    const auto& r = s_.host.read_interval_s;
    next_read_s_ = r[0] + (r[1] - r[0]) * host_rng_.uniform();
  }
  rate_bound_ = s_.rate_bound_rad_s();
  stiffness_ = s_.stiffness_per_s();

  const Eigen::Vector3d& b = fields_.magnetic;
  mag_sigma_ = s_.magnetometer.noise_relative * std::hypot(b.y(), b.z());

  const double step = 2.0 * std::numbers::pi / s_.encoder.counts_per_rev;
  encoder_prev_roll_ = roll_unwrapped_;
  encoder_count_ =
      static_cast<std::int64_t>(std::floor((roll_unwrapped_ - s_.encoder.zero_deg * kDeg) / step));

  // The analogue chains are in their steady state at t = 0: before the run the body spun
  // on at its initial rates, so the chains are fed that motion for as long as their
  // latency and anti-alias filters remember (at most 0.2 s).
  TruthSample truth;
  truth.rate_rad_s = body_.rate_rad_s;
  truth.rate_dot_rad_s2 = Eigen::Vector3d::Zero();
  truth.spin_torque_n_m = spin_torque(0.0);
  double memory_s = 0.0;
  for (const SensorChain* c :
       {&s_.gyro.chain, &s_.accelerometer.chain, &s_.magnetometer.chain, &s_.light.chain}) {
    if (!c->enabled) continue;
    const double lowpass_s =
        c->lowpass_hz > 0.0 ? 8.0 / (2.0 * std::numbers::pi * c->lowpass_hz) : 0.0;
    memory_s = std::max(memory_s, c->latency_s + lowpass_s);
  }
  if (s_.gyro.chain.enabled && interval_mean) memory_s += 1.0 / s_.gyro.chain.rate_hz;
  memory_s = std::min(memory_s, 0.2 + (interval_mean ? 1.0 / s_.gyro.chain.rate_hz : 0.0));
  const double w = body_.rate_rad_s.norm();
  // At most 1e6 steps: the chains' memory is a fraction of a second.
  const int steps =
      memory_s > 0.0
          ? std::max(2, static_cast<int>(std::min(
                            1e6, std::ceil(memory_s * std::max(w, 1.0) / s_.body.max_step_rad))))
          : 0;
  const Eigen::Vector3d axis =
      w > 0.0 ? Eigen::Vector3d(body_.rate_rad_s / w) : Eigen::Vector3d::UnitX();
  for (int i = steps; i >= 0; --i) {
    const double t = -memory_s * i / std::max(steps, 1);
    truth.t_s = t;
    truth.attitude = body_.attitude * Eigen::Quaterniond(Eigen::AngleAxisd(w * t, axis));
    truth.roll_rad = roll_unwrapped_ + body_.rate_rad_s.x() * t;
    sense(truth, i == steps ? 0.0 : memory_s / std::max(steps, 1));
  }
  rate_dot_ = rigid_body_derivative(body_, inertia_, body_torque(0.0, body_)).rate_dot;
}

const SensorChain& Simulator::chain(std::size_t sensor) const noexcept {
  switch (sensor) {
    case kOwnGyro:
      return s_.gyro.chain;
    case kOwnAccelerometer:
      return s_.accelerometer.chain;
    case kOwnMagnetometer:
      return s_.magnetometer.chain;
    default:
      return s_.light.chain;
  }
}

double Simulator::spin_torque(double t) const {
  return s_.torque.spin.at(t) + torque_noise_;
}

Eigen::Vector3d Simulator::body_torque(double t, const RigidBodyState& x) const {
  const auto& w = x.rate_rad_s;
  const auto& tq = s_.torque;
  Eigen::Vector3d torque(spin_torque(t) - s_.body.friction_n_m_s * w.x(),
                         -s_.body.transverse_damping_n_m_s * w.y(),
                         -s_.body.transverse_damping_n_m_s * w.z());
  if (tq.transverse_amplitude_n_m != 0.0) {
    const double phase = 2.0 * std::numbers::pi * tq.transverse_frequency_hz * t;
    torque.y() += tq.transverse_amplitude_n_m * std::cos(phase);
    torque.z() += tq.transverse_amplitude_n_m * std::sin(phase);
  }
  return torque;
}

std::vector<Channel> Simulator::columns() const {
  std::vector<Channel> c;
  if (s_.gyro.chain.enabled) c.push_back(Channel::gyro_x);
  if (s_.accelerometer.chain.enabled) {
    c.push_back(Channel::acc_y);
    c.push_back(Channel::acc_z);
  }
  if (s_.magnetometer.chain.enabled) {
    if (s_.magnetometer.axial) c.push_back(Channel::mag_x);
    c.push_back(Channel::mag_y);
    c.push_back(Channel::mag_z);
  }
  if (s_.light.chain.enabled) {
    c.push_back(Channel::light_1);
    c.push_back(Channel::light_2);
  }
  if (s_.encoder.enabled) c.push_back(Channel::encoder);
  if (s_.write_truth) {
    c.push_back(Channel::roll_true);
    c.push_back(Channel::rate_true);
    c.push_back(Channel::gyro_bias_true);
    c.push_back(Channel::gyro_scale_error_true);
  }
  if (s_.writes_sample_time()) c.push_back(Channel::t_true);
  return c;
}

void Simulator::sense(const TruthSample& x, double h) {
  const Eigen::Matrix3d R = x.attitude.toRotationMatrix();  // body -> reference
  const Eigen::Vector3d& w = x.rate_rad_s;
  if (s_.gyro.chain.enabled) {
    const auto& m = s_.gyro.misalignment_rad;
    gyro_chain_.push(x.t_s, Eigen::Matrix<double, 1, 1>(w.x() + m[0] * w.y() + m[1] * w.z()), h);
    const auto& gs = s_.gyro.g_sensitivity_rad_s_per_m_s2;
    if (gs != std::array<double, 3>{0.0, 0.0, 0.0}) {
      // The specific force at the gyro, as the accelerometer's below.
      const auto& p = s_.gyro.position_m;
      const Eigen::Vector3d r(p[0], p[1], p[2]);
      Eigen::Vector3d f = x.rate_dot_rad_s2.cross(r) + w.cross(w.cross(r));
      if (s_.gravity) f -= R.transpose() * fields_.gravity_m_s2;
      gyro_g_chain_.push(
          x.t_s, Eigen::Matrix<double, 1, 1>(gs[0] * f.x() + gs[1] * f.y() + gs[2] * f.z()), h);
    }
  }
  if (s_.accelerometer.chain.enabled) {
    const auto& p = s_.accelerometer.position_m;
    const Eigen::Vector3d r(p[0], p[1], p[2]);
    Eigen::Vector3d f = x.rate_dot_rad_s2.cross(r) + w.cross(w.cross(r));
    if (s_.gravity) f -= R.transpose() * fields_.gravity_m_s2;  // specific force
    acc_chain_.push(x.t_s, Eigen::Vector2d(f.y(), f.z()), h);
  }
  if (s_.magnetometer.chain.enabled) {
    const auto& mm = s_.magnetometer;
    Eigen::Vector3d ref = fields_.magnetic;
    ref += x.spin_torque_n_m * Eigen::Vector3d(mm.motor_field_per_n_m[0], mm.motor_field_per_n_m[1],
                                               mm.motor_field_per_n_m[2]);
    Eigen::Vector3d body = Eigen::Vector3d::Zero();
    for (const auto& d : mm.disturbances) {
      if (!disturbance_on(d, x.t_s)) continue;
      const Eigen::Vector3d v(d.field[0], d.field[1], d.field[2]);
      (d.body_fixed ? body : ref) += v;
    }
    body += R.transpose() * ref;
    const Eigen::Matrix3d soft =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(mm.soft_iron.data());
    const Eigen::Vector3d measured =
        soft * body + Eigen::Vector3d(mm.hard_iron[0], mm.hard_iron[1], mm.hard_iron[2]);
    mag_chain_.push(x.t_s, measured, h);
  }
  if (s_.light.chain.enabled) {
    const auto& lm = s_.light;
    const Eigen::Vector3d source_b = R.transpose() * light_source_ref_;
    bool occluded = false;
    for (const auto& o : lm.occlusions) occluded = occluded || (x.t_s >= o[0] && x.t_s < o[1]);
    double glare = 0.0;
    for (const auto& g : lm.glare)
      if (x.t_s >= g[0] && x.t_s < g[1]) glare += g[2];
    Eigen::Vector2d level;
    for (int i = 0; i < 2; ++i) {
      const Eigen::Vector3d& normal_b = light_normals_b_[static_cast<std::size_t>(i)];
      level(i) = lm.ambient + glare + (occluded ? 0.0 : light_response(lm, normal_b, source_b));
    }
    light_chain_.push(x.t_s, level, h);
  }
}

void Simulator::advance_to(double t_end) {
  const double dt = t_end - t_;
  if (dt <= 0.0) return;
  // Random torque: first-order low-passed white noise, held over the tick (truth seed).
  if (s_.torque.noise_n_m > 0.0) {
    const double a = std::exp(-2.0 * std::numbers::pi * s_.torque.noise_corner_hz * dt);
    torque_noise_ =
        a * torque_noise_ + std::sqrt(1.0 - a * a) * s_.torque.noise_n_m * truth_rng_.gaussian();
  }
  // Sub-steps: a rotation of at most max_step_rad each, and shorter than the inverse of
  // the stiffness (friction or damping over inertia: RK4 is stable for h lambda < 2.78).
  // The rate used is at most twice the scenario's bound (Scenario::validate()), so the
  // step count stays bounded whatever the integration does.
  const double w = std::min(body_.rate_rad_s.norm() + rate_dot_.norm() * dt, 2.0 * rate_bound_);
  const double substeps =
      std::max({1.0, std::ceil(w * dt / s_.body.max_step_rad), std::ceil(dt * stiffness_)});
  const int n = static_cast<int>(std::min(substeps, 1e9));
  const double h = dt / n;
  const double step = 2.0 * std::numbers::pi / s_.encoder.counts_per_rev;
  const double zero = s_.encoder.zero_deg * kDeg;
  const auto torque = [this](double t, const RigidBodyState& x) { return body_torque(t, x); };
  for (int i = 0; i < n; ++i) {
    const double t0 = t_;
    body_ = rk4_step(body_, t0, h, inertia_, torque);
    t_ = (i + 1 == n) ? t_end : t0 + h;
    const double twist = twist_about_x(body_.attitude);
    const double roll_prev = roll_unwrapped_;
    roll_unwrapped_ += wrap_pi(twist - last_twist_);
    last_twist_ = twist;

    TruthSample truth;
    truth.t_s = t_;
    truth.attitude = body_.attitude;
    truth.rate_rad_s = body_.rate_rad_s;
    rate_dot_ = rigid_body_derivative(body_, inertia_, body_torque(t_, body_)).rate_dot;
    truth.rate_dot_rad_s2 = rate_dot_;
    truth.roll_rad = roll_unwrapped_;
    truth.spin_torque_n_m = spin_torque(t_);
    sense(truth, h);

    // Encoder edges crossed during this step.
    if (s_.encoder.enabled) {
      const auto count = static_cast<std::int64_t>(std::floor((roll_unwrapped_ - zero) / step));
      while (count != encoder_count_) {
        const bool up = count > encoder_count_;
        const double edge_angle =
            zero + static_cast<double>(up ? encoder_count_ + 1 : encoder_count_) * step;
        encoder_count_ += up ? 1 : -1;
        if (!s_.encoder.edges) continue;
        const double f = (edge_angle - roll_prev) / (roll_unwrapped_ - roll_prev);
        double te = t0 + std::clamp(f, 0.0, 1.0) * (t_ - t0);
        te += s_.encoder.edge_jitter_s * encoder_noise_.gaussian();
        io::LogRow edge;
        edge.t_s = te;
        edge.set(Channel::encoder, static_cast<double>(encoder_count_));
        pending_.push_back(edge);
      }
    }
  }
}

void Simulator::sample_gyro(io::LogRow& row, double t, double dt_g, bool first) {
  const auto& g = s_.gyro;
  if (!first) {
    gyro_rrw_ += g.rate_random_walk * std::sqrt(dt_g) * gyro_noise_.gaussian();
    if (g.bias_instability_rad_s > 0.0) {
      const double a = std::exp(-dt_g / g.bias_correlation_s);
      gyro_gm_ =
          a * gyro_gm_ + std::sqrt(1.0 - a * a) * g.bias_instability_rad_s * gyro_noise_.gaussian();
    }
  }
  const double signal =
      g.output == GyroModel::Output::interval_mean ? gyro_chain_.mean(t)(0) : gyro_chain_.at(t)(0);
  double bias = gyro_bias_ + gyro_rrw_ + gyro_gm_;
  double scale = gyro_scale_;
  if (g.has_environment_terms()) {
    // Temperature coefficients against the reference temperature, and the g-sensitive
    // error of the specific force the gyro saw (through its own chain).
    const double dT = s_.temperature.at(t, s_.duration_s) - g.reference_temperature_degc;
    const double g_error = g.output == GyroModel::Output::interval_mean ? gyro_g_chain_.mean(t)(0)
                                                                        : gyro_g_chain_.at(t)(0);
    gyro_env_bias_ = g.bias_temperature_rad_s_per_k * dT + g_error;
    gyro_env_scale_ = g.scale_error_temperature_per_k * dT;
    bias += gyro_env_bias_;
    scale += gyro_env_scale_;
  }
  double v = (1.0 + scale) * signal + bias + g.noise_sigma_rad_s * gyro_noise_.gaussian();
  if (g.digital_lowpass_hz > 0.0) {
    // y_n = y_{n-1} + a (x_n - y_{n-1}), started in its steady state.
    const double a = 1.0 - std::exp(-2.0 * std::numbers::pi * g.digital_lowpass_hz * dt_g);
    gyro_dlpf_ = gyro_dlpf_started_ ? gyro_dlpf_ + a * (v - gyro_dlpf_) : v;
    gyro_dlpf_started_ = true;
    v = gyro_dlpf_;
  }
  row.set(Channel::gyro_x, digitise(v, g.chain));
}

void Simulator::sample_accelerometer(io::LogRow& row, double t) {
  const auto& a = s_.accelerometer;
  const Eigen::Vector2d f = acc_chain_.at(t);
  for (int i = 0; i < 2; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double v = (1.0 + a.scale_error[k]) * f(i) + a.bias_m_s2[k] +
                     a.noise_sigma_m_s2 * acc_noise_.gaussian();
    row.set(i == 0 ? Channel::acc_y : Channel::acc_z, digitise(v, a.chain));
  }
}

void Simulator::sample_magnetometer(io::LogRow& row, double t) {
  const auto& m = s_.magnetometer;
  const Eigen::Vector3d b = mag_chain_.at(t);
  const double nx = mag_sigma_ * mag_noise_.gaussian();
  const double ny = mag_sigma_ * mag_noise_.gaussian();
  const double nz = mag_sigma_ * mag_noise_.gaussian();
  if (m.axial) row.set(Channel::mag_x, digitise(b.x() + nx, m.chain));
  row.set(Channel::mag_y, digitise(b.y() + ny, m.chain));
  row.set(Channel::mag_z, digitise(b.z() + nz, m.chain));
}

void Simulator::sample_light(io::LogRow& row, double t) {
  const auto& l = s_.light;
  const Eigen::Vector2d v = light_chain_.at(t);
  const double sigma = l.noise_relative * l.amplitude;
  row.set(Channel::light_1, digitise(v(0) + sigma * light_noise_.gaussian(), l.chain));
  row.set(Channel::light_2, digitise(v(1) + sigma * light_noise_.gaussian(), l.chain));
}

void Simulator::sample_truth(io::LogRow& row, double t) {
  if (!s_.write_truth) return;
  row.set(Channel::roll_true, roll_unwrapped_);
  row.set(Channel::rate_true, body_.rate_rad_s.x());
  if (s_.gyro.has_environment_terms()) {
    row.set(Channel::gyro_bias_true, gyro_bias_ + gyro_rrw_ + gyro_gm_ + gyro_env_bias_);
    row.set(Channel::gyro_scale_error_true, gyro_scale_ + gyro_env_scale_);
  } else {
    row.set(Channel::gyro_bias_true, gyro_bias_ + gyro_rrw_ + gyro_gm_);
    row.set(Channel::gyro_scale_error_true, gyro_scale_);
  }
  if (s_.writes_sample_time()) row.set(Channel::t_true, s_.host.clock(t));
}

void Simulator::emit_tick(io::LogRow& row) {
  const double dt = 1.0 / s_.rate_hz;
  const double t = static_cast<double>(tick_) * dt;
  row.mask = 0;
  row.t_s = t + s_.timestamp_jitter_s * stamp_noise_.gaussian();
  if (s_.gyro.chain.enabled && !own_[kOwnGyro].own && tick_ % gyro_every_ == 0)
    sample_gyro(row, t, static_cast<double>(gyro_every_) * dt, tick_ == 0);
  if (s_.accelerometer.chain.enabled && !own_[kOwnAccelerometer].own && tick_ % acc_every_ == 0)
    sample_accelerometer(row, t);
  if (s_.magnetometer.chain.enabled && !own_[kOwnMagnetometer].own && tick_ % mag_every_ == 0)
    sample_magnetometer(row, t);
  if (s_.light.chain.enabled && !own_[kOwnLight].own && tick_ % light_every_ == 0)
    sample_light(row, t);
  if (s_.encoder.enabled && !s_.encoder.edges && tick_ % encoder_every_ == 0)
    row.set(Channel::encoder, static_cast<double>(encoder_count_));
  // Sensors of their own whose sample falls on this tick share its row.
  if (next_own_s() <= t + kSameInstant_s) emit_own(row, t);
  sample_truth(row, t);
}

double Simulator::next_own_s() const noexcept {
  double next = kInf;
  for (const auto& o : own_)
    if (o.own && o.next_s() <= s_.duration_s + 1e-9) next = std::min(next, o.next_s());
  return next;
}

void Simulator::emit_own(io::LogRow& row, double t) {
  for (std::size_t i = 0; i < kSensors; ++i) {
    OwnSchedule& o = own_[i];
    if (!o.own || o.next_s() > s_.duration_s + 1e-9 || o.next_s() > t + kSameInstant_s) continue;
    switch (i) {
      case kOwnGyro:
        sample_gyro(row, t, 1.0 / o.rate_hz, o.n == 0);
        break;
      case kOwnAccelerometer:
        sample_accelerometer(row, t);
        break;
      case kOwnMagnetometer:
        sample_magnetometer(row, t);
        break;
      default:
        sample_light(row, t);
        break;
    }
    ++o.n;
  }
}

bool Simulator::next(io::LogRow& row) {
  return s_.host.enabled ? next_arrival(row) : next_sample(row);
}

bool Simulator::next_sample(io::LogRow& row) {
  do {
    if (!next_tick_row(row)) return false;
  } while (!s_.faults.empty() && !inject_faults(row));
  // Written time stamps stay strictly increasing whatever the jitter.
  if (!(row.t_s > last_stamp_)) row.t_s = std::nextafter(last_stamp_, 1e300);
  last_stamp_ = row.t_s;
  return true;
}

bool Simulator::next_tick_row(io::LogRow& row) {
  while (pending_.empty()) {
    const bool ticks_left = tick_ < ticks_;
    const double t_tick = ticks_left ? static_cast<double>(tick_) / s_.rate_hz : kInf;
    const double t_own = next_own_s();
    if (!ticks_left && t_own == kInf) return false;
    if (t_own < t_tick - kSameInstant_s) {
      // A sample of a sensor on rows of its own, between two logger ticks.
      advance_to(t_own);
      io::LogRow own_row;
      own_row.t_s = t_own + s_.timestamp_jitter_s * stamp_noise_.gaussian();
      emit_own(own_row, t_own);
      sample_truth(own_row, t_own);
      pending_.push_back(own_row);
      continue;
    }
    advance_to(t_tick);
    io::LogRow tick_row;
    emit_tick(tick_row);
    if (tick_row.mask != 0) pending_.push_back(tick_row);
    ++tick_;
  }
  row = pending_.front();
  pending_.pop_front();
  return true;
}

namespace {

// The channels of a faulty sensor (up to three; the transverse pair last).
struct FaultChannels {
  std::array<Channel, 3> c{};
  std::size_t n{0};
};

FaultChannels channels_of(SensorFault::Sensor s) noexcept {
  switch (s) {
    case SensorFault::Sensor::gyro:
      return {{Channel::gyro_x}, 1};
    case SensorFault::Sensor::accelerometer:
      return {{Channel::acc_y, Channel::acc_z}, 2};
    case SensorFault::Sensor::magnetometer:
      return {{Channel::mag_x, Channel::mag_y, Channel::mag_z}, 3};
    case SensorFault::Sensor::light:
      return {{Channel::light_1, Channel::light_2}, 2};
  }
  return {};
}

// Whether a row holds any sensor's sample (not only truth columns).
bool has_sensor_cell(const io::LogRow& row) noexcept {
  for (std::size_t c = 0; c < io::kChannelCount; ++c)
    if (!io::is_truth(static_cast<Channel>(c)) && row.has(static_cast<Channel>(c))) return true;
  return false;
}

}  // namespace

bool Simulator::inject_faults(io::LogRow& row) {
  // The fault's window is of the samples' instants: the row's stamp before any host.
  const double t = row.t_s;
  fault_hold_.resize(s_.faults.size());
  fault_held_.resize(s_.faults.size(), 0);
  for (std::size_t i = 0; i < s_.faults.size(); ++i) {
    const SensorFault& f = s_.faults[i];
    const FaultChannels ch = channels_of(f.sensor);
    bool present = false;
    for (std::size_t k = 0; k < ch.n; ++k) present = present || row.has(ch.c[k]);
    if (!present || !f.active(t)) continue;
    switch (f.kind) {
      case SensorFault::Kind::gap:
        for (std::size_t k = 0; k < ch.n; ++k) row.clear(ch.c[k]);
        break;
      case SensorFault::Kind::stuck:
        if (fault_held_[i] == 0) {
          for (std::size_t k = 0; k < ch.n; ++k) fault_hold_[i][k] = row[ch.c[k]];
          fault_held_[i] = 1;
        }
        for (std::size_t k = 0; k < ch.n; ++k)
          if (row.has(ch.c[k])) row.set(ch.c[k], fault_hold_[i][k]);
        break;
      case SensorFault::Kind::scale:
      case SensorFault::Kind::invert: {
        const double g = f.kind == SensorFault::Kind::scale ? f.factor : -1.0;
        for (std::size_t k = 0; k < ch.n; ++k)
          if (row.has(ch.c[k])) row.set(ch.c[k], g * row[ch.c[k]]);
        break;
      }
      case SensorFault::Kind::swap:
        if (ch.n >= 2 && row.has(ch.c[ch.n - 2]) && row.has(ch.c[ch.n - 1])) {
          const double a = row[ch.c[ch.n - 2]];
          row.set(ch.c[ch.n - 2], row[ch.c[ch.n - 1]]);
          row.set(ch.c[ch.n - 1], a);
        }
        break;
    }
  }
  return has_sensor_cell(row);
}

bool Simulator::next_arrival(io::LogRow& row) {
  const double read_s = s_.host.sample_read_s;
  const auto& interval = s_.host.read_interval_s;
  while (arrived_.empty()) {
    std::size_t waiting = 0;
    for (const auto& f : fifo_) waiting += f.size();
    // Take the samples until one is later than any FIFO read of this burst can begin.
    while (!samples_done_ &&
           !(last_sample_s_ > next_read_s_ + static_cast<double>(waiting + 1) * read_s)) {
      io::LogRow r;
      if (!next_sample(r)) {
        samples_done_ = true;
        break;
      }
      last_sample_s_ = r.t_s;
      std::array<io::LogRow, 4> part{};
      for (std::size_t c = 0; c < io::kChannelCount; ++c) {
        const auto ch = static_cast<Channel>(c);
        if (!r.has(ch)) continue;
        const int d = device_of(ch);
        if (d < 0) continue;
        part[static_cast<std::size_t>(d)].set(ch, r[ch]);
      }
      for (std::size_t d = 0; d < part.size(); ++d) {
        if (part[d].mask == 0) continue;
        part[d].t_s = r.t_s;  // the sample instant until it is read
        for (std::size_t c = 0; c < io::kChannelCount; ++c)
          if (io::is_truth(static_cast<Channel>(c)) && r.has(static_cast<Channel>(c)))
            part[d].set(static_cast<Channel>(c), r[static_cast<Channel>(c)]);
        fifo_[d].push_back(part[d]);
        ++waiting;
      }
    }
    if (samples_done_ && waiting == 0) return false;
    // One read: each FIFO in turn, every sample taken before its read began, oldest first.
    double clock = next_read_s_;
    for (auto& f : fifo_) {
      const double begin = clock;
      while (!f.empty() && f.front().t_s <= begin) {
        clock += read_s;
        io::LogRow r = f.front();
        f.pop_front();
        r.t_s = s_.host.clock(clock);
        arrived_.push_back(r);
      }
    }
    next_read_s_ = std::max(
        next_read_s_ + interval[0] + (interval[1] - interval[0]) * host_rng_.uniform(), clock);
  }
  row = arrived_.front();
  arrived_.pop_front();
  return true;
}

}  // namespace spinroll::sim
