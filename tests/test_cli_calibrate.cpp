// spinroll calibrate: the fit, its picture and verdict on the terminal, a calibration file
// that spinroll estimate takes, and clean failures.
#include <gtest/gtest.h>

#include <string>

#include "cli_helpers.hpp"

namespace spinroll::test {
namespace {

TEST(CliCalibrate, RawLogGivesAnAdequateCalibrationThatEstimateTakes) {
  TempDir dir;
  const std::string scenario = dir.file("raw.toml");
  std::string text = read_file(source_dir() + "/scenarios/raw-magnetometer.toml");
  text.replace(text.find("duration_s = 60.0"), 17, "duration_s = 12.0");
  write_file(scenario, text);
  ASSERT_EQ(run_spinroll({"simulate", scenario, "-o", dir.file("log.csv")}).status, 0);
  const RunResult r = run_spinroll({"calibrate", dir.file("log.csv"), "-o", dir.file("cal.toml")});
  ASSERT_EQ(r.status, 0) << r;
  EXPECT_NE(r.out.find("verdict              adequate"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("hard-iron offset     [4.8"), std::string::npos) << r.out;
  ASSERT_TRUE(file_exists(dir.file("cal.toml")));
  const RunResult e = run_spinroll({"estimate", dir.file("log.csv"), "-o", dir.file("est.csv"),
                                    "--config", dir.file("cal.toml"), "-v"});
  ASSERT_EQ(e.status, 0) << e;
  EXPECT_NE(e.err.find("magnetometer adequate"), std::string::npos) << e.err;
}

TEST(CliCalibrate, DegenerateLogIsNotUsableAndWritesNothing) {
  TempDir dir;
  std::string log = "t,gyro_x,mag_y,mag_z\n";
  for (int i = 0; i < 2000; ++i)
    log += std::to_string(i * 1e-3) + ",100," + std::to_string(0.001 * i) + "," +
           std::to_string(2.0 + 0.002 * i) + "\n";
  write_file(dir.file("line.csv"), log);
  const RunResult r = run_spinroll({"calibrate", dir.file("line.csv"), "-o", dir.file("cal.toml")});
  EXPECT_EQ(r.status, 1) << r;
  EXPECT_NE(r.out.find("not usable"), std::string::npos) << r.out;
  EXPECT_FALSE(file_exists(dir.file("cal.toml")));
}

TEST(CliCalibrate, LogWithoutMagnetometerIsInvalidData) {
  TempDir dir;
  write_file(dir.file("gyro.csv"), "t,gyro_x\n0,1\n0.001,1\n");
  const RunResult r = run_spinroll({"calibrate", dir.file("gyro.csv")});
  EXPECT_EQ(r.status, 3) << r;
}

}  // namespace
}  // namespace spinroll::test
