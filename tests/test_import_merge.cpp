// `spinroll import` of several files with one map (docs/import.md, "One file per sensor"):
// a simulated log split into a gyro file and a magnetometer file, each with its own time
// column, format and units, merged back by time; errors keep their file, line and column;
// the committed sample under samples/import/ imports as documented.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "estimation_helpers.hpp"
#include "import/import_helpers.hpp"
#include "spinroll/io/import.hpp"
#include "spinroll/io/number_format.hpp"
#include "spinroll/io/sensor_log.hpp"

namespace spinroll::test {
namespace {

using import::kDeg;
using import::read_log;
using import::shortest;
using io::Channel;

constexpr const char* kMergedMap = R"([merge]
files = ["imu", "mag"]

[imu.input]
format = "csv"
[imu.time]
field = "time_ms"
tick_rate_hz = 1000
[imu.gyro_x]
field = "gz_dps"
scale = 0.017453292519943295

[mag.input]
format = "csv"
delimiter = ";"
comment = "//"
[mag.time]
field = "stamp_us"
tick_rate_hz = 1e6
[mag.mag_y]
field = "mx_mG"
scale = -0.1
[mag.mag_z]
field = "my_mG"
scale = 0.1
)";

/// Two seconds of a 100 Hz gyro and a 75 Hz magnetometer (rows of its own between the
/// gyro's, shared every 40 ms), split into the two raw files of kMergedMap: the gyro's
/// stamped in milliseconds, the magnetometer's in microseconds of the same clock.
struct SplitLog {
  std::vector<io::LogRow> rows;
  std::string gyro_csv;
  std::string mag_csv;
};

SplitLog split_log() {
  sim::Scenario s = load_scenario("paper-fig3-magnetometer.toml");
  s.duration_s = 2.0;
  s.rate_hz = 100.0;
  s.gyro.chain.rate_hz = 100.0;
  s.magnetometer.chain.rate_hz = 75.0;
  s.magnetometer.field = {0.0, 20.0, 0.0};  // uT
  SplitLog out;
  out.rows = simulate(s, 3);
  out.gyro_csv = "time_ms,gx_dps,gz_dps\n";
  out.mag_csv = "// magnetometer, milligauss, logger axes\nstamp_us;mx_mG;my_mG\n";
  for (const auto& r : out.rows) {
    if (r.has(Channel::gyro_x))
      out.gyro_csv +=
          shortest(std::round(r.t_s * 1e3)) + ",0," + shortest(r[Channel::gyro_x] / kDeg) + "\n";
    if (r.has(Channel::mag_y))
      out.mag_csv += shortest(std::round(r.t_s * 1e6)) + ";" + shortest(-r[Channel::mag_y] * 10.0) +
                     ";" + shortest(r[Channel::mag_z] * 10.0) + "\n";
  }
  return out;
}

TEST(ImportMerge, TwoFilesEachWithItsOwnTimeColumnRoundTrip) {
  TempDir dir;
  const SplitLog log = split_log();
  write_file(dir.file("map.toml"), kMergedMap);
  write_file(dir.file("gyro.csv"), log.gyro_csv);
  write_file(dir.file("mag.csv"), log.mag_csv);
  const RunResult r = run_spinroll({"import", dir.file("gyro.csv"), dir.file("mag.csv"), "--map",
                                    dir.file("map.toml"), "-o", dir.file("log.csv"), "-v"});
  ASSERT_EQ(r.status, 0) << r;
  const std::vector<std::string> lines = split_lines(read_file(dir.file("log.csv")));
  ASSERT_GE(lines.size(), 2u);
  EXPECT_EQ(lines[0], "# spinroll import " + dir.file("gyro.csv") + " " + dir.file("mag.csv") +
                          " --map " + dir.file("map.toml"));
  EXPECT_EQ(lines[1], "t,gyro_x,mag_y,mag_z");

  const std::vector<io::LogRow> back = read_log(dir.file("log.csv"));
  // 201 gyro rows, 151 magnetometer rows, 51 instants shared: one row each.
  ASSERT_EQ(back.size(), log.rows.size());
  ASSERT_EQ(back.size(), 201u + 151u - 51u);
  std::size_t shared = 0;
  for (std::size_t i = 0; i < back.size(); ++i) {
    const io::LogRow& a = log.rows[i];
    const io::LogRow& b = back[i];
    ASSERT_NEAR(b.t_s, a.t_s, 0.5e-6) << "row " << i;  // the files' ticks: ms and us
    ASSERT_EQ(b.has(Channel::gyro_x), a.has(Channel::gyro_x)) << "row " << i;
    ASSERT_EQ(b.has(Channel::mag_y), a.has(Channel::mag_y)) << "row " << i;
    if (a.has(Channel::gyro_x)) {
      ASSERT_NEAR(b[Channel::gyro_x], a[Channel::gyro_x], 1e-12 * std::fabs(a[Channel::gyro_x]));
    }
    if (a.has(Channel::mag_y)) {
      ASSERT_NEAR(b[Channel::mag_y], a[Channel::mag_y], 1e-12 * 20.0);
      ASSERT_NEAR(b[Channel::mag_z], a[Channel::mag_z], 1e-12 * 20.0);
    }
    shared += a.has(Channel::gyro_x) && a.has(Channel::mag_y);
  }
  EXPECT_EQ(shared, 51u);
  EXPECT_NE(r.err.find("301 rows"), std::string::npos) << r;
}

TEST(ImportMerge, ErrorsKeepTheirFileLineAndColumn) {
  TempDir dir;
  SplitLog log = split_log();
  write_file(dir.file("map.toml"), kMergedMap);
  write_file(dir.file("gyro.csv"), log.gyro_csv);
  // Line 5 of the magnetometer file (a comment, the header, then rows): a bad cell.
  std::vector<std::string> mag = split_lines(log.mag_csv);
  mag[4] = "40000;12x;3";
  std::string text;
  for (const auto& l : mag) text += l + "\n";
  write_file(dir.file("mag.csv"), text);
  RunResult r = run_spinroll({"import", dir.file("gyro.csv"), dir.file("mag.csv"), "--map",
                              dir.file("map.toml"), "-o", dir.file("log.csv")});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_NE(r.err.find("mag.csv:5:2 (column mx_mG): mag.mag_y: not a decimal number"),
            std::string::npos)
      << r;
  EXPECT_FALSE(file_exists(dir.file("log.csv")));

  // The number of files must match the map's: a usage error.
  r = run_spinroll(
      {"import", dir.file("gyro.csv"), "--map", dir.file("map.toml"), "-o", dir.file("log.csv")});
  EXPECT_EQ(r.status, 2) << r;
  EXPECT_NE(r.err.find("2 file(s)"), std::string::npos) << r;
  EXPECT_FALSE(file_exists(dir.file("log.csv")));

  // A column from two files, an unknown key in a file's section, a section of no file:
  // map errors at their line.
  const auto map_error = [&](const std::string& map_text) {
    write_file(dir.file("bad.toml"), map_text);
    io::MergedImportMap maps;
    const auto e = io::load_import_maps(dir.file("bad.toml"), maps);
    EXPECT_TRUE(e);
    return e ? e->to_string() : std::string();
  };
  std::string twice = std::string(kMergedMap) + "[mag.gyro_x]\nfield = \"mx_mG\"\n";
  EXPECT_NE(map_error(twice).find(
                "bad.toml:26:1: [mag.gyro_x]: column gyro_x is mapped by the file imu too"),
            std::string::npos)
      << map_error(twice);
  std::string typo = kMergedMap;
  typo.replace(typo.find("tick_rate_hz = 1e6"), 18, "tick_rate_hz = 1e6\nzero_tick = 0");
  EXPECT_NE(map_error(typo).find("bad.toml:20:1: unknown key 'mag.time.zero_tick'"),
            std::string::npos)
      << map_error(typo);
  std::string stray = std::string(kMergedMap) + "[baro.input]\nformat = \"csv\"\n";
  EXPECT_NE(map_error(stray).find("section 'baro' is not a file of [merge] files"),
            std::string::npos)
      << map_error(stray);
  EXPECT_NE(map_error("[merge]\nfiles = [\"imu\"]\n").find("two or more files"), std::string::npos);
}

TEST(ImportMerge, SampleImportsAsDocumented) {
  TempDir dir;
  const std::string s = source_dir() + "/samples/import/";
  const RunResult r = run_spinroll({"import", s + "two-files-gyro.csv", s + "two-files-mag.csv",
                                    "--map", s + "two-files.toml", "-o", dir.file("log.csv")});
  ASSERT_EQ(r.status, 0) << r;
  const std::vector<io::LogRow> rows = read_log(dir.file("log.csv"));
  // 50 gyro records at 100 Hz and 38 magnetometer records at 75 Hz from one clock, 13 of
  // them at a gyro record's instant.
  ASSERT_EQ(rows.size(), 50u + 38u - 13u);
  EXPECT_EQ(rows.front().t_s, 0.0);
  std::size_t gyro = 0, mag = 0;
  for (const auto& row : rows) {
    gyro += row.has(Channel::gyro_x);
    mag += row.has(Channel::mag_y);
  }
  EXPECT_EQ(gyro, 50u);
  EXPECT_EQ(mag, 38u);
  const std::vector<std::string> lines = split_lines(read_file(dir.file("log.csv")));
  EXPECT_EQ(lines[1], "t,gyro_x,acc_y,acc_z,mag_x,mag_y,mag_z");
}

}  // namespace
}  // namespace spinroll::test
