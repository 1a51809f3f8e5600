// Tests of the magnetometer calibration of a log (eval/calibration_data.hpp) and of
// `spinroll plot calibration` drawing it: the fit recovers the raw-magnetometer scenario's
// hard and soft iron, an already calibrated log stays a unit circle, samples are taken
// evenly and within their budgets, degenerate and unsuitable logs are told apart, and the
// command writes a PNG (or nothing, with exit status 3).
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdlib>
#include <string>
#include <string_view>

#include "cli_helpers.hpp"
#include "spinroll/config/scenario_file.hpp"
#include "spinroll/eval/calibration_data.hpp"
#include "spinroll/io/log_writer.hpp"
#include "spinroll/sim/simulator.hpp"

namespace spinroll {
namespace {

using eval::MagnetometerCalibrationResult;
using test::TempDir;

/// Simulates the scenario for `duration_s` with its own seed and writes the log to `path`.
void simulate(const std::string& scenario_path, double duration_s, const std::string& path) {
  sim::Scenario s;
  const auto e = config::load_scenario(scenario_path, s);
  ASSERT_FALSE(e) << e->to_string();
  s.duration_s = duration_s;
  ASSERT_FALSE(s.validate());
  sim::Simulator simulator(s, s.seed);
  const auto columns = simulator.columns();
  std::string text;
  io::append_log_header(text, columns);
  io::LogRow row;
  while (simulator.next(row)) io::append_log_row(text, row, columns);
  test::write_file(path, text);
}

std::string scenario(std::string_view name) {
  return test::source_dir() + "/scenarios/" + std::string(name);
}

/// A log of `rows` rows with mag_y = i and mag_z = 2 i - 1 (a line); every tenth row has
/// no mag_z.
std::string line_log(std::size_t rows) {
  std::string text = "t,mag_y,mag_z\n";
  for (std::size_t i = 0; i < rows; ++i) {
    text += std::to_string(i) + "e-3," + std::to_string(i) + ",";
    if (i % 10 != 9) text += std::to_string(2 * static_cast<long>(i) - 1);
    text += "\n";
  }
  return text;
}

bool gnuplot_on_path() {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return false;
  std::string_view rest = path;
  while (!rest.empty()) {
    const std::size_t colon = rest.find(':');
    const std::string dir(rest.substr(0, colon));
    if (!dir.empty() && ::access((dir + "/gnuplot").c_str(), X_OK) == 0) return true;
    if (colon == std::string_view::npos) break;
    rest.remove_prefix(colon + 1);
  }
  return false;
}

bool is_png(const std::string& path) {
  const std::string data = test::read_file(path);
  return data.size() > 8 && data.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0;
}

TEST(CalibrationData, RecoversTheRawMagnetometerScenariosHardAndSoftIron) {
  TempDir dir;
  const std::string log = dir.file("raw.csv");
  simulate(scenario("raw-magnetometer.toml"), 20.0, log);

  MagnetometerCalibrationResult r;
  const auto e = eval::magnetometer_calibration(log, eval::kCalibrationSamples, r);
  ASSERT_FALSE(e) << e->to_string();
  ASSERT_TRUE(r.picture.calibration) << to_string(*r.picture.failure);
  const EllipseCalibration& cal = *r.picture.calibration;
  // hard_iron = [0, 4.8, -3.6] uT: its body y and z components.
  EXPECT_NEAR(cal.offset[0], 4.8, 0.05);
  EXPECT_NEAR(cal.offset[1], -3.6, 0.05);
  // soft_iron's transverse block S = R diag(1.15, 0.885) R^T, R a 30 degree rotation, of a
  // 20 uT field: W maps S 20 u onto the unit circle, so W S 20 is a rotation (here, with
  // W and S symmetric, the identity up to the sensor chain's gain).
  Eigen::Matrix2d S;
  S << 1.0838, 0.1148, 0.1148, 0.9512;
  const Eigen::Matrix2d W =
      Eigen::Map<const Eigen::Matrix<double, 2, 2, Eigen::RowMajor>>(cal.soft_iron.data());
  const Eigen::Matrix2d M = W * S * 20.0;
  EXPECT_LT((M * M.transpose() - Eigen::Matrix2d::Identity()).norm(), 0.005) << M;
  EXPECT_NEAR(cal.axis_ratio(), 1.15 / 0.885, 0.005);
  EXPECT_NEAR(cal.tilt_deg, 30.0, 0.5);
  EXPECT_NEAR(cal.field_strength(), 20.0 * std::sqrt(1.15 * 0.885), 0.05);

  // Every row has a magnetometer sample; all of them fit the budget.
  EXPECT_EQ(r.samples, 20001u);
  EXPECT_EQ(r.picture.samples, r.samples);
  EXPECT_EQ(r.raw_points.size(), eval::kCalibrationPlotPoints);
  // noise_relative = 0.01 of the field per component: about 0.01 radially once calibrated,
  // and it explains nearly all of the calibrated circle's roughness.
  EXPECT_NEAR(r.noise_radius_rms, 0.01, 0.001);
  EXPECT_EQ(r.picture.adequacy.noise_radius_rms, r.noise_radius_rms);
  EXPECT_LT(r.picture.adequacy.radius_rms, 1.05 * r.noise_radius_rms);
  EXPECT_EQ(r.picture.adequacy.verdict, MagVerdict::adequate) << r.picture.adequacy.reason;
  EXPECT_GT(r.picture.adequacy.coverage, 0.99);
}

TEST(CalibrationData, AnAlreadyCalibratedLogIsAUnitCircle) {
  TempDir dir;
  const std::string log = dir.file("fig3.csv");
  simulate(scenario("paper-fig3-magnetometer.toml"), 10.0, log);

  MagnetometerCalibrationResult r;
  const auto e = eval::magnetometer_calibration(log, eval::kCalibrationSamples, r);
  ASSERT_FALSE(e) << e->to_string();
  ASSERT_TRUE(r.picture.calibration);
  const EllipseCalibration& cal = *r.picture.calibration;
  EXPECT_NEAR(cal.offset[0], 0.0, 0.002);
  EXPECT_NEAR(cal.offset[1], 0.0, 0.002);
  EXPECT_NEAR(cal.field_strength(), 1.0, 0.005);
  EXPECT_LT(cal.axis_ratio(), 1.005);
  EXPECT_EQ(r.picture.adequacy.verdict, MagVerdict::adequate) << r.picture.adequacy.reason;
}

TEST(CalibrationData, TakesSamplesEvenlyWithinTheBudgetsAndReportsADegenerateLog) {
  TempDir dir;
  const std::string log = dir.file("line.csv");
  test::write_file(log, line_log(1000));  // 900 rows with both components

  MagnetometerCalibrationResult r;
  const auto e = eval::magnetometer_calibration(log, 100, 30, r);
  ASSERT_FALSE(e) << e->to_string();
  EXPECT_EQ(r.samples, 900u);
  EXPECT_EQ(r.picture.samples, 100u);
  ASSERT_EQ(r.raw_points.size(), 30u);
  // Sample k of the 900 is the first at or after k 900 / 30 = 30 k: row 30 k + (30 k) / 9.
  for (std::size_t k = 0; k < r.raw_points.size(); ++k) {
    const std::size_t sample = 30 * k;
    const auto row = static_cast<double>(sample + sample / 9);
    EXPECT_EQ(r.raw_points[k][0], row) << "point " << k;
    EXPECT_EQ(r.raw_points[k][1], 2 * row - 1) << "point " << k;
  }
  // On a line: no ellipse, no calibration, not usable.
  EXPECT_FALSE(r.picture.calibration);
  ASSERT_TRUE(r.picture.failure);
  EXPECT_EQ(*r.picture.failure, FitFailure::degenerate);
  EXPECT_EQ(r.picture.adequacy.verdict, MagVerdict::not_usable);
  EXPECT_EQ(r.noise_radius_rms, 0.0);

  // A larger budget than the log keeps everything; the three-argument form keeps the
  // default number of plot points.
  ASSERT_FALSE(eval::magnetometer_calibration(log, eval::kCalibrationSamples, r));
  EXPECT_EQ(r.picture.samples, 900u);
  EXPECT_EQ(r.raw_points.size(), 900u);
}

TEST(CalibrationData, ALogWithoutTheMagnetometerIsInvalidData) {
  TempDir dir;
  const std::string none = dir.file("none.csv");
  test::write_file(none, "t,gyro_x\n0,1\n0.001,1\n");
  MagnetometerCalibrationResult r;
  auto e = eval::magnetometer_calibration(none, eval::kCalibrationSamples, r);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, io::Error::Kind::data);
  EXPECT_NE(e->message.find("the log has no mag_y/mag_z"), std::string::npos) << e->message;

  const std::string half = dir.file("half.csv");
  test::write_file(half, "t,mag_y\n0,1\n0.001,1\n");
  e = eval::magnetometer_calibration(half, eval::kCalibrationSamples, r);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, io::Error::Kind::data);
  EXPECT_NE(e->message.find("no mag_z"), std::string::npos) << e->message;

  const std::string empty = dir.file("empty.csv");
  test::write_file(empty, "t,mag_y,mag_z\n0,1,\n0.001,,1\n");
  e = eval::magnetometer_calibration(empty, eval::kCalibrationSamples, r);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, io::Error::Kind::data);

  e = eval::magnetometer_calibration(dir.file("missing.csv"), eval::kCalibrationSamples, r);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, io::Error::Kind::io);
}

TEST(CliPlotCalibration, WritesAPngForAGoodAndForADegenerateLog) {
  if (!gnuplot_on_path()) GTEST_SKIP() << "gnuplot is not on the PATH";
  TempDir dir;
  const std::string log = dir.file("raw.csv");
  simulate(scenario("raw-magnetometer.toml"), 20.0, log);
  const std::string png = dir.file("calibration.png");
  auto r = test::run_spinroll({"plot", "calibration", log, "-o", png, "--max-points", "2000"});
  ASSERT_EQ(r.status, 0) << r;
  EXPECT_TRUE(r.err.empty()) << r;
  EXPECT_TRUE(is_png(png));

  // On a line: the raw samples and "not usable", exit status 0 and a warning.
  const std::string line = dir.file("line.csv");
  test::write_file(line, line_log(500));
  const std::string line_png = dir.file("line.png");
  r = test::run_spinroll({"plot", "calibration", line, "-o", line_png});
  ASSERT_EQ(r.status, 0) << r;
  EXPECT_NE(r.err.find("degenerate"), std::string::npos) << r;
  EXPECT_TRUE(is_png(line_png));
  // Nothing but the logs and the figures: no temporary files left behind.
  EXPECT_EQ(dir.entries(),
            (std::vector<std::string>{"calibration.png", "line.csv", "line.png", "raw.csv"}));
}

TEST(CliPlotCalibration, ALogWithoutMagnetometerColumnsExitsWith3AndWritesNothing) {
  TempDir dir;
  const std::string log = dir.file("gyro.csv");
  test::write_file(log, "t,gyro_x\n0,150\n0.001,150\n0.002,150\n");
  const std::string png = dir.file("calibration.png");
  const auto r = test::run_spinroll({"plot", "calibration", log, "-o", png});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_NE(r.err.find("the log has no mag_y/mag_z"), std::string::npos) << r;
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"gyro.csv"});
}

}  // namespace
}  // namespace spinroll
