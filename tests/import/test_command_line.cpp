// `spinroll import` on the command line (docs/import.md, docs/formats.md section 5): a log
// written, invalid data exits with status 3 and its position leaving no output file behind,
// an existing output file unchanged; map errors, a missing raw file, a missing --map.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "import/import_helpers.hpp"

namespace spinroll::test::import {
namespace {

// ---------------------------------------------------------------------------------------
// The command line

TEST(ImportCli, ImportsAndInvalidDataExitsThreeLeavingNoFile) {
  TempDir dir;
  write_file(dir.file("map.toml"), kCsvMap);
  write_file(dir.file("good.csv"), "tick,gx,gz\n100,0,5\n350,0,-6\n");
  RunResult r = run_spinroll({"import", dir.file("good.csv"), "-o", dir.file("log.csv"), "--map",
                              dir.file("map.toml"), "-v"});
  ASSERT_EQ(r.status, 0) << r;
  const std::vector<std::string> lines = split_lines(read_file(dir.file("log.csv")));
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0].rfind("# spinroll import ", 0), 0u);
  EXPECT_EQ(lines[1], "t,gyro_x");
  EXPECT_EQ(lines[2], "0," + shortest(5 * 0.0174532925199432958));
  EXPECT_EQ(lines[3], "0.00025," + shortest(-6 * 0.0174532925199432958));
  EXPECT_NE(r.err.find("2 rows"), std::string::npos) << r;

  // A bad cell: exit status 3, the position on stderr, no output file, no temporary file.
  write_file(dir.file("raw.csv"), "# logger\ntick,gx,gz\n1,0,5\n2,0,6\n3,0,12x\n");
  r = run_spinroll(
      {"import", dir.file("raw.csv"), "-o", dir.file("out.csv"), "--map", dir.file("map.toml")});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_NE(r.err.find("raw.csv:5:3 (column gz): gyro_x: not a decimal number"), std::string::npos)
      << r;
  EXPECT_FALSE(file_exists(dir.file("out.csv")));
  EXPECT_EQ(dir.entries(),
            (std::vector<std::string>{"good.csv", "log.csv", "map.toml", "raw.csv"}));

  // An existing output file is left as it was.
  r = run_spinroll(
      {"import", dir.file("raw.csv"), "-o", dir.file("log.csv"), "--map", dir.file("map.toml")});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_EQ(split_lines(read_file(dir.file("log.csv"))), lines);

  // A truncated binary record.
  write_file(dir.file("bin.toml"), kBinaryMap);
  write_file(dir.file("raw.bin"), binary_records(10) + "12345");
  r = run_spinroll(
      {"import", dir.file("raw.bin"), "-o", dir.file("out.csv"), "--map", dir.file("bin.toml")});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_NE(r.err.find("raw.bin: record 10 (byte offset 124): truncated record"), std::string::npos)
      << r;
  EXPECT_FALSE(file_exists(dir.file("out.csv")));

  // An unknown map key: the map's line.
  write_file(dir.file("typo.toml"), std::string(kCsvMap) + "scael = 2\n");
  r = run_spinroll(
      {"import", dir.file("good.csv"), "-o", dir.file("out.csv"), "--map", dir.file("typo.toml")});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_NE(r.err.find("typo.toml:10:1: unknown key 'gyro_x.scael'"), std::string::npos) << r;
  EXPECT_FALSE(file_exists(dir.file("out.csv")));

  // A raw file that does not exist: failure while running (1); no --map: usage (2).
  r = run_spinroll(
      {"import", dir.file("nope.csv"), "-o", dir.file("out.csv"), "--map", dir.file("map.toml")});
  EXPECT_EQ(r.status, 1) << r;
  r = run_spinroll({"import", dir.file("good.csv"), "-o", dir.file("out.csv")});
  EXPECT_EQ(r.status, 2) << r;
  EXPECT_EQ(dir.entries(), (std::vector<std::string>{"bin.toml", "good.csv", "log.csv", "map.toml",
                                                     "raw.bin", "raw.csv", "typo.toml"}));
}

}  // namespace
}  // namespace spinroll::test::import
