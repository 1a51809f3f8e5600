// Values with units (datasheet units in scenario and configuration files) and the other
// names of keys.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <variant>

#include "spinroll/config/estimator_config.hpp"
#include "spinroll/config/scenario_file.hpp"
#include "spinroll/estimation/roll_estimator.hpp"
#include "spinroll/estimation/settings.hpp"
#include "spinroll/io/units.hpp"
#include "spinroll/report/report.hpp"
#include "spinroll/sim/scenario.hpp"

namespace spinroll {
namespace {

constexpr double kPi = std::numbers::pi;

double to(std::string_view text, std::string_view unit) {
  auto v = io::units::convert(text, unit);
  if (const auto* m = std::get_if<std::string>(&v)) ADD_FAILURE() << text << ": " << *m;
  return std::holds_alternative<double>(v) ? std::get<double>(v) : std::nan("");
}

std::string problem(std::string_view text, std::string_view unit) {
  auto v = io::units::convert(text, unit);
  return std::holds_alternative<std::string>(v) ? std::get<std::string>(v) : std::string();
}

std::string write(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  FILE* f = std::fopen(path.c_str(), "w");
  EXPECT_NE(f, nullptr);
  std::fputs(text.c_str(), f);
  std::fclose(f);
  return path;
}

TEST(Units, DatasheetUnitsConvertToSi) {
  // Angle random walk: 1 deg/sqrt(h) = (pi/180) rad / sqrt(3600 s) = pi/180/60 rad/s/sqrt(Hz).
  EXPECT_DOUBLE_EQ(to("1 deg/sqrt(h)", "rad/s/sqrt(Hz)"), kPi / 180.0 / 60.0);
  EXPECT_DOUBLE_EQ(to("0.15 deg/sqrt(h)", "rad/s/sqrt(Hz)"), 0.15 * kPi / 180.0 / 60.0);
  EXPECT_DOUBLE_EQ(to("1 deg/h/sqrt(Hz)", "rad/s/sqrt(Hz)"), kPi / 180.0 / 3600.0);
  EXPECT_DOUBLE_EQ(to("5 mdps/sqrt(Hz)", "rad/s/sqrt(Hz)"), 5e-3 * kPi / 180.0);
  // Rates.
  EXPECT_DOUBLE_EQ(to("1 deg/h", "rad/s"), kPi / 180.0 / 3600.0);
  EXPECT_DOUBLE_EQ(to("0.5 deg/s", "rad/s"), 0.5 * kPi / 180.0);
  EXPECT_DOUBLE_EQ(to("60 rpm", "rad/s"), 2.0 * kPi);
  EXPECT_DOUBLE_EQ(to("2 rad/s", "rad/s"), 2.0);
  // Rate random walk: 1 deg/h/sqrt(h) = pi/180/3600/60 rad/s/sqrt(s).
  EXPECT_DOUBLE_EQ(to("1 deg/h/sqrt(h)", "rad/s/sqrt(s)"), kPi / 180.0 / 3600.0 / 60.0);
  EXPECT_DOUBLE_EQ(to("1 deg/s^2/sqrt(Hz)", "rad/s/sqrt(s)"), kPi / 180.0);
  // Ratios and their temperature coefficients.
  EXPECT_DOUBLE_EQ(to("500 ppm", "1"), 500e-6);
  EXPECT_DOUBLE_EQ(to("-2 %", "1"), -0.02);
  EXPECT_DOUBLE_EQ(to("0.001 %", "ppm"), 10.0);
  EXPECT_DOUBLE_EQ(to("100 ppm/K", "1/K"), 1e-4);
  EXPECT_DOUBLE_EQ(to("0.01 %/degC", "1/K"), 1e-4);
  EXPECT_DOUBLE_EQ(to("60 ppm/sqrt(h)", "1/sqrt(s)"), 1e-6);
  // Bias temperature coefficient and g-sensitivity.
  EXPECT_DOUBLE_EQ(to("0.01 deg/s/K", "rad/s/K"), 0.01 * kPi / 180.0);
  EXPECT_DOUBLE_EQ(to("1 deg/s/g", "rad/s/(m/s^2)"), kPi / 180.0 / 9.80665);
  EXPECT_DOUBLE_EQ(to("36 deg/h/g", "rad/s/(m/s^2)"), 0.01 * kPi / 180.0 / 9.80665);
  // Accelerations and temperatures (affine).
  EXPECT_DOUBLE_EQ(to("2 g", "m/s^2"), 2.0 * 9.80665);
  EXPECT_DOUBLE_EQ(to("50 mg", "m/s^2"), 0.05 * 9.80665);
  EXPECT_NEAR(to("300 K", "degC"), 26.85, 1e-12);
  EXPECT_NEAR(to("25 degC", "K"), 298.15, 1e-12);
  // Angles, with or without a space, and spaces around.
  EXPECT_DOUBLE_EQ(to("  90deg ", "rad"), kPi / 2.0);
  EXPECT_DOUBLE_EQ(to("1e3 mrad", "rad"), 1.0);
}

TEST(Units, ProblemsAreNamed) {
  EXPECT_NE(problem("3 deg/sqrt(h)", "rad/s").find("a rate noise density"), std::string::npos)
      << problem("3 deg/sqrt(h)", "rad/s");
  EXPECT_NE(problem("3 deg/sqrt(h)", "rad/s").find("the key takes an angular rate"),
            std::string::npos);
  EXPECT_NE(problem("3 dg/s", "rad/s").find("unknown unit 'dg/s'"), std::string::npos);
  EXPECT_NE(problem("3 dg/s", "rad/s").find("deg/h"), std::string::npos);  // what it takes
  EXPECT_NE(problem("3", "rad/s").find("has no unit"), std::string::npos);
  EXPECT_NE(problem("fast", "rad/s").find("not a number with a unit"), std::string::npos);
  EXPECT_NE(problem("inf deg/s", "rad/s").find("not a finite number"), std::string::npos);
  // The text is quoted shortened: a long value does not make a long message.
  const std::string digits(5000, '1');
  EXPECT_LT(problem(digits + " dg/s", "rad/s").size(), 400u) << problem(digits + " dg/s", "rad/s");
  EXPECT_LT(problem(digits + " deg", "rad/s").size(), 400u);
  EXPECT_LT(problem(digits + "x", "rad/s").size(), 400u);
  // Every dimension's base unit is its first, with scale 1.
  for (const auto& u : io::units::table()) {
    const io::units::Unit* base = nullptr;
    for (const auto& v : io::units::table())
      if (v.dimension == u.dimension) {
        base = &v;
        break;
      }
    ASSERT_NE(base, nullptr);
    EXPECT_EQ(base->scale, 1.0) << base->symbol;
    EXPECT_EQ(base->offset, 0.0) << base->symbol;
    EXPECT_EQ(io::units::find(u.symbol), &u) << u.symbol << " is listed twice";
  }
}

TEST(ScenarioUnits, DatasheetValuesBecomeTheSiKeys) {
  const std::string path = write("datasheet-gyro.toml",
                                 "[gyro]\n"
                                 "rate_hz = 400.0\n"
                                 "arw = \"0.15 deg/sqrt(h)\"\n"
                                 "bias_instability = \"3 deg/h\"\n"
                                 "bias = \"0.5 deg/s\"\n"
                                 "scale_error = \"500 ppm\"\n"
                                 "rate_random_walk = \"2 deg/h/sqrt(h)\"\n"
                                 "range_rad_s = \"2000 deg/s\"\n"
                                 "g_sensitivity = [\"0.1 deg/s/g\", 0.0, \"0.05 deg/s/g\"]\n"
                                 "[body]\n"
                                 "initial_rate_rad_s = \"1500 rpm\"\n");
  sim::Scenario s;
  const auto e = config::load_scenario(path, s);
  ASSERT_FALSE(e) << e->to_string();
  constexpr double kDeg = kPi / 180.0;
  EXPECT_DOUBLE_EQ(s.gyro.noise_sigma_rad_s, 0.15 * kDeg / 60.0 * std::sqrt(400.0));
  EXPECT_DOUBLE_EQ(s.gyro.bias_instability_rad_s, 3.0 * kDeg / 3600.0);
  EXPECT_DOUBLE_EQ(s.gyro.bias_rad_s, 0.5 * kDeg);
  EXPECT_DOUBLE_EQ(s.gyro.scale_error, 500e-6);
  EXPECT_DOUBLE_EQ(s.gyro.rate_random_walk, 2.0 * kDeg / 3600.0 / 60.0);
  EXPECT_DOUBLE_EQ(s.gyro.chain.range, 2000.0 * kDeg);
  EXPECT_DOUBLE_EQ(s.gyro.g_sensitivity_rad_s_per_m_s2[0], 0.1 * kDeg / 9.80665);
  EXPECT_EQ(s.gyro.g_sensitivity_rad_s_per_m_s2[1], 0.0);
  EXPECT_DOUBLE_EQ(s.gyro.g_sensitivity_rad_s_per_m_s2[2], 0.05 * kDeg / 9.80665);
  EXPECT_DOUBLE_EQ(s.body.initial_rate_rad_s, 1500.0 * 2.0 * kPi / 60.0);
}

TEST(ScenarioUnits, OldAndNewNamesReadTheSame) {
  const std::string old_names = write("old-names.toml",
                                      "[gyro]\nrange = 30.0\nlsb = 0.001\nrate_random_walk = 1e-4\n"
                                      "noise_variance = 0.001\n"
                                      "[accelerometer]\nrange = 160.0\nlsb = 0.01\n");
  const std::string new_names =
      write("new-names.toml",
            "[gyro]\nrange_rad_s = 30.0\nlsb_rad_s = 0.001\nbias_rw_rad_s_sqrt_s = 1e-4\n"
            "noise_variance_rad2_s2 = 0.001\n"
            "[accelerometer]\nrange_m_s2 = 160.0\nlsb_m_s2 = 0.01\n");
  sim::Scenario a, b;
  ASSERT_FALSE(config::load_scenario(old_names, a));
  ASSERT_FALSE(config::load_scenario(new_names, b));
  EXPECT_EQ(a.gyro.chain.range, 30.0);
  EXPECT_EQ(a.gyro.chain.range, b.gyro.chain.range);
  EXPECT_EQ(a.gyro.chain.lsb, b.gyro.chain.lsb);
  EXPECT_EQ(a.gyro.rate_random_walk, 1e-4);
  EXPECT_EQ(a.gyro.rate_random_walk, b.gyro.rate_random_walk);
  EXPECT_EQ(a.gyro.noise_sigma_rad_s, b.gyro.noise_sigma_rad_s);
  EXPECT_EQ(a.accelerometer.chain.range, 160.0);
  EXPECT_EQ(a.accelerometer.chain.range, b.accelerometer.chain.range);
  EXPECT_EQ(a.accelerometer.chain.lsb, b.accelerometer.chain.lsb);
}

TEST(ScenarioUnits, ErrorsNameTheFileTheKeyAndTheProblem) {
  struct Case {
    const char* text;
    std::size_t line;
    std::size_t column;
    const char* words;
  };
  const Case cases[] = {
      {"[gyro]\nrange = 30.0\nrange_rad_s = 30.0\n", 2, 9,
       "'gyro.range' and 'gyro.range_rad_s' are two names of one key"},
      {"[gyro]\nbias_rad_s = \"3 deg/sqrt(h)\"\n", 2, 14,
       "'gyro.bias_rad_s': 'deg/sqrt(h)' is a rate noise density"},
      {"[gyro]\nbias_rad_s = \"3 dg/h\"\n", 2, 14, "unknown unit 'dg/h'"},
      {"[gyro]\narw = 0.002\n", 2, 7, "'gyro.arw' takes a value with its unit"},
      {"[gyro]\nscale_error = \"2000 %\"\n", 2, 15,
       "'gyro.scale_error' = 20 ('2000 %') is out of range"},
      {"[gyro]\ng_sensitivity = [0.0, 0.001, 0.0]\n", 2, 23,
       "'gyro.g_sensitivity' takes a value with its unit"},
      {"[temperature]\nstart_degc = \"20 deg\"\n", 2, 14,
       "'deg' is an angle, the key takes a temperature"},
  };
  for (const Case& c : cases) {
    const std::string path = write("unit-error.toml", c.text);
    sim::Scenario s;
    const auto e = config::load_scenario(path, s);
    ASSERT_TRUE(e) << c.text;
    EXPECT_EQ(e->kind, io::Error::Kind::data);
    EXPECT_EQ(e->file, path);
    EXPECT_EQ(e->line, c.line) << e->to_string();
    EXPECT_EQ(e->column, c.column) << e->to_string();
    EXPECT_NE(e->message.find(c.words), std::string::npos) << e->to_string();
  }
}

TEST(ScenarioUnits, LongTextInTheFileMakesNoLongMessage) {
  // Whatever the file holds is quoted shortened: an error message stays a line.
  const std::string digits(5000, '1');
  const std::string texts[] = {
      "[gyro]\nscale_error = \"" + digits + " %\"\n",    // out of range, with its text
      "[gyro]\nbias_rad_s = \"" + digits + " dg/h\"\n",  // an unknown unit
      "[gyro]\n" + std::string(5000, 'k') + " = 1.0\n",  // an unknown key
  };
  for (const std::string& text : texts) {
    const std::string path = write("long-text.toml", text);
    sim::Scenario s;
    const auto e = config::load_scenario(path, s);
    ASSERT_TRUE(e) << text.substr(0, 40);
    EXPECT_EQ(e->kind, io::Error::Kind::data);
    EXPECT_EQ(e->line, 2u);
    EXPECT_LT(e->message.size(), 400u) << e->message.substr(0, 400);
  }
}

TEST(ConfigUnits, OneVocabularyWithTheScenario) {
  const std::string path = write("datasheet-config.toml",
                                 "[gyro]\n"
                                 "noise_sigma_rad_s = \"0.2 deg/s\"\n"
                                 "rate_random_walk = \"1 deg/h/sqrt(h)\"\n"
                                 "scale_rw = \"1 ppm/sqrt(s)\"\n"
                                 "initial_bias_rad_s = \"-1 deg/s\"\n"
                                 "initial_scale_sigma = \"5 %\"\n"
                                 "range = \"2000 dps\"\n"
                                 "[accelerometer]\n"
                                 "range_m_s2 = \"16 g\"\n");
  EstimatorSettings s;
  const auto e = config::load_estimator_config(path, s);
  ASSERT_FALSE(e) << e->to_string();
  constexpr double kDeg = kPi / 180.0;
  ASSERT_TRUE(s.gyro.noise_sigma_rad_s);
  EXPECT_DOUBLE_EQ(*s.gyro.noise_sigma_rad_s, 0.2 * kDeg);
  EXPECT_DOUBLE_EQ(s.gyro.bias_rw_rad_s, kDeg / 3600.0 / 60.0);
  EXPECT_DOUBLE_EQ(s.gyro.scale_rw, 1e-6);
  EXPECT_DOUBLE_EQ(s.gyro.initial_bias_rad_s, -kDeg);
  EXPECT_DOUBLE_EQ(s.gyro.initial_scale_sigma, 0.05);
  ASSERT_TRUE(s.gyro.range_rad_s);
  EXPECT_DOUBLE_EQ(*s.gyro.range_rad_s, 2000.0 * kDeg);
  ASSERT_TRUE(s.accelerometer.range_m_s2);
  EXPECT_DOUBLE_EQ(*s.accelerometer.range_m_s2, 16.0 * 9.80665);

  // The first names keep working and mean the same; two names of one key are an error.
  EstimatorSettings a, b;
  ASSERT_FALSE(config::load_estimator_config(
      write("old.toml", "[gyro]\nbias_rw_rad_s = 2e-5\nscale_rw = 3e-6\nsaturated_rate_rw = 0.5\n"),
      a));
  ASSERT_FALSE(config::load_estimator_config(
      write("new.toml",
            "[gyro]\nbias_rw_rad_s_sqrt_s = 2e-5\nscale_rw_per_sqrt_s = 3e-6\n"
            "saturated_rate_rw_rad_s_sqrt_s = 0.5\n"),
      b));
  EXPECT_EQ(a.gyro.bias_rw_rad_s, 2e-5);
  EXPECT_EQ(a.gyro.bias_rw_rad_s, b.gyro.bias_rw_rad_s);
  EXPECT_EQ(a.gyro.scale_rw, b.gyro.scale_rw);
  EXPECT_EQ(a.gyro.saturated_rate_rw, b.gyro.saturated_rate_rw);
  const std::string both =
      write("both.toml", "[gyro]\nbias_rw_rad_s_sqrt_s = 2e-5\nbias_rw_rad_s = 2e-5\n");
  const auto err = config::load_estimator_config(both, a);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->line, 3u);
  EXPECT_NE(err->message.find("'gyro.bias_rw_rad_s' and 'gyro.bias_rw_rad_s_sqrt_s'"),
            std::string::npos)
      << err->to_string();
  // A range error names the key as the file writes it.
  const auto range =
      config::load_estimator_config(write("range.toml", "[gyro]\nscale_rw = 20.0\n"), a);
  ASSERT_TRUE(range);
  EXPECT_NE(range->message.find("'gyro.scale_rw' = 20 is out of range"), std::string::npos)
      << range->to_string();
}

TEST(ConfigUnits, AnAngleRandomWalkSetsTheGyroNoiseAtTheLogsInterval) {
  EstimatorSettings s;
  const auto e =
      config::load_estimator_config(write("arw.toml", "[gyro]\narw = \"0.15 deg/sqrt(h)\"\n"), s);
  ASSERT_FALSE(e) << e->to_string();
  const double n = 0.15 * kPi / 180.0 / 60.0;
  ASSERT_TRUE(s.gyro.arw_rad_s_sqrt_hz);
  EXPECT_DOUBLE_EQ(*s.gyro.arw_rad_s_sqrt_hz, n);
  NoiseLevels measured;
  measured.gyro_dt_s = 0.0025;      // 400 Hz
  measured.gyro_sigma_rad_s = 1.0;  // the configured noise wins
  const Tuning t = resolve_tuning(s, measured);
  EXPECT_DOUBLE_EQ(t.gyro_sigma_rad_s, n / std::sqrt(0.0025));
  EXPECT_EQ(t.gyro_sigma_source, TuningSource::configured);
  EXPECT_NEAR(t.filter.gyro_noise_psd, n * n, 1e-12 * n * n);

  // The report's effective configuration gives it back, with the sigma as a comment.
  const std::string toml = report::settings_toml(report::effective_settings(s, t));
  EstimatorSettings back;
  ASSERT_FALSE(config::load_estimator_config(write("arw-back.toml", toml), back)) << toml;
  ASSERT_TRUE(back.gyro.arw_rad_s_sqrt_hz) << toml;
  EXPECT_NEAR(*back.gyro.arw_rad_s_sqrt_hz, n, 1e-9 * n);
  EXPECT_FALSE(back.gyro.noise_sigma_rad_s) << toml;

  // One of the two noise keys.
  const auto both = config::load_estimator_config(
      write("arw-both.toml", "[gyro]\nnoise_sigma_rad_s = 0.01\narw_rad_s_sqrt_hz = 1e-4\n"), s);
  ASSERT_TRUE(both);
  EXPECT_NE(both->message.find("exclusive"), std::string::npos) << both->to_string();
  EXPECT_EQ(both->line, 3u);
}

TEST(ScenarioUnits, TemperatureAndGSensitivityKeysReachTheModel) {
  const std::string path = write("environment.toml",
                                 "[temperature]\nstart_degc = -10.0\nend_degc = \"323.15 K\"\n"
                                 "[gyro]\nreference_temperature_degc = 25.0\n"
                                 "bias_temperature = \"0.01 deg/s/degC\"\n"
                                 "scale_error_temperature_per_k = \"50 ppm/K\"\n"
                                 "g_sensitivity_rad_s_per_m_s2 = [0.0, 1e-4, 0.0]\n"
                                 "position_m = [0.0, 0.01, 0.0]\n");
  sim::Scenario s;
  const auto e = config::load_scenario(path, s);
  ASSERT_FALSE(e) << e->to_string();
  EXPECT_EQ(s.temperature.start_degc, -10.0);
  ASSERT_TRUE(s.temperature.end_degc);
  EXPECT_NEAR(*s.temperature.end_degc, 50.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.gyro.bias_temperature_rad_s_per_k, 0.01 * kPi / 180.0);
  EXPECT_DOUBLE_EQ(s.gyro.scale_error_temperature_per_k, 50e-6);
  EXPECT_EQ(s.gyro.g_sensitivity_rad_s_per_m_s2[1], 1e-4);
  EXPECT_EQ(s.gyro.position_m[1], 0.01);
  EXPECT_TRUE(s.gyro.has_environment_terms());
  EXPECT_FALSE(sim::Scenario{}.gyro.has_environment_terms());
  EXPECT_NEAR(s.temperature.at(0.0, 60.0), -10.0, 1e-12);
  EXPECT_NEAR(s.temperature.at(30.0, 60.0), 20.0, 1e-12);
  EXPECT_NEAR(s.temperature.at(90.0, 60.0), 50.0, 1e-12);
}

}  // namespace
}  // namespace spinroll
