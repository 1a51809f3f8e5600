// The gyro's g-sensitivity and temperature coefficients in the simulator (MATLAB
// gyroparams' AccelerationBias, TemperatureBias, TemperatureScaleFactor).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "estimation_helpers.hpp"
#include "spinroll/sim/simulator.hpp"

namespace spinroll {
namespace {

using io::Channel;

// A quiet gyro: no noise, no filter, constant spin without friction and without gravity, so
// gyro_x - (1 + k) rate_true is the bias exactly.
sim::Scenario quiet_gyro() {
  sim::Scenario s;
  s.duration_s = 4.0;
  s.rate_hz = 100.0;
  s.gyro.chain.rate_hz = 100.0;
  s.torque.spin.kind = sim::TorqueProfile::Kind::constant;
  s.torque.spin.mean_n_m = 0.0;
  s.body.friction_n_m_s = 0.0;
  s.body.initial_rate_rad_s = 100.0;
  s.gyro.bias_rad_s = 0.01;
  s.gyro.scale_error = -0.05;
  s.gyro.noise_sigma_rad_s = 0.0;
  s.magnetometer.chain.enabled = false;
  s.gravity = false;
  return s;
}

TEST(GyroEnvironment, ATemperatureRampDriftsTheBiasAndScaleFactorAsConfigured) {
  sim::Scenario s = quiet_gyro();
  s.temperature.start_degc = 20.0;
  s.temperature.end_degc = 60.0;  // 10 K/s over the 4 s run
  s.gyro.reference_temperature_degc = 25.0;
  s.gyro.bias_temperature_rad_s_per_k = 2e-4;
  s.gyro.scale_error_temperature_per_k = 1e-4;
  ASSERT_FALSE(s.validate());
  const auto log = test::simulate(s, 1);
  ASSERT_GT(log.size(), 300u);
  for (const auto& row : log) {
    const double temp = 20.0 + 10.0 * row.t_s;
    const double bias = 0.01 + 2e-4 * (temp - 25.0);
    const double k = -0.05 + 1e-4 * (temp - 25.0);
    ASSERT_NEAR(row[Channel::gyro_bias_true], bias, 1e-12) << row.t_s;
    ASSERT_NEAR(row[Channel::gyro_scale_error_true], k, 1e-12) << row.t_s;
    ASSERT_NEAR(row[Channel::gyro_x], (1.0 + k) * row[Channel::rate_true] + bias, 1e-9) << row.t_s;
  }
  // The drift over the run: 40 K at 2e-4 rad/s/K.
  EXPECT_NEAR(log.back()[Channel::gyro_bias_true] - log.front()[Channel::gyro_bias_true],
              40.0 * 2e-4, 1e-12);

  // A constant temperature away from the reference is a constant offset.
  s.temperature.end_degc.reset();
  s.temperature.start_degc = 35.0;
  for (const auto& row : test::simulate(s, 1))
    ASSERT_NEAR(row[Channel::gyro_bias_true], 0.01 + 2e-4 * 10.0, 1e-12);
}

TEST(GyroEnvironment, GSensitivityAddsTheBiasOfTheSpecificForce) {
  // Off the axis by r on +y at a constant spin w: the centripetal specific force
  // f_y = -w^2 r, so the bias gains g_y (-w^2 r).
  sim::Scenario s = quiet_gyro();
  s.gyro.position_m = {0.0, 0.02, 0.0};
  s.gyro.g_sensitivity_rad_s_per_m_s2 = {0.0, 1e-4, 0.0};
  const auto log = test::simulate(s, 1);
  for (const auto& row : log) {
    const double w = row[Channel::rate_true];
    const double bias = 0.01 + 1e-4 * (-w * w * 0.02);
    ASSERT_NEAR(w, 100.0, 1e-9);
    ASSERT_NEAR(row[Channel::gyro_bias_true], bias, 1e-9) << row.t_s;
    ASSERT_NEAR(row[Channel::gyro_x], 0.95 * w + bias, 1e-9) << row.t_s;
  }

  // On the axis, the axis vertical: the specific force is gravity's reaction along +x, and
  // g-sensitivity along x gives g_x |g| (WGS84 normal gravity at the site, about 9.81).
  s = quiet_gyro();
  s.gravity = true;
  s.site.axis_elevation_deg = 90.0;
  s.gyro.g_sensitivity_rad_s_per_m_s2 = {1e-3, 0.0, 0.0};
  for (const auto& row : test::simulate(s, 1)) {
    const double extra = row[Channel::gyro_bias_true] - 0.01;
    ASSERT_GT(extra, 1e-3 * 9.78) << row.t_s;
    ASSERT_LT(extra, 1e-3 * 9.84) << row.t_s;
  }
}

}  // namespace
}  // namespace spinroll
