// `spinroll estimate` on invalid logs and invalid --config files (docs/formats.md sections
// 2, 4 and 5): exit status 3 with the file, line and column on stderr, no output file left
// behind and an existing one unchanged; missing inputs and unwritable outputs.
#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "cli/inputs_outputs.hpp"

namespace spinroll::test::cli {
namespace {

// ---------------------------------------------------------------------------------------
// spinroll estimate: invalid logs. Each is run twice: without an output file (none may
// appear) and over an existing one (it must stay byte-identical).

struct BadLog {
  std::string name;
  std::string content;
  std::size_t line;    ///< expected line; 0: any
  std::size_t column;  ///< expected column; 0: any
};

std::ostream& operator<<(std::ostream& os, const BadLog& b) {
  return os << b.name;
}

std::string garbage(std::size_t n, std::uint32_t seed, bool text_safe) {
  std::mt19937 rng(seed);
  std::string s;
  while (s.size() < n) {
    const auto byte = static_cast<char>(rng() & 0xffu);
    if (text_safe && (byte == ',' || byte == '\n' || byte == '\r' || byte == '\0')) continue;
    s += byte;
  }
  return s;
}

std::vector<BadLog> bad_logs() {
  const std::string ok = "t,gyro_x,mag_y,mag_z\n0,150,1,0\n";
  std::string binary = garbage(4096, 7, false);
  binary[100] = '\0';
  binary[2000] = '\0';
  std::string long_bad = "t,gyro_x\n";
  for (int i = 0; i < 15000; ++i)
    long_bad += shortest(i * 1e-3) + ",150." + std::to_string(i % 97) + "\n";
  long_bad += "15,12.x\n";  // line 15002, after more than a MiB of estimate output
  return {
      {"BadNumber", ok + "0.001,12.x,1,0\n", 3, 2},
      {"BadNumberAfterCommentsAndBlankLines",
       "# header comment\n\n" + ok + "# c\n\n0.001,150,0.5x,0\n", 7, 3},
      {"BadNumberCrLf", "t,gyro_x\r\n0,150\r\n\r\n0.001,1..5\r\n", 4, 2},
      {"Nan", ok + "0.001,nan,1,0\n", 3, 2},
      {"NanInMagnetometer", ok + "0.001,150,1,NaN\n", 3, 4},
      {"Inf", ok + "0.001,inf,1,0\n", 3, 2},
      {"NegativeInf", ok + "0.001,150,-inf,0\n", 3, 3},
      {"Hexadecimal", ok + "0.001,0x1A,1,0\n", 3, 2},
      {"Overflow", ok + "0.001,1e999,1,0\n", 3, 2},
      {"NonIncreasingTime", ok + "0.002,150,1,0\n0.001,150,1,0\n", 4, 1},
      {"DuplicateTime", ok + "0.001,150,1,0\n0.001,150,1,0\n", 4, 1},
      {"DuplicateTimeOtherNotation", ok + "0.001,150,1,0\n1e-3,150,1,0\n", 4, 1},
      {"EmptyTimeCell", ok + ",150,1,0\n", 3, 1},
      {"BadTime", ok + "0.001s,150,1,0\n", 3, 1},
      {"MissingHeader", "0,150,1,0\n0.001,150,1,0\n", 1, 0},
      {"NoTimeColumn", "time,gyro_x\n0,150\n", 1, 0},
      {"TruncatedRow", ok + "0.001,150,1\n", 3, 4},
      {"TooManyCells", ok + "0.001,150,1,0,7\n", 3, 5},
      {"BinaryGarbage", binary, 0, 0},
      {"BinaryGarbageInARow", ok + garbage(300, 3, true) + std::string(1, '\0') + "\n", 3, 1},
      {"EmptyFile", "", 1, 0},
      {"OnlyComments", "# spinroll log\n# nothing else\n", 0, 0},
      {"HeaderButNoRows", "t,gyro_x,mag_y,mag_z\n", 0, 0},
      {"HeaderAndCommentsButNoRows", "# c\nt,gyro_x\n# c\n\n", 0, 0},
      {"NonIntegerEncoder", "t,gyro_x,encoder\n0,150,3\n0.001,150,3.5\n", 3, 3},
      {"DuplicateColumn", "t,gyro_x,gyro_x\n0,150,150\n", 1, 3},
      {"BadRowAtTheEndOfALongLog", long_bad, 15002, 2},
  };
}

class CliEstimateBadLog : public ::testing::TestWithParam<BadLog> {};

TEST_P(CliEstimateBadLog, ExitThreeWithLocationAndNoOutput) {
  const BadLog& b = GetParam();
  TempDir dir;
  const std::string in = dir.file("bad.csv");
  const std::string out = dir.file("est.csv");
  write_file(in, b.content);

  const RunResult r = run_spinroll({"estimate", in, "-o", out});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_TRUE(names_location(r.err, in, b.line, b.column));
  EXPECT_FALSE(file_exists(out)) << "partial output left behind";
  EXPECT_TRUE(no_temp_files(dir));
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"bad.csv"});

  write_file(out, kPrevious);
  const RunResult again = run_spinroll({"estimate", in, "-o", out});
  EXPECT_EQ(again.status, 3) << again;
  EXPECT_EQ(read_file(out), kPrevious) << "the existing output file was changed";
  EXPECT_TRUE(no_temp_files(dir));
}

INSTANTIATE_TEST_SUITE_P(Cases, CliEstimateBadLog, ::testing::ValuesIn(bad_logs()),
                         [](const ::testing::TestParamInfo<BadLog>& i) { return i.param.name; });

TEST(CliEstimate, MissingInputIsAFailure) {
  TempDir dir;
  const std::string out = dir.file("est.csv");
  const RunResult r = run_spinroll({"estimate", dir.file("nope.csv"), "-o", out});
  EXPECT_EQ(r.status, 1) << r;
  EXPECT_NE(r.err.find(dir.file("nope.csv")), std::string::npos) << r;
  EXPECT_FALSE(file_exists(out));
  EXPECT_TRUE(dir.entries().empty());

  write_file(out, kPrevious);
  EXPECT_EQ(run_spinroll({"estimate", dir.file("nope.csv"), "-o", out}).status, 1);
  EXPECT_EQ(read_file(out), kPrevious);
  EXPECT_TRUE(no_temp_files(dir));
}

TEST(CliEstimate, UnwritableOutputIsAFailure) {
  TempDir dir;
  SyntheticOptions o;
  o.rows = 200;
  write_file(dir.file("log.csv"), synthetic_log(o).text);
  const RunResult r =
      run_spinroll({"estimate", dir.file("log.csv"), "-o", dir.file("no-such-dir/est.csv")});
  EXPECT_EQ(r.status, 1) << r;
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"log.csv"});
}

// ---------------------------------------------------------------------------------------
// spinroll estimate --config: invalid TOML

struct BadToml {
  std::string name;
  std::string content;
  std::size_t line;
  std::string key;  ///< must appear in the message; empty: not checked
};

std::ostream& operator<<(std::ostream& os, const BadToml& b) {
  return os << b.name;
}

class CliEstimateBadConfig : public ::testing::TestWithParam<BadToml> {};

TEST_P(CliEstimateBadConfig, ExitThreeNamingFileLineAndKey) {
  const BadToml& b = GetParam();
  TempDir dir;
  SyntheticOptions o;
  o.rows = 200;
  write_file(dir.file("log.csv"), synthetic_log(o).text);
  const std::string cfg = dir.file("filter.toml");
  const std::string out = dir.file("est.csv");
  write_file(cfg, b.content);

  const RunResult r = run_spinroll({"estimate", dir.file("log.csv"), "-o", out, "--config", cfg});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_TRUE(names_location(r.err, cfg, b.line, 0));
  if (!b.key.empty()) {
    EXPECT_NE(r.err.find(b.key), std::string::npos) << r;
  }
  EXPECT_FALSE(file_exists(out));
  EXPECT_TRUE(no_temp_files(dir));

  write_file(out, kPrevious);
  EXPECT_EQ(run_spinroll({"estimate", dir.file("log.csv"), "-o", out, "--config", cfg}).status, 3);
  EXPECT_EQ(read_file(out), kPrevious);
  EXPECT_TRUE(no_temp_files(dir));
}

INSTANTIATE_TEST_SUITE_P(
    Cases, CliEstimateBadConfig,
    ::testing::Values(
        BadToml{"UnknownKey", "[gyro]\nnoise_sigma_rad_s = 0.03\nnoise_sigam = 1.0\n", 3,
                "gyro.noise_sigam"},
        BadToml{"UnknownSection", "# filter\n[gyros]\nnoise_sigma_rad_s = 0.03\n", 2, "gyros"},
        BadToml{"WrongTypeString", "\n[encoder]\ncounts_per_rev = \"24\"\n", 3,
                "encoder.counts_per_rev"},
        BadToml{"WrongTypeFloatForInteger", "[encoder]\ncounts_per_rev = 24.5\n", 2,
                "encoder.counts_per_rev"},
        BadToml{"WrongTypeScalarForArray", "[optical]\nsensor_angles_deg = 0.0\n", 2,
                "optical.sensor_angles_deg"},
        BadToml{"OutOfRangeInteger", "[encoder]\n\ncounts_per_rev = 0\n", 3,
                "encoder.counts_per_rev"},
        BadToml{"OutOfRangeFloat", "[magnetometer]\nmin_field_fraction = 1.5\n", 2,
                "magnetometer.min_field_fraction"},
        BadToml{"NegativeRadius", "[accelerometer]\nradius_m = -0.01\n", 2,
                "accelerometer.radius_m"},
        BadToml{"SingularSoftIron", "[magnetometer]\n\nsoft_iron = [1.0, 2.0, 2.0, 4.0]\n", 3,
                "magnetometer.soft_iron"},
        BadToml{"SyntaxErrorValue", "[gyro]\nnoise_sigma_rad_s = = 0.03\n", 2, ""},
        BadToml{"SyntaxErrorSection", "[gyro\nnoise_sigma_rad_s = 0.03\n", 1, ""}),
    [](const ::testing::TestParamInfo<BadToml>& i) { return i.param.name; });

TEST(CliEstimate, MissingConfigFileIsAFailure) {
  TempDir dir;
  SyntheticOptions o;
  o.rows = 200;
  write_file(dir.file("log.csv"), synthetic_log(o).text);
  const RunResult r = run_spinroll({"estimate", dir.file("log.csv"), "-o", dir.file("est.csv"),
                                    "--config", dir.file("nope.toml")});
  EXPECT_EQ(r.status, 1) << r;
  EXPECT_FALSE(file_exists(dir.file("est.csv")));
}

}  // namespace
}  // namespace spinroll::test::cli
