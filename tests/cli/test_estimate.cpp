// `spinroll estimate` on valid logs (docs/formats.md sections 2, 3 and 5): the real binary
// is run (fork/exec) on files in a temporary directory; one estimate row per gyro row with
// the log's time stamps, multi-rate logs, a piped log, unknown columns, the contract's
// configuration keys.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

#include "cli/inputs_outputs.hpp"

namespace spinroll::test::cli {
namespace {

// ---------------------------------------------------------------------------------------
// spinroll estimate: valid logs

TEST(CliEstimate, ValidLogRowsHeaderAndTimeStamps) {
  TempDir dir;
  SyntheticOptions o;
  o.odd_time_formats = true;
  const SyntheticLog log = synthetic_log(o);
  write_file(dir.file("log.csv"), log.text);
  const RunResult r = run_spinroll({"estimate", dir.file("log.csv"), "-o", dir.file("est.csv")});
  ASSERT_EQ(r.status, 0) << r;
  EXPECT_EQ(count_lines_containing(r.err, "warning"), 0u) << r;
  Csv est;
  ASSERT_NO_FATAL_FAILURE(check_estimate_file(dir.file("est.csv"), est));
  ASSERT_EQ(est.rows.size(), log.gyro_t.size());
  for (std::size_t i = 0; i < est.rows.size(); ++i) {
    const double in = std::strtod(log.gyro_t[i].c_str(), nullptr);
    const std::optional<double> out = number(est.rows[i][0]);
    ASSERT_TRUE(out);
    ASSERT_EQ(*out, in) << "row " << i << ": input t '" << log.gyro_t[i] << "', output '"
                        << est.rows[i][0] << "'";
  }
  EXPECT_TRUE(no_temp_files(dir));
}

TEST(CliEstimate, SimulatedLogOneRowPerGyroRow) {
  TempDir dir;
  write_file(dir.file("s.toml"), scenario_text(1.0));
  const RunResult sim = run_spinroll({"simulate", dir.file("s.toml"), "-o", dir.file("log.csv")});
  ASSERT_EQ(sim.status, 0) << sim;
  const Csv log = parse_csv(read_file(dir.file("log.csv")));
  const std::ptrdiff_t gyro = column_of(log, "gyro_x");
  ASSERT_GE(gyro, 0);
  std::vector<std::string> gyro_t;
  for (const auto& row : log.rows)
    if (!row[static_cast<std::size_t>(gyro)].empty()) gyro_t.push_back(row[0]);
  ASSERT_EQ(gyro_t.size(), 1001u);

  const RunResult r = run_spinroll({"estimate", dir.file("log.csv"), "-o", dir.file("est.csv")});
  ASSERT_EQ(r.status, 0) << r;
  Csv est;
  ASSERT_NO_FATAL_FAILURE(check_estimate_file(dir.file("est.csv"), est));
  ASSERT_EQ(est.rows.size(), gyro_t.size());
  for (std::size_t i = 0; i < est.rows.size(); ++i)
    ASSERT_EQ(*number(est.rows[i][0]), *number(gyro_t[i])) << "row " << i;
}

TEST(CliEstimate, APipedLogGivesTheSameEstimateAsTheFile) {
  // A pipe cannot be read twice: the magnetometer's delay is then fitted on the held rows
  // only; this log has no delay, so both give the same rows.
  TempDir dir;
  write_file(dir.file("s.toml"), scenario_text(20.0));
  const RunResult sim = run_spinroll({"simulate", dir.file("s.toml"), "-o", dir.file("log.csv")});
  ASSERT_EQ(sim.status, 0) << sim;
  const RunResult file =
      run_spinroll({"estimate", dir.file("log.csv"), "-o", dir.file("file.csv")});
  ASSERT_EQ(file.status, 0) << file;
  const RunResult pipe =
      test::run_program({"/bin/sh", "-c",
                         "cat '" + dir.file("log.csv") + "' | '" + test::spinroll_binary() +
                             "' estimate /dev/stdin -o '" + dir.file("pipe.csv") + "'"});
  ASSERT_EQ(pipe.status, 0) << pipe;
  EXPECT_EQ(read_file(dir.file("pipe.csv")), read_file(dir.file("file.csv")));
}

TEST(CliEstimate, MultiRateLog) {
  TempDir dir;
  SyntheticOptions o;
  o.mag_every = 5;
  o.mag_only_rows = true;
  const SyntheticLog log = synthetic_log(o);
  write_file(dir.file("log.csv"), log.text);
  const std::size_t physical_rows = split_lines(log.text).size() - 2;
  ASSERT_GT(physical_rows, log.gyro_t.size());  // there are magnetometer-only rows

  const RunResult r = run_spinroll({"estimate", dir.file("log.csv"), "-o", dir.file("est.csv")});
  ASSERT_EQ(r.status, 0) << r;
  Csv est;
  ASSERT_NO_FATAL_FAILURE(check_estimate_file(dir.file("est.csv"), est));
  ASSERT_EQ(est.rows.size(), log.gyro_t.size());
  for (std::size_t i = 0; i < est.rows.size(); ++i)
    ASSERT_EQ(*number(est.rows[i][0]), *number(log.gyro_t[i])) << "row " << i;

  // spinroll's own diagnostics: mag_used is empty exactly where the row had no sample.
  const std::ptrdiff_t used = column_of(est, "mag_used");
  if (used >= 0) {
    for (std::size_t i = 0; i < est.rows.size(); ++i)
      EXPECT_EQ(est.rows[i][static_cast<std::size_t>(used)].empty(), !log.gyro_row_has_mag[i])
          << "row " << i;
  }
}

TEST(CliEstimate, UnknownColumnsOneWarning) {
  TempDir dir;
  SyntheticOptions o;
  o.rows = 600;
  o.extra_columns = ",temperature,status";
  o.extra_cells = ",21.5,ok";
  const SyntheticLog log = synthetic_log(o);
  write_file(dir.file("log.csv"), log.text);
  const RunResult r = run_spinroll({"estimate", dir.file("log.csv"), "-o", dir.file("est.csv")});
  ASSERT_EQ(r.status, 0) << r;
  ASSERT_EQ(count_lines_containing(r.err, "warning"), 1u) << r;
  for (const std::string& line : split_lines(r.err)) {
    if (line.find("warning") == std::string::npos) continue;
    EXPECT_NE(line.find("temperature"), std::string::npos) << line;
    EXPECT_NE(line.find("status"), std::string::npos) << line;
  }
  EXPECT_EQ(count_lines_containing(r.err, "temperature"), 1u) << r;
  Csv est;
  ASSERT_NO_FATAL_FAILURE(check_estimate_file(dir.file("est.csv"), est));
  EXPECT_EQ(est.rows.size(), log.gyro_t.size());
}

TEST(CliEstimate, ContractConfigKeysAreAccepted) {
  TempDir dir;
  SyntheticOptions o;
  o.rows = 600;
  write_file(dir.file("log.csv"), synthetic_log(o).text);
  write_file(dir.file("cfg.toml"),
             "[accelerometer]\nradius_m = 0.0\n"
             "[optical]\nsensor_angles_deg = [0.0, 90.0]\nsource_angle_deg = 0.0\n"
             "[encoder]\ncounts_per_rev = 24\n");
  const RunResult r = run_spinroll({"estimate", dir.file("log.csv"), "-o", dir.file("est.csv"),
                                    "--config", dir.file("cfg.toml")});
  ASSERT_EQ(r.status, 0) << r;
  Csv est;
  ASSERT_NO_FATAL_FAILURE(check_estimate_file(dir.file("est.csv"), est));
  EXPECT_EQ(est.rows.size(), 600u);
}

TEST(CliEstimate, AFloatEstimateFollowsTheDoubleOne) {
  TempDir dir;
  write_file(dir.file("s.toml"), scenario_text(20.0));
  const RunResult sim = run_spinroll({"simulate", dir.file("s.toml"), "-o", dir.file("log.csv")});
  ASSERT_EQ(sim.status, 0) << sim;
  write_file(dir.file("float.toml"), "[estimator]\nscalar = \"float\"\n");
  const RunResult d = run_spinroll({"estimate", dir.file("log.csv"), "-o", dir.file("d.csv")});
  ASSERT_EQ(d.status, 0) << d;
  // Through the file, and through a stream.
  for (const char* stream : {"", "--stream"}) {
    std::vector<std::string> args{"estimate",        dir.file("log.csv"), "-o",
                                  dir.file("f.csv"), "--config",          dir.file("float.toml")};
    if (*stream) args.emplace_back(stream);
    const RunResult f = run_spinroll(args);
    ASSERT_EQ(f.status, 0) << f;
    Csv ed, ef;
    ASSERT_NO_FATAL_FAILURE(check_estimate_file(dir.file("d.csv"), ed));
    ASSERT_NO_FATAL_FAILURE(check_estimate_file(dir.file("f.csv"), ef));
    ASSERT_EQ(ef.rows.size(), ed.rows.size());
    if (*stream) continue;  // a stream has no survey: another tuning than the file's
    double max_diff = 0.0;
    bool differs = false;
    for (std::size_t i = 0; i < ed.rows.size(); ++i) {
      const double a = *number(ed.rows[i][1]), b = *number(ef.rows[i][1]);
      max_diff = std::max(max_diff, std::fabs(std::remainder(a - b, 2.0 * kPi)));
      differs = differs || ed.rows[i][1] != ef.rows[i][1];
    }
    EXPECT_TRUE(differs);  // the float run is its own
    EXPECT_LT(max_diff, 1e-4);
  }
}

TEST(CliEstimate, AFloatEstimateIsNotSmoothed) {
  TempDir dir;
  write_file(dir.file("s.toml"), scenario_text(2.0));
  const RunResult sim = run_spinroll({"simulate", dir.file("s.toml"), "-o", dir.file("log.csv")});
  ASSERT_EQ(sim.status, 0) << sim;
  write_file(dir.file("float.toml"), "[estimator]\nscalar = \"float\"\n");
  const RunResult r = run_spinroll({"estimate", dir.file("log.csv"), "-o", dir.file("est.csv"),
                                    "--config", dir.file("float.toml"), "--smooth"});
  EXPECT_EQ(r.status, 2) << r;
  EXPECT_NE(r.err.find("scalar"), std::string::npos) << r;
  EXPECT_FALSE(file_exists(dir.file("est.csv")));
  EXPECT_TRUE(no_temp_files(dir));
}

}  // namespace
}  // namespace spinroll::test::cli
