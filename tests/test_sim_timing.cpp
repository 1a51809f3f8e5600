// The simulator's timing models against the truth: sensors on rows of their own (a
// sampling phase, a rate that does not divide the logger's), the gyro's interval-mean
// output and digital low-pass delay, and a host logger that stamps samples on arrival.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "estimation_helpers.hpp"
#include "spinroll/config/scenario_file.hpp"
#include "spinroll/core/angle.hpp"
#include "spinroll/sim/simulator.hpp"

namespace spinroll {
namespace {

using io::Channel;

std::vector<io::LogRow> run(const sim::Scenario& s, std::uint64_t seed = 1) {
  EXPECT_FALSE(s.validate()) << *s.validate();
  sim::Simulator sim(s, seed);
  std::vector<io::LogRow> rows;
  io::LogRow row;
  while (sim.next(row)) rows.push_back(row);
  return rows;
}

/// A noise-free, error-free paper-like scenario of `duration_s`.
sim::Scenario ideal(double duration_s) {
  sim::Scenario s = test::load_scenario("paper-fig3-magnetometer.toml");
  s.duration_s = duration_s;
  s.gyro.noise_sigma_rad_s = 0.0;
  s.gyro.bias_rad_s = 0.0;
  s.gyro.scale_error = 0.0;
  s.magnetometer.noise_relative = 0.0;
  return s;
}

/// The magnetometer's roll, atan2(-mag_z, mag_y) (docs/formats.md section 1, field along +y).
double mag_roll(const io::LogRow& r) {
  return std::atan2(-r[Channel::mag_z], r[Channel::mag_y]);
}

TEST(SimTiming, MagnetometerOnRowsOfItsOwnHalfAMillisecondAfterTheGyro) {
  sim::Scenario s = ideal(2.0);
  s.magnetometer.field = {0.0, 20.0, 0.0};
  s.magnetometer.chain.phase_s = 0.0005;
  const auto rows = run(s);
  std::size_t gyro = 0, mag = 0;
  double worst = 0.0;
  for (const auto& r : rows) {
    ASSERT_NE(r.has(Channel::gyro_x), r.has(Channel::mag_y)) << "t = " << r.t_s;
    if (r.has(Channel::gyro_x)) {
      EXPECT_NEAR(r.t_s, static_cast<double>(gyro) / 1000.0, 1e-12);
      ++gyro;
    } else {
      EXPECT_NEAR(r.t_s, 0.0005 + static_cast<double>(mag) / 1000.0, 1e-12);
      // The field seen at the row's own instant: the magnetometer's roll is the true roll there.
      worst = std::max(worst, std::fabs(wrap_pi(mag_roll(r) - r[Channel::roll_true])));
      ++mag;
    }
  }
  EXPECT_EQ(gyro, 2001u);
  EXPECT_EQ(mag, 2000u);  // the last would be at 2.0005 s, after the run
  EXPECT_LT(worst, 1e-9);
}

TEST(SimTiming, MagnetometerAt75HzNextToA100HzGyro) {
  sim::Scenario s = ideal(3.0);
  s.rate_hz = 100.0;
  s.gyro.chain.rate_hz = 100.0;
  s.magnetometer.chain.rate_hz = 75.0;
  const auto rows = run(s);
  std::size_t gyro = 0, mag = 0, shared = 0;
  double worst = 0.0;
  for (const auto& r : rows) {
    if (r.has(Channel::gyro_x)) ++gyro;
    if (r.has(Channel::mag_y)) {
      EXPECT_NEAR(r.t_s, static_cast<double>(mag) / 75.0, 1e-9);
      worst = std::max(worst, std::fabs(wrap_pi(mag_roll(r) - r[Channel::roll_true])));
      ++mag;
      if (r.has(Channel::gyro_x)) ++shared;
    }
  }
  EXPECT_EQ(gyro, 301u);
  EXPECT_EQ(mag, 226u);
  EXPECT_EQ(shared, 76u);  // every 40 ms the two instants coincide
  EXPECT_EQ(rows.size(), 301u + 226u - 76u);
  EXPECT_LT(worst, 1e-9);
}

TEST(SimTiming, IntervalMeanGyroIsTheRollIncrementAndLagsHalfASample) {
  sim::Scenario s = ideal(5.0);
  s.rate_hz = 100.0;
  s.gyro.chain.rate_hz = 100.0;
  s.magnetometer.chain.rate_hz = 100.0;
  s.gyro.output = sim::GyroModel::Output::interval_mean;
  // A constant torque without friction: the rate grows linearly (10 rad/s^2), so the
  // mean over a sample interval is exactly the rate half a sample earlier.
  s.torque.spin.kind = sim::TorqueProfile::Kind::constant;
  s.torque.spin.mean_n_m = 0.01;
  s.body.friction_n_m_s = 0.0;
  s.body.initial_rate_rad_s = 5.0;
  const auto rows = run(s);
  ASSERT_EQ(rows.size(), 501u);
  const double T = 0.01;
  double worst_increment = 0.0, worst_lag = 0.0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const double increment = rows[i][Channel::roll_true] - rows[i - 1][Channel::roll_true];
    worst_increment =
        std::max(worst_increment, std::fabs(rows[i][Channel::gyro_x] * T - increment));
    const double half_back = 0.5 * (rows[i][Channel::rate_true] + rows[i - 1][Channel::rate_true]);
    worst_lag = std::max(worst_lag, std::fabs(rows[i][Channel::gyro_x] - half_back));
  }
  EXPECT_LT(worst_increment, 1e-7);  // the integration's own error is ~1e-9 rad per step
  EXPECT_LT(worst_lag, 1e-6);
  // The first sample's interval began before the run: the body spun on at its initial rate.
  EXPECT_NEAR(rows[0][Channel::gyro_x], 5.0, 1e-9);
  // And it is not the instantaneous rate: 10 rad/s^2 * 5 ms = 0.05 rad/s behind.
  EXPECT_NEAR(rows[300][Channel::rate_true] - rows[300][Channel::gyro_x], 0.05, 1e-6);
}

TEST(SimTiming, DigitalLowPassDelaysTheGyroByItsGroupDelay) {
  sim::Scenario s = ideal(5.0);
  s.rate_hz = 100.0;
  s.gyro.chain.rate_hz = 100.0;
  s.magnetometer.chain.rate_hz = 100.0;
  s.gyro.digital_lowpass_hz = 20.0;
  s.torque.spin.kind = sim::TorqueProfile::Kind::constant;
  s.torque.spin.mean_n_m = 0.01;
  s.body.friction_n_m_s = 0.0;
  s.body.initial_rate_rad_s = 5.0;
  const auto rows = run(s);
  const double a = 1.0 - std::exp(-2.0 * std::numbers::pi * 20.0 * 0.01);
  const double delay_s = (1.0 - a) / a * 0.01;  // 3.98 ms
  // On a ramp of 10 rad/s^2, after the start-up transient (a^n below 1e-12 after 1 s):
  double worst = 0.0;
  for (const auto& r : rows) {
    if (r.t_s < 1.0) continue;
    worst =
        std::max(worst, std::fabs(r[Channel::gyro_x] - (r[Channel::rate_true] - 10.0 * delay_s)));
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_NEAR(delay_s, 3.978e-3, 1e-6);
}

sim::Scenario bursty(double duration_s) {
  sim::Scenario s = test::load_scenario("paper-fig3-magnetometer.toml");
  s.duration_s = duration_s;
  s.host.enabled = true;
  s.host.read_interval_s = {0.02, 0.06};
  s.host.sample_read_s = 20e-6;
  return s;
}

TEST(SimTiming, HostStampsEverySampleOnArrivalAndKeepsItsInstant) {
  const sim::Scenario s = bursty(10.0);
  ASSERT_TRUE(s.writes_sample_time());
  const auto rows = run(s, 7);
  sim::Scenario plain = s;
  plain.host.enabled = false;
  const auto sampled = run(plain, 7);

  // The same samples, each device's on rows of its own, in each device's order.
  std::vector<io::LogRow> gyro, mag;
  for (const auto& r : rows) {
    ASSERT_NE(r.has(Channel::gyro_x), r.has(Channel::mag_y));
    (r.has(Channel::gyro_x) ? gyro : mag).push_back(r);
  }
  ASSERT_EQ(gyro.size(), sampled.size());
  ASSERT_EQ(mag.size(), sampled.size());
  for (std::size_t i = 0; i < sampled.size(); ++i) {
    ASSERT_EQ(gyro[i][Channel::t_true], sampled[i].t_s);
    ASSERT_EQ(gyro[i][Channel::gyro_x], sampled[i][Channel::gyro_x]);
    ASSERT_EQ(gyro[i][Channel::roll_true], sampled[i][Channel::roll_true]);
    ASSERT_EQ(mag[i][Channel::t_true], sampled[i].t_s);
    ASSERT_EQ(mag[i][Channel::mag_z], sampled[i][Channel::mag_z]);
  }

  // Arrival stamps: increasing, never before the sample, in bursts 20 us apart, with
  // gaps of the read interval; every sample was taken before its FIFO's read began.
  std::size_t short_steps = 0, gaps = 0;
  double worst_wait = 0.0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    EXPECT_GE(r.t_s - 20e-6, r[Channel::t_true] - 1e-12) << "row " << i;
    worst_wait = std::max(worst_wait, r.t_s - r[Channel::t_true]);
    if (i == 0) continue;
    const double step = r.t_s - rows[i - 1].t_s;
    ASSERT_GT(step, 0.0);
    if (std::fabs(step - 20e-6) < 1e-9) {
      ++short_steps;
    } else {
      // A new read 20-60 ms after the last began, less the last burst's length.
      EXPECT_GT(step, 0.02 - 0.0025) << "row " << i;
      EXPECT_LT(step, 0.06 + 1e-9) << "row " << i;
      ++gaps;
    }
  }
  EXPECT_EQ(short_steps + gaps + 1, rows.size());
  EXPECT_GT(gaps, 150u);  // 10 s / 40 ms reads
  EXPECT_GT(short_steps, 95 * rows.size() / 100);
  EXPECT_LT(worst_wait, 0.06 + 0.0025);
}

TEST(SimTiming, HostClockDriftAndOffsetApplyToStampsAndTrueInstants) {
  sim::Scenario s = bursty(20.0);
  s.host.clock_drift_ppm = 500.0;
  s.host.clock_offset_s = 3.0;
  s.magnetometer.chain.enabled = false;
  const auto rows = run(s, 3);
  ASSERT_EQ(rows.size(), 20001u);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const double t_sim = static_cast<double>(i) / 1000.0;
    ASSERT_NEAR(rows[i][Channel::t_true], 3.0 + t_sim * (1.0 + 500e-6), 1e-12);
    ASSERT_GE(rows[i].t_s, rows[i][Channel::t_true]);
  }
  // 20 s of sensor time last 20.01 s on the host's clock.
  EXPECT_NEAR(rows.back()[Channel::t_true] - rows.front()[Channel::t_true], 20.01, 1e-9);
}

TEST(SimTiming, ScenarioFileReadsTheTimingKeys) {
  const std::string path = ::testing::TempDir() + "/timing-scenario.toml";
  {
    FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs(
        "[simulation]\nduration_s = 1.0\nrate_hz = 100.0\n"
        "[gyro]\nrate_hz = 100.0\noutput = \"interval_mean\"\ndigital_lowpass_hz = 20.0\n"
        "[magnetometer]\nrate_hz = 75.0\nphase_s = 0.002\n"
        "[host]\nread_interval_s = [0.02, 0.25]\nsample_read_s = 5e-6\nclock_drift_ppm = -40.0\n",
        f);
    std::fclose(f);
  }
  sim::Scenario s;
  ASSERT_FALSE(config::load_scenario(path, s));
  EXPECT_EQ(s.gyro.output, sim::GyroModel::Output::interval_mean);
  EXPECT_EQ(s.gyro.digital_lowpass_hz, 20.0);
  EXPECT_EQ(s.magnetometer.chain.phase_s, 0.002);
  EXPECT_TRUE(s.host.enabled);
  EXPECT_EQ(s.host.read_interval_s[1], 0.25);
  EXPECT_EQ(s.host.sample_read_s, 5e-6);
  EXPECT_EQ(s.host.clock_drift_ppm, -40.0);
  EXPECT_TRUE(s.writes_sample_time());

  {
    FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("[simulation]\nduration_s = 1.0\n[magnetometer]\nrate_hz = 100.0\nphase_s = 0.02\n",
               f);
    std::fclose(f);
  }
  const auto e = config::load_scenario(path, s);
  ASSERT_TRUE(e);
  EXPECT_NE(e->message.find("magnetometer.phase_s"), std::string::npos) << e->message;
}

}  // namespace
}  // namespace spinroll
