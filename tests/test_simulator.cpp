// The first simulator: dynamics against the closed form, determinism, noise statistics,
// and the sign convention of docs/formats.md section 1 from simulated field to roll.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "estimation_helpers.hpp"
#include "spinroll/config/scenario_file.hpp"
#include "spinroll/core/angle.hpp"
#include "spinroll/sim/simulator.hpp"
#include "spinroll/sources/magnetometer/model.hpp"

namespace spinroll {
namespace {

using io::Channel;

sim::Scenario paper_scenario() {
  return test::load_scenario("paper-fig3-magnetometer.toml");
}

TEST(Simulator, ConstantTorqueSpinUpMatchesTheClosedForm) {
  sim::Scenario s;
  s.duration_s = 10.0;
  s.rate_hz = 1000.0;
  s.torque.spin.kind = sim::TorqueProfile::Kind::constant;
  s.torque.spin.mean_n_m = 0.2;
  s.body.inertia_kg_m2 = {1e-3, 2e-3, 2e-3};
  s.body.friction_n_m_s = 1e-3;
  s.body.initial_rate_rad_s = 20.0;
  s.body.initial_roll_rad = 0.3;
  s.gyro.noise_sigma_rad_s = 0.0;
  s.magnetometer.noise_relative = 0.0;
  ASSERT_FALSE(s.validate());
  const double w_inf = s.torque.spin.mean_n_m / s.body.friction_n_m_s;  // 200 rad/s
  const double tau = s.body.inertia_kg_m2[0] / s.body.friction_n_m_s;
  sim::Simulator sim(s, 1);
  io::LogRow row;
  double max_roll_err = 0.0, max_rate_err = 0.0;
  while (sim.next(row)) {
    const double t = row.t_s;
    const double decay = std::exp(-t / tau);
    const double w = w_inf + (20.0 - w_inf) * decay;
    const double a = 0.3 + w_inf * t + (20.0 - w_inf) * tau * (1.0 - decay);
    max_roll_err = std::max(max_roll_err, std::fabs(row[Channel::roll_true] - a));
    max_rate_err = std::max(max_rate_err, std::fabs(row[Channel::rate_true] - w));
  }
  // Far below any sensor noise: a 1 % magnetometer is 1e-2 rad, a gyro's integrated
  // noise over one sample 3e-5 rad; this is 2000 rad of roll in 10 s.
  EXPECT_LT(max_roll_err, 1e-6);
  EXPECT_LT(max_rate_err, 1e-9);
  RecordProperty("max_roll_integration_error_rad", std::to_string(max_roll_err));

  // RK4 is fourth order: halving the step divides the error by about 16.
  s.body.max_step_rad *= 0.5;
  sim::Simulator finer(s, 1);
  double finer_err = 0.0;
  while (finer.next(row)) {
    const double t = row.t_s;
    const double decay = std::exp(-t / tau);
    const double a = 0.3 + w_inf * t + (20.0 - w_inf) * tau * (1.0 - decay);
    finer_err = std::max(finer_err, std::fabs(row[Channel::roll_true] - a));
  }
  EXPECT_LT(finer_err, max_roll_err / 8.0) << finer_err << " vs " << max_roll_err;
}

TEST(Simulator, SameSeedSameRowsOtherSeedOtherNoise) {
  sim::Scenario s = paper_scenario();
  s.duration_s = 1.0;
  const auto run = [&](std::uint64_t seed) {
    sim::Simulator sim(s, seed);
    std::vector<double> v;
    io::LogRow row;
    while (sim.next(row)) {
      v.push_back(row[Channel::gyro_x]);
      v.push_back(row[Channel::mag_y]);
    }
    return v;
  };
  EXPECT_EQ(run(5), run(5));
  EXPECT_NE(run(5), run(6));
}

TEST(Simulator, GyroAndMagnetometerNoiseHaveTheirConfiguredVariance) {
  sim::Scenario s = paper_scenario();
  s.duration_s = 20.0;
  sim::Simulator sim(s, 9);
  io::LogRow row;
  double gyro_sq = 0.0, gyro_sum = 0.0, mag_sq = 0.0;
  std::size_t n = 0;
  while (sim.next(row)) {
    const double w = row[Channel::rate_true];
    const double g = row[Channel::gyro_x] - ((1.0 + s.gyro.scale_error) * w + s.gyro.bias_rad_s);
    gyro_sum += g;
    gyro_sq += g * g;
    const double a = row[Channel::roll_true];
    const double my = row[Channel::mag_y] - std::cos(a) * s.magnetometer.field[1];
    mag_sq += my * my;
    ++n;
  }
  const double N = static_cast<double>(n);
  // Sample variance of N Gaussian samples: relative sd sqrt(2/N) = 0.0045; 4 sd bounds.
  const double bound = 4.0 * std::sqrt(2.0 / N);
  EXPECT_NEAR(gyro_sq / N / 0.001, 1.0, bound);
  EXPECT_NEAR(gyro_sum / N, 0.0, 4.0 * std::sqrt(0.001 / N));
  EXPECT_NEAR(mag_sq / N / 1e-4, 1.0, bound);
}

TEST(SignConvention, PositiveSpinTurnsTheMagnetometerRollPositive) {
  // A body spinning positively about x sees a reference-fixed field turn negatively;
  // atan2(-m_z, m_y) of docs/formats.md section 1 gives back +alpha.
  sim::Scenario s = paper_scenario();
  s.duration_s = 0.05;
  s.magnetometer.noise_relative = 0.0;
  for (const double beta : {0.0, 0.7, -2.0}) {  // field direction in the reference frame
    s.magnetometer.field = {3.0, 20.0 * std::cos(beta), 20.0 * std::sin(beta)};
    sim::Simulator sim(s, 1);
    io::LogRow row;
    double last = 0.0;
    int n = 0;
    while (sim.next(row)) {
      const double roll_m = magnetometer_roll(row[Channel::mag_y], row[Channel::mag_z]);
      // The field direction is the roll zero: roll_m = alpha - beta.
      ASSERT_NEAR(wrap_pi(roll_m - (row[Channel::roll_true] - beta)), 0.0, 1e-9) << row.t_s;
      if (n++ > 0) {
        const double step = wrap_pi(roll_m - last);
        ASSERT_GT(step, 0.0);  // positive spin, positive increments
      }
      last = roll_m;
    }
  }
}

TEST(ScenarioFile, RejectsUnknownKeysWithTheirLine) {
  const std::string path = ::testing::TempDir() + "/bad-scenario.toml";
  {
    FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("[simulation]\nduration_s = 1.0\n\n[gyro]\nbias_rads = 0.1\n", f);
    std::fclose(f);
  }
  sim::Scenario s;
  const auto e = config::load_scenario(path, s);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->line, 5u);
  EXPECT_NE(e->message.find("gyro.bias_rads"), std::string::npos) << e->message;
}

}  // namespace
}  // namespace spinroll
