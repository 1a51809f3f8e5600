// Logs a host stamped on arrival, estimated at the instants their samples were taken: the
// estimator's input goes through the restamper (timing/restamp.hpp), each row keeps the
// log's stamp and the estimate the instant it used; a regular log passes untouched.
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstring>

#include "estimation_helpers.hpp"
#include "spinroll/timing/restamp.hpp"

namespace spinroll {
namespace {

using io::Channel;

double rms_deg(const std::vector<io::LogRow>& log, const std::vector<EstimateRow>& est) {
  return test::error_stats(test::roll_errors(log, est, 10.0)).rms_deg;
}

TEST(ArrivalStamps, HostStampedLogIsEstimatedAtTheRebuiltInstants) {
  const sim::Scenario s = test::load_scenario("timing/paper-host-arrival.toml");
  const auto log = test::simulate(s, s.seed);
  std::size_t gyro_rows = 0;
  for (const auto& r : log) gyro_rows += r.has(Channel::gyro_x) ? 1 : 0;

  EstimatorSettings off;
  off.timing.mode = timing::RestampMode::off;
  const auto stamped = test::run_estimator(log, off);
  const auto rebuilt = test::run_estimator(log);
  const double stamped_rms = rms_deg(log, stamped.est);
  const double rebuilt_rms = rms_deg(log, rebuilt.est);
  RecordProperty("stamps_as_instants_rms_deg", std::to_string(stamped_rms));
  RecordProperty("rebuilt_rms_deg", std::to_string(rebuilt_rms));
  // The arrival stamps are up to 60 ms late: the roll is lost with them, and within a tenth
  // of a degree with the rebuilt instants (the instants' own error, tens of microseconds at
  // 150 rad/s, is what is left above the 0.036 deg of exact stamps).
  EXPECT_GT(stamped_rms, 10.0);
  EXPECT_LT(rebuilt_rms, 0.1);

  ASSERT_TRUE(rebuilt.summary.restamp);
  EXPECT_TRUE((*rebuilt.summary.restamp)[timing::Sensor::gyro].restamped);
  EXPECT_TRUE((*rebuilt.summary.restamp)[timing::Sensor::magnetometer].restamped);
  EXPECT_FALSE(stamped.summary.restamp);

  // One estimate row per gyro row, each with the log's stamp and the instant used, which is
  // within a tenth of a millisecond of the true one.
  ASSERT_EQ(rebuilt.est.size(), gyro_rows);
  double worst_s = 0.0;
  for (std::size_t i = 0, j = 0; i < log.size(); ++i) {
    if (!log[i].has(Channel::gyro_x)) continue;
    const EstimateRow& e = rebuilt.est[j++];
    ASSERT_TRUE(e.retimed);
    double stamp = 0.0;
    const auto parsed = std::from_chars(e.t_text.data(), e.t_text.data() + e.t_text_size, stamp);
    ASSERT_EQ(parsed.ec, std::errc{});
    ASSERT_EQ(stamp, log[i].t_s) << "row " << i;
    if (log[i].t_s > 5.0) worst_s = std::max(worst_s, std::fabs(e.t_s - log[i][Channel::t_true]));
  }
  RecordProperty("worst_gyro_instant_error_ms", std::to_string(1e3 * worst_s));
  EXPECT_LT(worst_s, 1e-4);
}

TEST(ArrivalStamps, RegularLogPassesThroughUnchanged) {
  const sim::Scenario s = test::load_scenario("paper-fig3-magnetometer.toml");
  const auto log = test::simulate(s, s.seed);
  EstimatorSettings off;
  off.timing.mode = timing::RestampMode::off;
  const auto kept = test::run_estimator(log, off);
  const auto automatic = test::run_estimator(log);
  ASSERT_TRUE(automatic.summary.restamp);
  EXPECT_FALSE(automatic.summary.restamp->any_restamped());
  ASSERT_EQ(kept.est.size(), automatic.est.size());
  for (std::size_t i = 0; i < kept.est.size(); ++i) {
    const EstimateRow& a = kept.est[i];
    const EstimateRow& b = automatic.est[i];
    ASSERT_FALSE(b.retimed);
    ASSERT_EQ(a.t_s, b.t_s);
    ASSERT_EQ(a.roll_rad, b.roll_rad) << "row " << i;
    ASSERT_EQ(a.gyro_bias_rad_s, b.gyro_bias_rad_s) << "row " << i;
    ASSERT_EQ(a.roll_sigma_rad, b.roll_sigma_rad) << "row " << i;
  }
}

TEST(ArrivalStamps, AStreamThatStopsHoldsNoRowsBack) {
  // A bursty log whose magnetometer falls silent after 5 s: its last samples are given once
  // the log has gone on for the look-ahead, and the rows behind them with them.
  const sim::Scenario s = test::load_scenario("timing/paper-host-arrival.toml");
  auto log = test::simulate(s, s.seed);
  constexpr unsigned kMag =
      (1u << static_cast<unsigned>(Channel::mag_y)) | (1u << static_cast<unsigned>(Channel::mag_z));
  for (auto& r : log)
    if (r.t_s > 5.0) r.mask &= ~kMag;
  const timing::RestampSettings settings;
  timing::LogRestamper restamper(settings);
  timing::RestampedRow out;
  std::size_t pushed = 0, given = 0, most_held = 0;
  for (const auto& r : log) {
    restamper.push(r);
    ++pushed;
    while (restamper.pop(out)) ++given;
    most_held = std::max(most_held, pushed - given);
  }
  // Read every 20-60 ms, the look-ahead (5 s and 150 reads) is about 6 s of rows, the
  // detection window 2 s: never 15 s of rows held (without the release, every row after
  // the magnetometer's last sample would be).
  const double rows_per_s = static_cast<double>(log.size()) / (log.back().t_s - log.front().t_s);
  RecordProperty("most_seconds_held", std::to_string(static_cast<double>(most_held) / rows_per_s));
  EXPECT_LT(static_cast<double>(most_held), 15.0 * rows_per_s);
  EXPECT_GT(static_cast<double>(given), static_cast<double>(log.size()) - 15.0 * rows_per_s);
}

}  // namespace
}  // namespace spinroll
