// The firmware's C API (firmware/include/spinroll_fw.h), built for the host: configuration
// checks, the estimate over a simulated log against the truth and against the real-time
// core in double, the source bits and the saturation flag.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "estimation_helpers.hpp"
#include "spinroll/core/angle.hpp"
#include "spinroll_fw.h"

namespace spinroll {
namespace {

using io::Channel;

std::uint32_t stamp_us(double t_s) {
  return static_cast<std::uint32_t>(std::llround(t_s * 1e6));
}

TEST(FirmwareApi, ConfigurationHasNoPadding) {
  // Only 4-byte members, none padded: the same layout on the host and on the target.
  EXPECT_EQ(sizeof(spinroll_fw_config), 43u * 4u);
}

TEST(FirmwareApi, RejectsValuesOutOfTheirDomain) {
  spinroll_fw_config c;
  spinroll_fw_default_config(&c);
  spinroll_fw_t fw;
  EXPECT_EQ(spinroll_fw_init(&fw, &c), 0);
  auto bad = c;
  bad.gyro_sigma_rad_s = -1.0f;
  EXPECT_EQ(spinroll_fw_init(&fw, &bad), -1);
  bad = c;
  bad.mag_noise_sigma = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(spinroll_fw_init(&fw, &bad), -1);
  bad = c;
  bad.light_sensor_angle_rad[1] = bad.light_sensor_angle_rad[0];  // cannot resolve
  EXPECT_EQ(spinroll_fw_init(&fw, &bad), -1);
  bad = c;
  bad.initial_scale_error = -1.0f;
  EXPECT_EQ(spinroll_fw_init(&fw, &bad), -1);
  EXPECT_EQ(spinroll_fw_init(nullptr, &c), -1);
}

struct Run {
  double rms_rad{0};
  std::uint64_t mag_rows{0}, saturated_rows{0}, rows{0};
};

Run run_log(const std::vector<io::LogRow>& log, const spinroll_fw_config& c, double settle_s) {
  static spinroll_fw_t fw;
  EXPECT_EQ(spinroll_fw_init(&fw, &c), 0);
  std::vector<double> err;
  Run r;
  for (const auto& row : log) {
    const auto t = stamp_us(row.t_s);
    if (row.has(Channel::gyro_x))
      spinroll_fw_gyro(&fw, t, static_cast<float>(row[Channel::gyro_x]));
    if (row.has(Channel::mag_y) && row.has(Channel::mag_z))
      (void)spinroll_fw_mag(&fw, t, static_cast<float>(row[Channel::mag_y]),
                            static_cast<float>(row[Channel::mag_z]));
    if (!row.has(Channel::gyro_x)) continue;
    spinroll_fw_estimate e;
    spinroll_fw_get_estimate(&fw, &e);
    ++r.rows;
    if (e.sources & 1u) ++r.mag_rows;
    if (e.sources & 8u) ++r.saturated_rows;
    spinroll_fw_estimate again;
    spinroll_fw_get_estimate(&fw, &again);
    EXPECT_EQ(again.sources, 0u);  // the bits are of the time since the previous call
    if (row.t_s >= settle_s)
      err.push_back(wrap_pi(static_cast<double>(e.roll_rad) - row[Channel::roll_true]));
  }
  // Offset removed, as spinroll evaluate does.
  double mean = 0.0;
  for (double v : err) mean += v;
  mean /= static_cast<double>(err.size());
  double ss = 0.0;
  for (double v : err) ss += (v - mean) * (v - mean);
  r.rms_rad = std::sqrt(ss / static_cast<double>(err.size()));
  return r;
}

TEST(FirmwareApi, TracksTheRollOnTheMagnetometerScenario) {
  auto sc = test::load_scenario("paper-fig3-magnetometer.toml");
  sc.duration_s = 20.0;
  const auto log = test::simulate(sc, 1);
  spinroll_fw_config c;
  spinroll_fw_default_config(&c);
  c.gyro_sigma_rad_s = std::sqrt(1e-3f);
  c.optical_enabled = 0;
  const auto r = run_log(log, c, 10.0);
  EXPECT_EQ(r.rows, 20001u);
  EXPECT_GT(r.mag_rows, 19000u);
  // The desktop estimator reaches 0.036 deg on the whole scenario.
  EXPECT_LT(r.rms_rad * 180.0 / kPi<double>, 0.05);
}

TEST(FirmwareApi, FlagsTheSaturatedGyroAndKeepsTheRoll) {
  auto sc = test::load_scenario("gyro-saturation.toml");
  const auto log = test::simulate(sc, 5);
  spinroll_fw_config c;
  spinroll_fw_default_config(&c);
  c.gyro_sigma_rad_s = std::sqrt(5e-4f);
  c.gyro_dt_s = 5e-4f;
  c.optical_enabled = 0;
  const auto r = run_log(log, c, 10.0);
  EXPECT_GT(r.saturated_rows, 1000u);
  // Without the hold the roll is lost (test_saturation.cpp); with it the error stays small.
  EXPECT_LT(r.rms_rad * 180.0 / kPi<double>, 1.0);
}

}  // namespace
}  // namespace spinroll
