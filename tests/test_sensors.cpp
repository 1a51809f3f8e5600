// The simulator's rigid body and sensor models: conservation laws, the contract's
// accelerometer and light-sensor geometry, and each error model's statistics.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "estimation_helpers.hpp"
#include "spinroll/core/angle.hpp"
#include "spinroll/sim/simulator.hpp"

namespace spinroll {
namespace {

using io::Channel;
constexpr double kDeg = std::numbers::pi / 180.0;

// A quiet scenario: pure spin, no noise, every sensor on at 1 kHz.
sim::Scenario quiet() {
  sim::Scenario s;
  s.duration_s = 2.0;
  s.torque.spin.kind = sim::TorqueProfile::Kind::constant;
  s.torque.spin.mean_n_m = 0.1;
  s.body.friction_n_m_s = 1e-3;
  s.body.initial_rate_rad_s = 100.0;
  s.gyro.bias_rad_s = 0.0;
  s.gyro.scale_error = 0.0;
  s.gyro.noise_sigma_rad_s = 0.0;
  s.magnetometer.noise_relative = 0.0;
  s.accelerometer.chain.enabled = true;
  s.accelerometer.noise_sigma_m_s2 = 0.0;
  s.light.chain.enabled = true;
  s.light.noise_relative = 0.0;
  s.encoder.enabled = true;
  return s;
}

std::vector<io::LogRow> run(const sim::Scenario& s, std::uint64_t seed = 1) {
  return test::simulate(s, seed);
}

TEST(RigidBody, TorqueFreeMotionConservesEnergyAndAngularMomentum) {
  // An asymmetric body tumbling about all three axes: Euler's equations with no torque.
  sim::RigidBodyState x;
  x.rate_rad_s = Eigen::Vector3d(150.0, 3.0, -2.0);
  const Eigen::Vector3d J(1e-3, 2.5e-3, 3e-3);
  const double e0 = sim::kinetic_energy(x, J);
  const Eigen::Vector3d h0 = sim::angular_momentum(x, J);
  const auto no_torque = [](double, const sim::RigidBodyState&) {
    return Eigen::Vector3d::Zero().eval();
  };
  const double h = 1e-4;  // 0.015 rad per step
  for (int i = 0; i < 100000; ++i) x = sim::rk4_step(x, i * h, h, J, no_torque);
  EXPECT_NEAR(sim::kinetic_energy(x, J) / e0, 1.0, 1e-9);
  EXPECT_LT((sim::angular_momentum(x, J) - h0).norm() / h0.norm(), 1e-9);
  EXPECT_GT(std::fabs(x.rate_rad_s.y() - 3.0), 1e-3);  // it did nutate
}

TEST(SensorModels, AccelerometerReadsTheContractsKinematics) {
  // Axis horizontal, z up: acc_y = g sin(alpha) - omega^2 r, acc_z = g cos(alpha) + omega' r.
  sim::Scenario s = quiet();
  s.site.axis_elevation_deg = 0.0;
  s.accelerometer.position_m = {0.0, 0.02, 0.0};
  sim::ReferenceFields f;
  ASSERT_FALSE(sim::reference_fields(s, "", f));
  const double g = -f.gravity_m_s2.z();
  EXPECT_NEAR(g, 9.80, 0.01);
  // Horizontal axis: gravity is transverse, along -z. (Above the ellipsoid normal gravity
  // leans by about 1e-6 rad per km toward the equator: 4e-6 m/s^2 along a north axis here.)
  EXPECT_NEAR(f.gravity_m_s2.x(), 0.0, 1e-5);
  EXPECT_NEAR(f.gravity_m_s2.y(), 0.0, 1e-12);
  const double J = s.body.inertia_kg_m2[0], c = s.body.friction_n_m_s;
  for (const auto& r : run(s)) {
    const double a = r[Channel::roll_true], w = r[Channel::rate_true];
    const double wdot = (s.torque.spin.mean_n_m - c * w) / J;
    ASSERT_NEAR(r[Channel::acc_y], g * std::sin(a) - w * w * 0.02, 1e-6) << r.t_s;
    ASSERT_NEAR(r[Channel::acc_z], g * std::cos(a) + wdot * 0.02, 1e-6) << r.t_s;
  }
}

TEST(SensorModels, LightPeaksWhereTheSourceIsSeenStraightOn) {
  // light_k peaks when alpha + phi_k = beta (docs/formats.md section 2).
  sim::Scenario s = quiet();
  s.light.source_angle_deg = 40.0;
  s.light.ambient = 0.0;
  const auto rows = run(s);
  for (int k = 0; k < 2; ++k) {
    const Channel c = k == 0 ? Channel::light_1 : Channel::light_2;
    const double phi = s.light.sensor_angles_deg[static_cast<std::size_t>(k)] * kDeg;
    for (const auto& r : rows) {
      const double expected = 0.5 * (1.0 + std::cos(r[Channel::roll_true] + phi - 40.0 * kDeg));
      ASSERT_NEAR(r[c], expected, 1e-9);
    }
  }
}

TEST(SensorModels, EncoderCountsFifteenDegreeSteps) {
  sim::Scenario s = quiet();
  s.encoder.counts_per_rev = 24;
  const auto rows = run(s);
  for (const auto& r : rows) {
    const double n = r[Channel::encoder];
    const double a = r[Channel::roll_true];
    ASSERT_LE(n * 15.0 * kDeg, a + 1e-12);
    ASSERT_GT((n + 1.0) * 15.0 * kDeg, a);
  }
  // Edge rows: one row per edge, only the encoder cell, at the crossing time.
  s.encoder.edges = true;
  int edges = 0;
  double prev_count = 0;
  bool first = true;
  for (const auto& r : run(s)) {
    if (r.mask != (1u << static_cast<unsigned>(Channel::encoder))) continue;
    if (!first) {
      ASSERT_EQ(r[Channel::encoder], prev_count + 1.0);
    }
    prev_count = r[Channel::encoder];
    first = false;
    ++edges;
  }
  const double turns = rows.back()[Channel::roll_true] / (2.0 * std::numbers::pi);
  EXPECT_NEAR(edges, turns * 24.0, 1.0);
}

TEST(SensorModels, SaturationClipsAndQuantisationSteps) {
  sim::Scenario s = quiet();
  s.gyro.chain.range = 120.0;  // the rate rises from 100 to ~... above 120 rad/s
  s.gyro.chain.lsb = 0.01;
  s.torque.spin.mean_n_m = 0.2;
  const auto rows = run(s);
  bool clipped = false;
  for (const auto& r : rows) {
    const double g = r[Channel::gyro_x];
    ASSERT_LE(g, 120.0);
    ASSERT_NEAR(g / 0.01, std::round(g / 0.01), 1e-6);  // on the quantisation grid
    if (r[Channel::rate_true] > 120.0) {
      ASSERT_EQ(g, 120.0);
      clipped = true;
    } else {
      ASSERT_NEAR(g, r[Channel::rate_true], 0.005 + 1e-9);
    }
  }
  EXPECT_TRUE(clipped);
}

TEST(SensorModels, LatencyDelaysTheSignal) {
  sim::Scenario s = quiet();
  s.gyro.chain.latency_s = 2.5e-3;
  const auto rows = run(s);
  // With a constant torque omega is smooth: the gyro reads omega(t - latency).
  for (std::size_t i = 10; i < rows.size(); ++i) {
    const double t = rows[i].t_s;
    // Interpolate the truth at t - latency from the rows.
    const double tq = t - 2.5e-3;
    const std::size_t j = static_cast<std::size_t>(std::floor(tq * 1000.0));
    const double w = tq * 1000.0 - static_cast<double>(j);
    const double expected =
        (1 - w) * rows[j][Channel::rate_true] + w * rows[j + 1][Channel::rate_true];
    ASSERT_NEAR(rows[i][Channel::gyro_x], expected, 1e-6);
  }
}

TEST(SensorModels, GyroAngleRandomWalkHasTheAllanSlopeMinusOneHalf) {
  // White rate noise of per-sample sigma at 1 kHz: Allan deviation N / sqrt(tau) with
  // N = sigma / sqrt(1000); checked at tau = 0.01 ... 1 s against 10 % (the estimate's
  // own scatter at tau = 1 s over 200 s is about 7 %).
  sim::Scenario s = quiet();
  s.duration_s = 200.0;
  s.gyro.noise_sigma_rad_s = 0.05;
  s.torque.spin.kind = sim::TorqueProfile::Kind::constant;
  s.torque.spin.mean_n_m = 0.1;  // steady 100 rad/s
  s.body.initial_rate_rad_s = 100.0;
  s.accelerometer.chain.enabled = false;
  s.light.chain.enabled = false;
  s.encoder.enabled = false;
  s.magnetometer.chain.enabled = false;
  std::vector<double> err;
  for (const auto& r : run(s, 4)) err.push_back(r[Channel::gyro_x] - r[Channel::rate_true]);
  const double N = 0.05 / std::sqrt(1000.0);
  for (const int m : {10, 100, 1000}) {
    // Non-overlapping Allan variance of cluster means of m samples.
    std::vector<double> means;
    for (std::size_t i = 0; i + static_cast<std::size_t>(m) <= err.size();
         i += static_cast<std::size_t>(m)) {
      double sum = 0;
      for (int k = 0; k < m; ++k) sum += err[i + static_cast<std::size_t>(k)];
      means.push_back(sum / m);
    }
    double av = 0;
    for (std::size_t i = 1; i < means.size(); ++i) av += 0.5 * std::pow(means[i] - means[i - 1], 2);
    av /= static_cast<double>(means.size() - 1);
    const double tau = m / 1000.0;
    EXPECT_NEAR(std::sqrt(av) / (N / std::sqrt(tau)), 1.0, 0.1) << "tau " << tau;
  }
}

TEST(SensorModels, ParameterSeedDrawsOtherSensorsNoiseSeedOtherNoise) {
  sim::Scenario s = quiet();
  s.gyro.bias_sigma_rad_s = 0.01;
  s.parameter_seed = 7;
  sim::Simulator a(s, 1), b(s, 2);
  EXPECT_EQ(a.gyro_bias_rad_s(), b.gyro_bias_rad_s());  // same parameter seed
  s.parameter_seed = 8;
  sim::Simulator c(s, 1);
  EXPECT_NE(a.gyro_bias_rad_s(), c.gyro_bias_rad_s());
}

TEST(SensorModels, MagnetometerSeesHardAndSoftIronAndDisturbances) {
  sim::Scenario s = quiet();
  s.magnetometer.field = {0.0, 20.0, 0.0};
  s.magnetometer.hard_iron = {0.0, 6.0, -3.0};
  s.magnetometer.soft_iron = {1, 0, 0, 0, 1.3, 0.2, 0, 0.2, 0.9};
  sim::FieldDisturbance d;
  d.field = {0.0, 0.0, 40.0};
  d.start_s = 1.0;
  d.end_s = 1.5;
  s.magnetometer.disturbances.push_back(d);
  for (const auto& r : run(s)) {
    const double a = r[Channel::roll_true];
    const bool on = r.t_s >= 1.0 && r.t_s < 1.5;
    // Reference field seen in the body: v_y' = cos a v_y + sin a v_z, v_z' = -sin a v_y + cos a
    // v_z.
    const double vy = 20.0, vz = on ? 40.0 : 0.0;
    const double by = std::cos(a) * vy + std::sin(a) * vz;
    const double bz = -std::sin(a) * vy + std::cos(a) * vz;
    ASSERT_NEAR(r[Channel::mag_y], 1.3 * by + 0.2 * bz + 6.0, 1e-6) << r.t_s;
    ASSERT_NEAR(r[Channel::mag_z], 0.2 * by + 0.9 * bz - 3.0, 1e-6) << r.t_s;
  }
}

}  // namespace
}  // namespace spinroll
