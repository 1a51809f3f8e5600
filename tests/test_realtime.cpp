// The estimator's real-time part (realtime_estimator.hpp, the firmware's core) against the
// desktop estimator: in double, with the desktop's long-run parts configured away (fixed
// calibration, configured noise and delays, the resolver alone), the two run the same
// arithmetic and agree exactly; in float the roll stays within a small fraction of a degree.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "estimation_helpers.hpp"
#include "spinroll/estimation/realtime_estimator.hpp"
#include "spinroll/estimation/roll_estimator.hpp"

namespace spinroll {
namespace {

using io::Channel;

/// Desktop settings whose every value is configured: nothing is measured or refined.
EstimatorSettings configured_settings(double gyro_sigma, double mag_sigma, double light_sigma) {
  EstimatorSettings s;
  s.gyro.noise_sigma_rad_s = gyro_sigma;
  s.gyro.delay_s = 0.0;
  s.magnetometer.calibration = MagnetometerSettings::Calibration::fixed;
  s.magnetometer.noise_sigma = mag_sigma;
  s.magnetometer.delay_s = 0.0;
  s.magnetometer.refine_every_s = 0.0;
  s.optical.noise_sigma = light_sigma;
  s.optical.mode = OpticalSourceSettings::Mode::resolver;
  s.accelerometer.enabled = false;
  return s;
}

Tuning configured_tuning(const EstimatorSettings& s, double dt_s) {
  NoiseLevels none;
  none.gyro_dt_s = dt_s;
  return resolve_tuning(s, none);
}

/// The real-time settings that say what `s` and `t` say.
template <typename T>
RealtimeSettings<T> realtime_settings(const EstimatorSettings& s, const Tuning& t) {
  RealtimeSettings<T> r;
  r.filter.gyro_noise_psd = T(t.filter.gyro_noise_psd);
  r.filter.scale_rw_psd = T(t.filter.scale_rw_psd);
  r.filter.bias_rw_psd = T(t.filter.bias_rw_psd);
  r.filter.initial_roll_sigma_rad = T(t.filter.initial_roll_sigma_rad);
  r.filter.initial_scale_sigma = T(t.filter.initial_scale_sigma);
  r.filter.initial_bias_sigma_rad_s = T(t.filter.initial_bias_sigma_rad_s);
  r.initial_errors = {T(s.gyro.initial_scale_error), T(s.gyro.initial_bias_rad_s)};
  r.gyro_sigma_rad_s = T(t.gyro_sigma_rad_s);
  r.detect_saturation = s.gyro.detect_saturation;
  r.gyro_range_rad_s = T(s.gyro.range_rad_s.value_or(0.0));
  r.magnetometer = s.magnetometer.enabled;
  r.mag.noise_sigma = T(t.mag_sigma);
  r.mag.field_strength = T(t.mag_field_strength);
  r.mag.disturbance_fraction = T(s.magnetometer.disturbance_fraction);
  r.mag.min_field_fraction = T(s.magnetometer.min_field_fraction);
  r.optical = s.optical.enabled;
  using Mode = typename RealtimeSettings<T>::OpticalMode;
  switch (s.optical.mode) {
    case OpticalSourceSettings::Mode::automatic:
      r.optical_mode = Mode::automatic;
      break;
    case OpticalSourceSettings::Mode::events:
      r.optical_mode = Mode::events;
      break;
    case OpticalSourceSettings::Mode::resolver:
      r.optical_mode = Mode::resolver;
      break;
  }
  r.event_max_offset_rad = T(s.optical.max_offset_rad);
  for (int i = 0; i < 2; ++i) {
    r.light_sigma[i] = T(t.light_sigma[static_cast<std::size_t>(i)]);
    r.light_sensor_angle_rad[i] =
        T(s.geometry.light_sensor_angles_deg[static_cast<std::size_t>(i)] * kPi<double> / 180.0);
  }
  r.accelerometers = s.accelerometer.enabled;
  r.acc_radius_m = T(s.geometry.accelerometer_radius_m);
  r.acc_sigma_m_s2 = T(t.acc_sigma_m_s2);
  r.acc_delay_s = T(t.acc_delay_s);
  r.acc_range_m_s2 = T(s.accelerometer.range_m_s2.value_or(0.0));
  r.gate_sigma = T(s.gate.sigma);
  r.reacquire_after_s = T(s.gate.reacquire_after_s);
  return r;
}

template <typename T, typename Time>
void feed(RealtimeEstimator<T, Time>& rt, const io::LogRow& row, Time t) {
  if (row.has(Channel::gyro_x)) rt.gyro(t, T(row[Channel::gyro_x]));
  if (row.has(Channel::mag_y) && row.has(Channel::mag_z))
    (void)rt.magnetometer(t, T(row[Channel::mag_y]), T(row[Channel::mag_z]));
  // A sensor not sampled on the row is NaN.
  if (row.has(Channel::light_1) || row.has(Channel::light_2)) {
    const auto light = [&](Channel c) {
      return row.has(c) ? T(row[c]) : std::numeric_limits<T>::quiet_NaN();
    };
    (void)rt.light(t, light(Channel::light_1), light(Channel::light_2));
  }
  if (row.has(Channel::acc_y) && row.has(Channel::acc_z))
    (void)rt.accelerometer(t, T(row[Channel::acc_y]), T(row[Channel::acc_z]));
}

struct Comparison {
  std::size_t rows{0};
  std::uint64_t saturated_rows{0};
  std::uint64_t optical_rows{0};
  std::uint64_t accelerometer_rows{0};
  double max_roll_diff_rad{0};
};

/// Runs both over `log`; in double every estimate must be equal.
Comparison compare_double(const std::vector<io::LogRow>& log, const EstimatorSettings& s,
                          double dt_s) {
  const Tuning t = configured_tuning(s, dt_s);
  RollEstimator desktop(s, t);
  RealtimeEstimator<double, double> rt(realtime_settings<double>(s, t));
  Comparison c;
  EstimateRow out;
  for (const auto& row : log) {
    feed(rt, row, row.t_s);
    if (!estimate_row(desktop, row, out)) continue;
    const auto e = rt.estimate();
    const auto sources = rt.take_sources();
    ++c.rows;
    if (sources & kRealtimeGyroSaturated) ++c.saturated_rows;
    if (sources & kRealtimeOptical) ++c.optical_rows;
    if (sources & kRealtimeAccelerometer) ++c.accelerometer_rows;
    EXPECT_EQ(e.roll_rad, out.roll_rad) << "t " << row.t_s;
    EXPECT_EQ(e.roll_sigma_rad, out.roll_sigma_rad) << "t " << row.t_s;
    EXPECT_EQ(e.bias_rad_s, out.gyro_bias_rad_s) << "t " << row.t_s;
    EXPECT_EQ(e.scale_error, out.gyro_scale_error) << "t " << row.t_s;
    EXPECT_EQ(sources & 0x0f, out.sources & 0x0f) << "t " << row.t_s;
    if (e.roll_rad != out.roll_rad) break;  // one report is enough
  }
  return c;
}

TEST(RealtimeEstimator, EqualsTheDesktopEstimatorOnTheMagnetometerScenario) {
  auto sc = test::load_scenario("paper-fig3-magnetometer.toml");
  sc.duration_s = 20.0;
  const auto log = test::simulate(sc, 1);
  const auto c = compare_double(log, configured_settings(std::sqrt(1e-3), 0.01, 0.01), 1e-3);
  EXPECT_EQ(c.rows, 20001u);
}

TEST(RealtimeEstimator, EqualsTheDesktopEstimatorOnTheResolverScenario) {
  auto sc = test::load_scenario("paper-fig4-optical.toml");
  sc.duration_s = 20.0;
  const auto log = test::simulate(sc, 2);
  const auto c = compare_double(log, configured_settings(std::sqrt(1e-3), 0.01, 0.01), 1e-3);
  EXPECT_EQ(c.rows, 20001u);
}

TEST(RealtimeEstimator, EqualsTheDesktopEstimatorOnPulseEvents) {
  // A narrow source: one pulse per revolution, no sinusoid; the events alone.
  auto sc = test::load_scenario("paper-fig4-optical.toml");
  sc.duration_s = 20.0;
  sc.light.response = sim::LightModel::Response::pulse;
  const auto log = test::simulate(sc, 3);
  auto s = configured_settings(std::sqrt(1e-3), 0.01, 0.01);
  s.optical.mode = OpticalSourceSettings::Mode::events;
  const auto c = compare_double(log, s, 1e-3);
  EXPECT_EQ(c.rows, 20001u);
  EXPECT_GT(c.optical_rows, 900u);  // the events corrected the roll (about 480 per sensor)
}

TEST(RealtimeEstimator, EqualsTheDesktopEstimatorFromEventsToTheResolver) {
  // Automatic: the events until the resolver's trackers have settled, then the resolver.
  auto sc = test::load_scenario("paper-fig4-optical.toml");
  sc.duration_s = 20.0;
  const auto log = test::simulate(sc, 4);
  auto s = configured_settings(std::sqrt(1e-3), 0.01, 0.01);
  s.optical.mode = OpticalSourceSettings::Mode::automatic;
  const auto c = compare_double(log, s, 1e-3);
  EXPECT_EQ(c.rows, 20001u);
  EXPECT_GT(c.optical_rows, 10000u);
}

/// The magnetometer scenario at 60 rad/s with two accelerometers at 0.01 m, the axis
/// horizontal, 20 s of it.
sim::Scenario with_accelerometers(bool magnetometer) {
  sim::Scenario s = test::accelerometers_at(60.0, magnetometer);
  s.duration_s = 20.0;
  return s;
}

EstimatorSettings accelerometer_settings() {
  auto s = configured_settings(std::sqrt(1e-3), 0.01, 0.01);
  s.accelerometer.enabled = true;
  s.accelerometer.noise_sigma_m_s2 = 0.05;
  s.accelerometer.delay_s = 0.0;
  s.geometry.accelerometer_radius_m = 0.01;
  return s;
}

TEST(RealtimeEstimator, EqualsTheDesktopEstimatorWithAccelerometersAlone) {
  // Gravity is the zero: the gravity roll and the centripetal rate hold the filter.
  const auto log = test::simulate(with_accelerometers(false), 11);
  const auto c = compare_double(log, accelerometer_settings(), 1e-3);
  EXPECT_EQ(c.rows, 20001u);
  EXPECT_GT(c.accelerometer_rows, 10000u);
}

TEST(RealtimeEstimator, EqualsTheDesktopEstimatorWithAccelerometersAndMagnetometer) {
  // The accelerometers' zero aligned with the magnetometer's, then both correct the roll.
  const auto log = test::simulate(with_accelerometers(true), 12);
  const auto c = compare_double(log, accelerometer_settings(), 1e-3);
  EXPECT_EQ(c.rows, 20001u);
  EXPECT_GT(c.accelerometer_rows, 10000u);
}

TEST(RealtimeEstimator, EqualsTheDesktopEstimatorThroughAGyroSaturation) {
  auto sc = test::load_scenario("gyro-saturation.toml");
  const auto log = test::simulate(sc, 5);
  auto s = configured_settings(std::sqrt(5e-4), 0.01, 0.01);
  s.optical.enabled = false;  // the desktop measures the magnetometer's delay against it
  const auto c = compare_double(log, s, 5e-4);
  EXPECT_GT(c.saturated_rows, 1000u);  // the hold was exercised
}

TEST(RealtimeEstimator, FloatStaysWithTheDoubleRun) {
  auto sc = test::load_scenario("paper-fig3-magnetometer.toml");
  sc.duration_s = 20.0;
  const auto log = test::simulate(sc, 1);
  const auto s = configured_settings(std::sqrt(1e-3), 0.01, 0.01);
  const Tuning t = configured_tuning(s, 1e-3);
  RealtimeEstimator<double, double> rd(realtime_settings<double>(s, t));
  RealtimeEstimator<float, MicrosecondStamp> rf(realtime_settings<float>(s, t));
  double max_diff = 0.0;
  for (const auto& row : log) {
    feed(rd, row, row.t_s);
    feed(rf, row, MicrosecondStamp{static_cast<std::uint32_t>(std::lround(row.t_s * 1e6))});
    if (!row.has(Channel::gyro_x) || row.t_s < 2.0) continue;
    const double d = wrap_pi(static_cast<double>(rf.estimate().roll_rad) - rd.estimate().roll_rad);
    max_diff = std::max(max_diff, std::fabs(d));
  }
  // Float's resolution of the roll is 2e-7 rad; the filter's own error is 6e-4 rad.
  EXPECT_LT(max_diff, 1e-4);
  RecordProperty("max_roll_difference_rad", std::to_string(max_diff));
}

TEST(MicrosecondStamp, ElapsedAcrossTheWrapAround) {
  EXPECT_FLOAT_EQ(elapsed_s<float>(MicrosecondStamp{500}, MicrosecondStamp{0xFFFFFFFFu - 499}),
                  1e-3f);
  EXPECT_FLOAT_EQ(elapsed_s<float>(MicrosecondStamp{2000}, MicrosecondStamp{1000}), 1e-3f);
}

}  // namespace
}  // namespace spinroll

namespace spinroll {
namespace {

template <typename T>
void expect_whole_turns_exact() {
  // Integral values across the whole range: the two-half conversion is the direct one.
  for (const double v : {0.0, 1.0, -1.0, 42.0, -12345.0, 2147483647.0, 2147483648.0, -2147483648.0,
                         -2147483649.0, 6442450944.0, 1099511627776.0, -3.0e17, 4.0e18, -4.6e18}) {
    const T t = std::round(static_cast<T>(v));
    EXPECT_EQ(UnwrappedAngle<T>::whole_turns(t), static_cast<std::int64_t>(t)) << v;
  }
}

TEST(UnwrappedAngle, WholeTurnsEqualTheDirectConversion) {
  expect_whole_turns_exact<float>();
  expect_whole_turns_exact<double>();
}

}  // namespace
}  // namespace spinroll
