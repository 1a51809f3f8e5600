// Tests of the `spinroll` command line against docs/formats.md sections 2, 3 and 5: the
// real binary is run (fork/exec) on files in a temporary directory, and its exit
// status, stdout, stderr and output files are checked.
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numbers>
#include <random>
#include <regex>
#include <string>
#include <string_view>
#include <vector>

#include "cli_helpers.hpp"

namespace spinroll::test {
namespace {

constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------------------------------
// Inputs

std::string shortest(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

/// A TOML text with one line changed: `line` is the 1-based line of the change.
struct EditedToml {
  std::string text;
  std::size_t line{0};
};

std::string toml_key_of(const std::string& line) {
  const std::size_t eq = line.find('=');
  if (eq == std::string::npos || line.find('#') < eq) return {};
  std::string key = line.substr(0, eq);
  while (!key.empty() && (key.back() == ' ' || key.back() == '\t')) key.pop_back();
  while (!key.empty() && (key.front() == ' ' || key.front() == '\t')) key.erase(0, 1);
  return key;
}

/// Replaces the line of `key` in table [section] with `replacement`; inserts it right
/// after the table's header when the key is absent. Fails when there is no such table.
EditedToml set_toml_key(const std::string& text, const std::string& section, const std::string& key,
                        const std::string& replacement) {
  std::vector<std::string> lines = split_lines(text);
  std::size_t header = 0;  // 1-based line of [section]
  std::size_t found = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    if (!l.empty() && l.front() == '[') {
      if (header != 0) break;  // the next table
      if (l.rfind("[" + section + "]", 0) == 0) header = i + 1;
      continue;
    }
    if (header != 0 && toml_key_of(l) == key) {
      found = i + 1;
      break;
    }
  }
  EditedToml e;
  if (header == 0) {
    ADD_FAILURE() << "no [" << section << "] in the scenario";
    return e;
  }
  if (found != 0) {
    lines[found - 1] = replacement;
    e.line = found;
  } else {
    lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(header), replacement);
    e.line = header + 1;
  }
  for (const std::string& l : lines) e.text += l + "\n";
  return e;
}

/// The repository's paper scenario (scenarios/paper-fig3-magnetometer.toml), so that
/// these tests follow its format: shortened to `duration_s`, every sample rate set to
/// `rate_hz`, with seed `seed`.
std::string scenario_text(double duration_s, double rate_hz = 1000.0, std::uint64_t seed = 1) {
  std::string text = read_file(source_dir() + "/scenarios/paper-fig3-magnetometer.toml");
  text =
      set_toml_key(text, "simulation", "duration_s", "duration_s = " + std::to_string(duration_s))
          .text;
  text = set_toml_key(text, "simulation", "seed", "seed = " + std::to_string(seed)).text;
  std::string out;
  for (const std::string& line : split_lines(text))
    out += (toml_key_of(line) == "rate_hz" ? "rate_hz = " + std::to_string(rate_hz) : line) + "\n";
  return out;
}

struct SyntheticOptions {
  std::size_t rows{1500};
  std::size_t mag_every{1};      ///< a magnetometer sample on every n-th gyro row
  bool mag_only_rows{false};     ///< extra rows between gyro rows with only mag cells
  bool encoder{false};           ///< an encoder column (24 counts per revolution)
  bool odd_time_formats{false};  ///< write t in several equivalent notations
  std::string extra_columns;     ///< appended to the header, e.g. ",temperature"
  std::string extra_cells;       ///< appended to each row, e.g. ",21.5"
};

struct SyntheticLog {
  std::string text;
  std::vector<std::string> gyro_t;  ///< t cells of the rows with a gyro sample, as written
  std::vector<bool> gyro_row_has_mag;
};

/// printf-style formatting of one number: conversion 'f', 'e' or 'g' with a precision.
std::string fmt_number(double v, char conversion, int precision) {
  char buf[128];
  int n = 0;
  switch (conversion) {
    case 'e':
      n = std::snprintf(buf, sizeof buf, "%.*e", precision, v);
      break;
    case 'g':
      n = std::snprintf(buf, sizeof buf, "%.*g", precision, v);
      break;
    default:
      n = std::snprintf(buf, sizeof buf, "%.*f", precision, v);
      break;
  }
  return std::string(buf, static_cast<std::size_t>(n));
}

/// A log of a body spinning at about 120 rad/s with irregular 1 ms steps, a gyro with
/// bias and scale-factor error, and a magnetometer seeing a field along reference +y
/// (docs/formats.md section 1: mag_y = cos(alpha), mag_z = -sin(alpha)). Deterministic.
SyntheticLog synthetic_log(const SyntheticOptions& o) {
  std::mt19937 rng(12345);  // raw mt19937 output is the same everywhere
  const auto uniform = [&rng] { return static_cast<double>(rng()) / 4294967295.0 - 0.5; };
  SyntheticLog log;
  log.text = "# synthetic log for the spinroll command-line tests\n";
  log.text += "t,gyro_x,mag_y,mag_z";
  if (o.encoder) log.text += ",encoder";
  log.text += o.extra_columns + "\n";
  const double omega = 120.0;
  double t = 0.0;
  for (std::size_t i = 0; i < o.rows; ++i) {
    if (i > 0) t += 1e-3 + 2e-4 * uniform();
    const double alpha = omega * t + 2.0 * std::sin(0.5 * t);
    const double rate = omega + std::cos(0.5 * t);
    std::string tcell;
    if (o.odd_time_formats) {
      switch (i % 5) {
        case 0:
          tcell = shortest(t);
          break;
        case 1:
          tcell = fmt_number(t, 'g', 17);
          break;
        case 2:
          tcell = " +" + fmt_number(t, 'f', 12) + "\t";
          break;
        case 3:
          tcell = fmt_number(t, 'e', 15);
          break;
        default:
          tcell = fmt_number(t, 'f', 20);
          break;
      }
    } else {
      tcell = shortest(t);
    }
    const bool mag = i % o.mag_every == 0;
    log.gyro_t.push_back(tcell);
    log.gyro_row_has_mag.push_back(mag);
    const double gyro = 1.02 * rate + 0.01 + 0.05 * uniform();
    log.text += tcell + "," + fmt_number(gyro, 'f', 9) + ",";
    if (mag) {
      const double mag_y = std::cos(alpha) + 0.02 * uniform();
      const double mag_z = -std::sin(alpha) + 0.02 * uniform();
      log.text += fmt_number(mag_y, 'f', 9) + "," + fmt_number(mag_z, 'f', 9);
    } else {
      log.text += ",";
    }
    if (o.encoder) {
      log.text += "," + fmt_number(std::floor(alpha / (2.0 * kPi / 24.0)), 'f', 0);
    }
    log.text += o.extra_cells + "\n";
    if (o.mag_only_rows && i % o.mag_every == 2) {
      // A magnetometer-only row half-way to the next gyro row (steps are >= 0.9 ms).
      const double tm = t + 4e-4;
      const double am = omega * tm + 2.0 * std::sin(0.5 * tm);
      log.text += shortest(tm) + ",," + fmt_number(std::cos(am), 'f', 9) + "," +
                  fmt_number(-std::sin(am), 'f', 9);
      if (o.encoder) log.text += ",";
      log.text += o.extra_cells + "\n";
    }
  }
  return log;
}

// ---------------------------------------------------------------------------------------
// Reading outputs

const std::vector<std::string> kContractColumns = {
    "t", "roll", "roll_unwrapped", "rate", "gyro_bias", "gyro_scale_error", "roll_sigma"};

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};

Csv parse_csv(const std::string& text) {
  Csv csv;
  const auto lines = split_lines(text);
  bool have_header = false;
  for (const std::string& line : lines) {
    if (line.empty() || line.front() == '#') continue;
    if (!have_header) {
      csv.header = split_cells(line);
      have_header = true;
    } else {
      csv.rows.push_back(split_cells(line));
    }
  }
  return csv;
}

std::ptrdiff_t column_of(const Csv& csv, std::string_view name) {
  for (std::size_t i = 0; i < csv.header.size(); ++i)
    if (csv.header[i] == name) return static_cast<std::ptrdiff_t>(i);
  return -1;
}

/// The number in a cell: strtod over the whole cell (spaces around allowed).
std::optional<double> number(const std::string& cell) {
  const char* begin = cell.c_str();
  char* end = nullptr;
  const double v = std::strtod(begin, &end);
  if (end == begin) return std::nullopt;
  while (*end == ' ' || *end == '\t') ++end;
  if (*end != '\0' || !std::isfinite(v)) return std::nullopt;
  return v;
}

/// Checks the estimate against docs/formats.md section 3 and parses it into `csv`.
void check_estimate_file(const std::string& path, Csv& csv) {
  csv = parse_csv(read_file(path));
  EXPECT_GE(csv.header.size(), kContractColumns.size());
  for (std::size_t i = 0; i < kContractColumns.size() && i < csv.header.size(); ++i)
    EXPECT_EQ(csv.header[i], kContractColumns[i]) << "column " << i + 1;
  for (std::size_t r = 0; r < csv.rows.size(); ++r) {
    const auto& row = csv.rows[r];
    ASSERT_EQ(row.size(), csv.header.size()) << "row " << r;
    for (std::size_t c = 0; c < kContractColumns.size(); ++c)
      ASSERT_TRUE(number(row[c])) << "row " << r << " column " << csv.header[c] << ": '" << row[c]
                                  << "'";
    const double roll = *number(row[1]);
    EXPECT_TRUE(roll > -kPi && roll <= kPi) << "row " << r << ": roll " << roll;
    const double unwrapped = *number(row[2]);
    EXPECT_NEAR(std::remainder(unwrapped - roll, 2.0 * kPi), 0.0, 1e-8) << "row " << r;
    EXPECT_GE(*number(row[6]), 0.0) << "row " << r << ": roll_sigma";
  }
}

/// Matches "<path>:<line>:<column>" in a message; line or column 0 means "any".
::testing::AssertionResult names_location(const std::string& err, const std::string& path,
                                          std::size_t line, std::size_t column) {
  const std::string l = line == 0 ? "[1-9][0-9]*" : std::to_string(line);
  const std::string c = column == 0 ? "[1-9][0-9]*" : std::to_string(column);
  std::string escaped;
  for (const char ch : path) {
    if (std::string_view("\\^$.|?*+()[]{}").find(ch) != std::string_view::npos) escaped += '\\';
    escaped += ch;
  }
  if (std::regex_search(err, std::regex(escaped + ":" + l + ":" + c + "([^0-9]|$)")))
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "stderr does not name " << path << ":" << (line ? std::to_string(line) : "<line>")
         << ":" << (column ? std::to_string(column) : "<column>") << "\n--- stderr ---\n"
         << err;
}

std::size_t count_lines_containing(const std::string& text, std::string_view what) {
  std::size_t n = 0;
  for (const std::string& line : split_lines(text))
    if (line.find(what) != std::string::npos) ++n;
  return n;
}

/// No temporary output file (`*.tmp.*`) left in the directory.
::testing::AssertionResult no_temp_files(const TempDir& dir) {
  for (const std::string& name : dir.entries())
    if (name.find(".tmp.") != std::string::npos)
      return ::testing::AssertionFailure() << "temporary file left behind: " << name;
  return ::testing::AssertionSuccess();
}

const std::string kPrevious = "previous output, must survive a failed run\n1,2,3\n";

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
  const RunResult file = run_spinroll({"estimate", dir.file("log.csv"), "-o", dir.file("file.csv")});
  ASSERT_EQ(file.status, 0) << file;
  const RunResult pipe = test::run_program(
      {"/bin/sh", "-c", "cat '" + dir.file("log.csv") + "' | '" + test::spinroll_binary() + "' estimate /dev/stdin -o '" +
                            dir.file("pipe.csv") + "'"});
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

// ---------------------------------------------------------------------------------------
// Usage

class CliUsage : public ::testing::Test {
 protected:
  void SetUp() override {
    SyntheticOptions o;
    o.rows = 100;
    write_file(dir_.file("log.csv"), synthetic_log(o).text);
    write_file(dir_.file("s.toml"), scenario_text(0.1));
  }
  /// Runs with a usage error: exit 2 and no file written.
  void expect_usage_error(const std::vector<std::string>& args) {
    const RunResult r = run_spinroll(args);
    EXPECT_EQ(r.status, 2) << r;
    EXPECT_FALSE(r.err.empty()) << "no message for a usage error";
    EXPECT_EQ(dir_.entries(), (std::vector<std::string>{"log.csv", "s.toml"}));
  }
  TempDir dir_;
};

TEST_F(CliUsage, NoArguments) {
  expect_usage_error({});
}
TEST_F(CliUsage, UnknownSubcommand) {
  expect_usage_error({"frobnicate", dir_.file("log.csv")});
  const RunResult r = run_spinroll({"frobnicate", dir_.file("log.csv")});
  EXPECT_NE(r.err.find("unknown subcommand 'frobnicate'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("estimate"), std::string::npos) << r.err;
}
TEST_F(CliUsage, UnknownOption) {
  expect_usage_error({"--bogus"});
}
TEST_F(CliUsage, EstimateUnknownOption) {
  expect_usage_error({"estimate", dir_.file("log.csv"), "-o", dir_.file("est.csv"), "--bogus"});
}
TEST_F(CliUsage, EstimateWithoutOutput) {
  expect_usage_error({"estimate", dir_.file("log.csv")});
}
TEST_F(CliUsage, EstimateWithoutLog) {
  expect_usage_error({"estimate", "-o", dir_.file("est.csv")});
}
TEST_F(CliUsage, EstimateOptionWithoutValue) {
  expect_usage_error({"estimate", dir_.file("log.csv"), "-o"});
}
TEST_F(CliUsage, SimulateWithoutOutput) {
  expect_usage_error({"simulate", dir_.file("s.toml")});
}
TEST_F(CliUsage, SimulateBadSeed) {
  expect_usage_error(
      {"simulate", dir_.file("s.toml"), "-o", dir_.file("log2.csv"), "--seed", "abc"});
}
TEST_F(CliUsage, EvaluateWithoutTruth) {
  expect_usage_error({"evaluate", dir_.file("log.csv")});
}

TEST_F(CliUsage, Help) {
  const RunResult r = run_spinroll({"--help"});
  EXPECT_EQ(r.status, 0) << r;
  for (const char* word : {"simulate", "estimate", "evaluate"})
    EXPECT_NE(r.out.find(word), std::string::npos) << word << "\n" << r;

  const RunResult sub = run_spinroll({"estimate", "--help"});
  EXPECT_EQ(sub.status, 0) << sub;
  EXPECT_NE(sub.out.find("--config"), std::string::npos) << sub;
  EXPECT_EQ(dir_.entries(), (std::vector<std::string>{"log.csv", "s.toml"}));
}

// ---------------------------------------------------------------------------------------
// spinroll simulate

TEST(CliSimulate, SameSeedByteIdenticalDifferentSeedDifferent) {
  TempDir dir;
  write_file(dir.file("s.toml"), scenario_text(0.5, 1000.0, 3));
  const auto sim = [&](const std::string& out, std::vector<std::string> extra) {
    std::vector<std::string> args{"simulate", dir.file("s.toml"), "-o", dir.file(out)};
    args.insert(args.end(), extra.begin(), extra.end());
    const RunResult r = run_spinroll(args);
    EXPECT_EQ(r.status, 0) << r;
    return read_file(dir.file(out));
  };
  const std::string a = sim("a.csv", {"--seed", "42"});
  const std::string b = sim("b.csv", {"--seed", "42"});
  const std::string c = sim("c.csv", {"--seed", "43"});
  const std::string own = sim("own.csv", {});
  const std::string three = sim("three.csv", {"--seed", "3"});
  ASSERT_GT(a.size(), 1000u);
  EXPECT_TRUE(a == b) << "same seed, different logs";
  EXPECT_FALSE(a == c) << "different seeds, same log";
  // Without --seed the scenario's own seed (3) is used.
  EXPECT_TRUE(own == three) << "no --seed is not the scenario's seed";
  EXPECT_EQ(parse_csv(a).rows.size(), 501u);
  EXPECT_TRUE(no_temp_files(dir));
}

TEST(CliSimulate, SimulatedLogFollowsTheContract) {
  TempDir dir;
  write_file(dir.file("s.toml"), scenario_text(0.2));
  ASSERT_EQ(run_spinroll({"simulate", dir.file("s.toml"), "-o", dir.file("log.csv")}).status, 0);
  const Csv log = parse_csv(read_file(dir.file("log.csv")));
  ASSERT_FALSE(log.header.empty());
  EXPECT_GE(column_of(log, "t"), 0);
  EXPECT_GE(column_of(log, "gyro_x"), 0);
  EXPECT_GE(column_of(log, "roll_true"), 0);
  std::optional<double> last;
  for (const auto& row : log.rows) {
    ASSERT_EQ(row.size(), log.header.size());
    const std::optional<double> t = number(row[0]);
    ASSERT_TRUE(t);
    if (last) {
      EXPECT_GT(*t, *last);
    }
    last = t;
  }
}

struct BadScenario {
  std::string name;
  std::string section;  ///< table of the changed key; empty: `line` is appended
  std::string key;
  std::string line;         ///< the new line
  std::string message_key;  ///< named in the message; empty: not checked
};

std::ostream& operator<<(std::ostream& os, const BadScenario& b) {
  return os << b.name;
}

class CliSimulateBadScenario : public ::testing::TestWithParam<BadScenario> {};

TEST_P(CliSimulateBadScenario, ExitThreeNamingKeyAndLine) {
  const BadScenario& b = GetParam();
  EditedToml edit;
  if (b.section.empty()) {
    edit.text = scenario_text(0.2);
    edit.line = split_lines(edit.text).size() + 1;
    edit.text += b.line + "\n";
  } else {
    edit = set_toml_key(scenario_text(0.2), b.section, b.key, b.line);
  }
  ASSERT_GT(edit.line, 0u);

  TempDir dir;
  const std::string scenario = dir.file("bad.toml");
  const std::string out = dir.file("log.csv");
  write_file(scenario, edit.text);
  const RunResult r = run_spinroll({"simulate", scenario, "-o", out, "--seed", "1"});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_TRUE(names_location(r.err, scenario, edit.line, 0)) << "changed line: " << b.line;
  if (!b.message_key.empty()) {
    EXPECT_NE(r.err.find(b.message_key), std::string::npos) << r;
  }
  EXPECT_FALSE(file_exists(out));

  write_file(out, kPrevious);
  EXPECT_EQ(run_spinroll({"simulate", scenario, "-o", out}).status, 3);
  EXPECT_EQ(read_file(out), kPrevious);
  EXPECT_TRUE(no_temp_files(dir));
}

INSTANTIATE_TEST_SUITE_P(
    Cases, CliSimulateBadScenario,
    ::testing::Values(
        BadScenario{"UnknownKey", "simulation", "duration_sec", "duration_sec = 1.0",
                    "simulation.duration_sec"},
        BadScenario{"UnknownSection", "", "", "[simulations]", "simulations"},
        BadScenario{"WrongTypeString", "simulation", "duration_s", "duration_s = \"long\"",
                    "simulation.duration_s"},
        BadScenario{"WrongTypeBool", "simulation", "rate_hz", "rate_hz = true",
                    "simulation.rate_hz"},
        BadScenario{"WrongTypeForString", "simulation", "name", "name = 5", "simulation.name"},
        BadScenario{"OutOfRange", "simulation", "duration_s", "duration_s = -1.0",
                    "simulation.duration_s"},
        BadScenario{"NegativeSeed", "simulation", "seed", "seed = -1", "simulation.seed"},
        // Cross-key checks (the scenario's validate()) are located at a key's line too.
        BadScenario{"PhaseBeyondThePeriod", "gyro", "phase_s", "phase_s = 0.002", "gyro.phase_s"},
        BadScenario{"JitterTooLarge", "simulation", "timestamp_jitter_s",
                    "timestamp_jitter_s = 0.5", "simulation.timestamp_jitter_s"},
        BadScenario{"SyntaxError", "simulation", "duration_s", "duration_s = = 1.0", ""},
        BadScenario{"SyntaxErrorUnterminatedString", "simulation", "name", "name = \"abc", ""}),
    [](const ::testing::TestParamInfo<BadScenario>& i) { return i.param.name; });

TEST(CliSimulate, MissingScenarioIsAFailure) {
  TempDir dir;
  const RunResult r = run_spinroll({"simulate", dir.file("nope.toml"), "-o", dir.file("log.csv")});
  EXPECT_EQ(r.status, 1) << r;
  EXPECT_TRUE(dir.entries().empty());
}

// ---------------------------------------------------------------------------------------
// spinroll evaluate

/// A flat JSON object (string, number, true/false/null values): enough to check the
/// output of `evaluate --json` strictly. Returns nothing when the text is not one.
struct JsonValue {
  bool is_string{false};
  std::string text;  ///< the string's contents, or the literal as written
};

std::optional<std::map<std::string, JsonValue>> parse_flat_json(std::string_view s) {
  std::size_t i = 0;
  const auto ws = [&] {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\n' || s[i] == '\r')) ++i;
  };
  const auto read_string = [&](std::string& out) {
    if (i >= s.size() || s[i] != '"') return false;
    for (++i; i < s.size() && s[i] != '"'; ++i) {
      if (s[i] == '\\') return false;  // no escapes expected in these keys and values
      out += s[i];
    }
    if (i >= s.size()) return false;
    ++i;
    return true;
  };
  std::map<std::string, JsonValue> obj;
  ws();
  if (i >= s.size() || s[i] != '{') return std::nullopt;
  ++i;
  ws();
  if (i < s.size() && s[i] == '}') {
    ++i;
  } else {
    for (;;) {
      ws();
      std::string key;
      if (!read_string(key)) return std::nullopt;
      if (obj.count(key)) return std::nullopt;  // duplicate key
      ws();
      if (i >= s.size() || s[i] != ':') return std::nullopt;
      ++i;
      ws();
      JsonValue v;
      if (i < s.size() && s[i] == '"') {
        v.is_string = true;
        if (!read_string(v.text)) return std::nullopt;
      } else {
        const std::size_t start = i;
        while (i < s.size() &&
               std::string_view("+-.0123456789eEtruefalsn").find(s[i]) != std::string_view::npos)
          ++i;
        v.text = std::string(s.substr(start, i - start));
        if (v.text != "true" && v.text != "false" && v.text != "null") {
          static const std::regex json_number(R"(-?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?)");
          if (!std::regex_match(v.text, json_number)) return std::nullopt;
        }
      }
      obj[key] = v;
      ws();
      if (i < s.size() && s[i] == ',') {
        ++i;
        continue;
      }
      if (i < s.size() && s[i] == '}') {
        ++i;
        break;
      }
      return std::nullopt;
    }
  }
  ws();
  if (i != s.size()) return std::nullopt;
  return obj;
}

class CliEvaluate : public ::testing::Test {
 protected:
  /// Simulates `duration_s` at `rate_hz` and estimates it.
  void make(double duration_s, double rate_hz) {
    write_file(dir_.file("s.toml"), scenario_text(duration_s, rate_hz, 5));
    const RunResult sim =
        run_spinroll({"simulate", dir_.file("s.toml"), "-o", dir_.file("log.csv")});
    ASSERT_EQ(sim.status, 0) << sim;
    const RunResult est =
        run_spinroll({"estimate", dir_.file("log.csv"), "-o", dir_.file("est.csv")});
    ASSERT_EQ(est.status, 0) << est;
  }
  /// Rows of the estimate at or after the log's first time stamp plus `settle_s`.
  std::size_t rows_after(double settle_s) {
    const Csv log = parse_csv(read_file(dir_.file("log.csv")));
    const Csv est = parse_csv(read_file(dir_.file("est.csv")));
    const double t0 = *number(log.rows.at(0).at(0));
    std::size_t n = 0;
    for (const auto& row : est.rows)
      if (*number(row[0]) >= t0 + settle_s) ++n;
    return n;
  }
  std::map<std::string, JsonValue> evaluate_json(std::vector<std::string> extra) {
    std::vector<std::string> args{"evaluate", dir_.file("est.csv"), "--truth", dir_.file("log.csv"),
                                  "--json"};
    args.insert(args.end(), extra.begin(), extra.end());
    const RunResult r = run_spinroll(args);
    EXPECT_EQ(r.status, 0) << r;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << "not one line:\n" << r.out;
    const auto obj = parse_flat_json(r.out);
    EXPECT_TRUE(obj.has_value()) << "not one JSON object:\n" << r.out;
    return obj.value_or(std::map<std::string, JsonValue>{});
  }
  TempDir dir_;
};

double json_number(const std::map<std::string, JsonValue>& obj, const std::string& key) {
  const auto it = obj.find(key);
  if (it == obj.end() || it->second.is_string) {
    ADD_FAILURE() << "no number '" << key << "'";
    return std::nan("");
  }
  return std::strtod(it->second.text.c_str(), nullptr);
}

TEST_F(CliEvaluate, JsonHasTheContractKeys) {
  make(3.0, 1000.0);
  const auto obj = evaluate_json({"--settle", "1"});
  for (const char* key :
       {"reference", "settle_s", "samples", "offset_deg", "rms_deg", "max_deg", "raw_rms_deg",
        "raw_max_deg", "gyro_bias_error", "gyro_scale_error_error"})
    EXPECT_EQ(obj.count(key), 1u) << key;
  ASSERT_EQ(obj.count("reference"), 1u);
  EXPECT_TRUE(obj.at("reference").is_string);
  EXPECT_EQ(obj.at("reference").text, "truth");
  EXPECT_EQ(json_number(obj, "settle_s"), 1.0);
  EXPECT_EQ(json_number(obj, "samples"), static_cast<double>(rows_after(1.0)));
  for (const char* key : {"offset_deg", "rms_deg", "max_deg", "raw_rms_deg", "raw_max_deg",
                          "gyro_bias_error", "gyro_scale_error_error"})
    EXPECT_TRUE(std::isfinite(json_number(obj, key))) << key;
  EXPECT_GE(json_number(obj, "max_deg"), json_number(obj, "rms_deg"));
  EXPECT_GE(json_number(obj, "raw_max_deg"), json_number(obj, "raw_rms_deg"));
  EXPECT_GE(json_number(obj, "rms_deg"), 0.0);
  EXPECT_LT(std::fabs(json_number(obj, "offset_deg")), 180.0);
}

TEST_F(CliEvaluate, DefaultSettleIsTenSeconds) {
  make(11.0, 200.0);
  const auto obj = evaluate_json({});
  EXPECT_EQ(json_number(obj, "settle_s"), 10.0);
  EXPECT_EQ(json_number(obj, "samples"), static_cast<double>(rows_after(10.0)));
  EXPECT_GE(rows_after(10.0), 200u);
  EXPECT_LE(rows_after(10.0), 201u);
}

TEST_F(CliEvaluate, AgainstTheEncoder) {
  SyntheticOptions o;
  o.rows = 3000;
  o.encoder = true;
  write_file(dir_.file("log.csv"), synthetic_log(o).text);
  const RunResult est =
      run_spinroll({"estimate", dir_.file("log.csv"), "-o", dir_.file("est.csv")});
  ASSERT_EQ(est.status, 0) << est;
  const auto obj = evaluate_json({"--settle", "0.5"});
  ASSERT_EQ(obj.count("reference"), 1u);
  EXPECT_EQ(obj.at("reference").text, "encoder");
  EXPECT_GT(json_number(obj, "samples"), 50.0);
  for (const char* key : {"offset_deg", "rms_deg", "max_deg", "raw_rms_deg", "raw_max_deg"})
    EXPECT_TRUE(std::isfinite(json_number(obj, key))) << key;
}

TEST_F(CliEvaluate, EstimateTimeNotInTheLog) {
  make(2.0, 1000.0);
  // Move the estimate row at line 101 to a time between two log rows.
  std::vector<std::string> lines = split_lines(read_file(dir_.file("est.csv")));
  ASSERT_GT(lines.size(), 200u);
  const std::size_t bad_line = 101;
  auto cells = split_cells(lines[bad_line - 1]);
  cells[0] = shortest(*number(cells[0]) + 0.0005);
  std::string row;
  for (std::size_t i = 0; i < cells.size(); ++i) row += (i ? "," : "") + cells[i];
  lines[bad_line - 1] = row;
  std::string text;
  for (const auto& l : lines) text += l + "\n";
  write_file(dir_.file("est.csv"), text);

  const RunResult r = run_spinroll({"evaluate", dir_.file("est.csv"), "--truth",
                                    dir_.file("log.csv"), "--json", "--settle", "0"});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_TRUE(names_location(r.err, dir_.file("est.csv"), bad_line, 1));
  EXPECT_TRUE(r.out.empty()) << r;
}

TEST_F(CliEvaluate, EstimateBeyondTheEndOfTheLog) {
  make(1.0, 1000.0);
  std::string text = read_file(dir_.file("est.csv"));
  const std::size_t lines = split_lines(text).size();
  text += "5,0,0,150,0,0,0.01,0,0,0\n";
  write_file(dir_.file("est.csv"), text);
  const RunResult r = run_spinroll(
      {"evaluate", dir_.file("est.csv"), "--truth", dir_.file("log.csv"), "--settle", "0"});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_TRUE(names_location(r.err, dir_.file("est.csv"), lines + 1, 1));
}

TEST_F(CliEvaluate, BadEstimateFile) {
  make(1.0, 1000.0);
  std::string text = read_file(dir_.file("est.csv"));
  const std::size_t lines = split_lines(text).size();
  text += "1.5,0,inf,150,0,0,0.01,0,0,0\n";  // roll_unwrapped, the column evaluate reads
  write_file(dir_.file("est.csv"), text);
  const RunResult r = run_spinroll(
      {"evaluate", dir_.file("est.csv"), "--truth", dir_.file("log.csv"), "--settle", "0"});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_TRUE(names_location(r.err, dir_.file("est.csv"), lines + 1, 3));
}

}  // namespace
}  // namespace spinroll::test
