// Sample instants rebuilt from host arrival stamps, against the simulator's true instants
// (the truth column t_true), and regular logs left as they are.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "estimation_helpers.hpp"
#include "spinroll/sim/simulator.hpp"
#include "spinroll/timing/restamp.hpp"

namespace spinroll {
namespace {

using io::Channel;
using timing::Sensor;

struct Restamped {
  std::vector<timing::RestampedRow> rows;
  timing::RestampResult result;
  std::size_t most_held{0};  // rows pushed and not yet given, at most
};

Restamped restamp(const sim::Scenario& s, const timing::RestampSettings& settings,
                  std::uint64_t seed = 1) {
  EXPECT_FALSE(s.validate());
  EXPECT_FALSE(settings.validate());
  sim::Simulator sim(s, seed);
  timing::LogRestamper restamper(settings);
  Restamped out;
  io::LogRow row;
  timing::RestampedRow r;
  std::size_t pushed = 0;
  while (sim.next(row)) {
    restamper.push(row);
    ++pushed;
    while (restamper.pop(r)) out.rows.push_back(r);
    out.most_held = std::max(out.most_held, pushed - out.rows.size());
  }
  restamper.finish();
  while (restamper.pop(r)) out.rows.push_back(r);
  EXPECT_EQ(out.rows.size(), pushed);
  out.result = restamper.result();
  return out;
}

/// The largest |t_sample - t_true| of a sensor's rows, from `from_s` on.
double worst_error(const Restamped& r, Sensor s, double from_s = 0.0) {
  double worst = 0.0;
  for (const auto& row : r.rows) {
    if (!row.has(s) || row.row.t_s < from_s) continue;
    worst = std::max(worst, std::fabs(row.t_sample(s) - row.row[Channel::t_true]));
  }
  return worst;
}

TEST(Restamp, BurstyPaperLogInstantsWithinATenthOfAMillisecond) {
  sim::Scenario s = test::load_scenario("timing/paper-host-arrival.toml");
  s.duration_s = 30.0;
  s.host.clock_drift_ppm = 80.0;  // the host's clock runs 80 ppm fast
  const Restamped r = restamp(s, timing::RestampSettings{});
  for (const Sensor sensor : {Sensor::gyro, Sensor::magnetometer}) {
    const auto& rep = r.result[sensor];
    SCOPED_TRACE(std::string(timing::sensor_name(sensor)));
    EXPECT_TRUE(rep.bursty);
    EXPECT_TRUE(rep.restamped);
    EXPECT_FALSE(rep.rate_given);
    EXPECT_EQ(rep.samples, 30001u);
    EXPECT_GT(rep.short_fraction, 0.9);
    EXPECT_GT(rep.long_fraction, 0.01);
    // 1 kHz on the sensors' clock is 1000 / (1 + 80e-6) per host second.
    EXPECT_NEAR(rep.nominal_rate_hz, 1000.0 / (1.0 + 80e-6), 0.005);
    // The stamps were up to a read interval (60 ms) late.
    EXPECT_GT(rep.largest_correction_s, 0.04);
    EXPECT_LT(rep.largest_correction_s, 0.065);
    const double err = worst_error(r, sensor);
    EXPECT_LT(err, 1e-4);
    RecordProperty(std::string(timing::sensor_name(sensor)) + "_worst_error_s",
                   std::to_string(err));
  }
  EXPECT_TRUE(r.result.any_restamped());
  EXPECT_FALSE(r.result[Sensor::accelerometer].restamped);
  // Bounded look-ahead: 150 reads (at most 9 s) of two 1 kHz streams, not the whole log.
  EXPECT_LT(r.most_held, 2 * 9200u);
  // The rows come out in their order with their stamps.
  for (std::size_t i = 1; i < r.rows.size(); ++i)
    ASSERT_GT(r.rows[i].row.t_s, r.rows[i - 1].row.t_s);
}

TEST(Restamp, ConsumerImuLogWithLongGaps) {
  // 100 Hz gyro and accelerometer, 75 Hz magnetometer, read every 20-250 ms, the host's
  // clock 30 ppm fast: fewer samples per second that waited little than at 1 kHz.
  const sim::Scenario s = test::load_scenario("consumer-imu-hand.toml");
  const Restamped r = restamp(s, timing::RestampSettings{});
  for (const Sensor sensor : {Sensor::gyro, Sensor::accelerometer, Sensor::magnetometer}) {
    const auto& rep = r.result[sensor];
    SCOPED_TRACE(std::string(timing::sensor_name(sensor)));
    EXPECT_TRUE(rep.bursty);
    EXPECT_TRUE(rep.restamped);
    const double rate = sensor == Sensor::magnetometer ? 75.0 : 100.0;
    EXPECT_NEAR(rep.nominal_rate_hz, rate / (1.0 + 30e-6), 1e-3);
    EXPECT_GT(rep.largest_correction_s, 0.2);
    const double err = worst_error(r, sensor);
    RecordProperty(std::string(timing::sensor_name(sensor)) + "_worst_error_s",
                   std::to_string(err));
    // Measured: 0.30 ms (gyro, accelerometer), 0.40 ms (magnetometer); a tenth of a
    // millisecond needs more reads per second than 4-50 (the paper log above, read 17-50
    // times a second at 1 kHz, gets 0.05 ms).
    EXPECT_LT(err, 0.5e-3);
  }
}

TEST(Restamp, RegularLogLeftUntouchedInAutoMode) {
  sim::Scenario s = test::load_scenario("paper-fig3-magnetometer.toml");
  s.duration_s = 10.0;
  s.timestamp_jitter_s = 1e-5;  // stamps with a little noise are still regular
  s.write_sample_time = true;
  const Restamped r = restamp(s, timing::RestampSettings{});
  for (const Sensor sensor : {Sensor::gyro, Sensor::magnetometer}) {
    const auto& rep = r.result[sensor];
    EXPECT_FALSE(rep.bursty);
    EXPECT_FALSE(rep.restamped);
    EXPECT_EQ(rep.short_fraction, 0.0);
    EXPECT_EQ(rep.largest_correction_s, 0.0);
    EXPECT_NEAR(rep.nominal_rate_hz, 1000.0, 0.01);
  }
  for (const auto& row : r.rows) {
    ASSERT_EQ(row.t_sample(Sensor::gyro), row.row.t_s);
    ASSERT_EQ(row.t_sample(Sensor::magnetometer), row.row.t_s);
  }
  EXPECT_FALSE(r.result.any_restamped());
}

TEST(Restamp, OffKeepsTheStampsOnForcesTheEnvelope) {
  sim::Scenario s = test::load_scenario("timing/paper-host-arrival.toml");
  s.duration_s = 10.0;
  timing::RestampSettings off;
  off.mode = timing::RestampMode::off;
  const Restamped kept = restamp(s, off);
  EXPECT_TRUE(kept.result[Sensor::gyro].bursty);  // detected, and left alone
  EXPECT_FALSE(kept.result[Sensor::gyro].restamped);
  for (const auto& row : kept.rows) {
    if (row.has(Sensor::gyro)) {
      ASSERT_EQ(row.t_sample(Sensor::gyro), row.row.t_s);
    }
  }

  // "on" on a regular log: the envelope of regular stamps is the stamps themselves.
  sim::Scenario regular = test::load_scenario("paper-fig3-magnetometer.toml");
  regular.duration_s = 10.0;
  regular.write_sample_time = true;
  timing::RestampSettings on;
  on.mode = timing::RestampMode::on;
  const Restamped forced = restamp(regular, on);
  EXPECT_TRUE(forced.result[Sensor::gyro].restamped);
  EXPECT_FALSE(forced.result[Sensor::gyro].bursty);
  EXPECT_LT(worst_error(forced, Sensor::gyro), 1e-9);
}

TEST(Restamp, GivenNominalRateFixesTheSlope) {
  sim::Scenario s = test::load_scenario("timing/paper-host-arrival.toml");
  s.duration_s = 20.0;
  timing::RestampSettings settings;
  settings.nominal_rate_hz[static_cast<std::size_t>(Sensor::gyro)] = 1000.0;
  const Restamped r = restamp(s, settings);
  EXPECT_TRUE(r.result[Sensor::gyro].rate_given);
  EXPECT_EQ(r.result[Sensor::gyro].nominal_rate_hz, 1000.0);
  EXPECT_LT(worst_error(r, Sensor::gyro), 1e-4);
  EXPECT_FALSE(r.result[Sensor::magnetometer].rate_given);
  EXPECT_LT(worst_error(r, Sensor::magnetometer), 1e-4);
}

TEST(Restamp, StreamOfArrivalPairs) {
  // A 100 Hz sensor on a host clock 200 ppm slow, read every 30-110 ms, 50 us a sample.
  const double T = 0.01 * (1.0 - 200e-6);
  timing::StreamRestamper stream(timing::RestampSettings{}, Sensor::magnetometer);
  std::vector<double> truth, given;
  double read = 0.05;
  std::size_t n = 0;
  std::uint64_t lcg = 12345;
  const auto uniform = [&lcg] {
    lcg = lcg * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(lcg >> 11) * 0x1.0p-53;
  };
  while (read < 120.0) {
    double clock = read;
    while (0.7 + static_cast<double>(n) * T <= read) {
      truth.push_back(0.7 + static_cast<double>(n) * T);
      clock += 50e-6;
      stream.push(clock);
      ++n;
    }
    double t = 0.0;
    while (stream.pop(t)) given.push_back(t);
    read += 0.03 + 0.08 * uniform();
  }
  stream.finish();
  double t = 0.0;
  while (stream.pop(t)) given.push_back(t);
  ASSERT_EQ(given.size(), truth.size());
  double worst = 0.0, sum2 = 0.0;
  for (std::size_t i = 0; i < given.size(); ++i) {
    const double e = std::fabs(given[i] - truth[i]);
    worst = std::max(worst, e);
    sum2 += e * e;
  }
  const double rms = std::sqrt(sum2 / static_cast<double>(given.size()));
  RecordProperty("worst_error_s", std::to_string(worst));
  RecordProperty("rms_error_s", std::to_string(rms));
  EXPECT_TRUE(stream.report().bursty);
  EXPECT_NEAR(stream.report().nominal_rate_hz, 1.0 / T, 1e-3);
  // Measured: worst 0.31 ms, rms 0.08 ms (9-33 reads per second of a 100 Hz stream).
  EXPECT_LT(worst, 0.4e-3);
  EXPECT_LT(rms, 0.1e-3);
}

TEST(Restamp, SettingsValidateAndModeNames) {
  timing::RestampSettings s;
  EXPECT_FALSE(s.validate());
  s.nominal_rate_hz[static_cast<std::size_t>(Sensor::magnetometer)] = -75.0;
  ASSERT_TRUE(s.validate());
  EXPECT_NE(s.validate()->find("magnetometer"), std::string::npos);
  s = {};
  s.lookahead_s = 0.0;
  EXPECT_TRUE(s.validate());
  EXPECT_EQ(timing::restamp_mode_from_name("auto"), timing::RestampMode::automatic);
  EXPECT_EQ(timing::restamp_mode_from_name("on"), timing::RestampMode::on);
  EXPECT_EQ(timing::restamp_mode_from_name("off"), timing::RestampMode::off);
  EXPECT_FALSE(timing::restamp_mode_from_name("yes"));
  EXPECT_EQ(timing::restamp_mode_name(timing::RestampMode::automatic), "auto");
}

}  // namespace
}  // namespace spinroll
