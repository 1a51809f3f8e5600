// The inputs and outputs of the tests that run `spinroll estimate`, `simulate` and `evaluate`
// (tests/cli/): the repository's paper scenario shortened, TOML lines changed, a synthetic
// sensor log, and the reading and checking of an estimate against docs/formats.md section 3.
#pragma once

#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <optional>
#include <random>
#include <regex>
#include <string>
#include <string_view>
#include <vector>

#include "cli_helpers.hpp"

namespace spinroll::test::cli {

inline constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------------------------------
// Inputs

inline std::string shortest(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

/// A TOML text with one line changed: `line` is the 1-based line of the change.
struct EditedToml {
  std::string text;
  std::size_t line{0};
};

inline std::string toml_key_of(const std::string& line) {
  const std::size_t eq = line.find('=');
  if (eq == std::string::npos || line.find('#') < eq) return {};
  std::string key = line.substr(0, eq);
  while (!key.empty() && (key.back() == ' ' || key.back() == '\t')) key.pop_back();
  while (!key.empty() && (key.front() == ' ' || key.front() == '\t')) key.erase(0, 1);
  return key;
}

/// Replaces the line of `key` in table [section] with `replacement`; inserts it right
/// after the table's header when the key is absent. Fails when there is no such table.
inline EditedToml set_toml_key(const std::string& text, const std::string& section,
                               const std::string& key, const std::string& replacement) {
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
inline std::string scenario_text(double duration_s, double rate_hz = 1000.0,
                                 std::uint64_t seed = 1) {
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
inline std::string fmt_number(double v, char conversion, int precision) {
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
inline SyntheticLog synthetic_log(const SyntheticOptions& o) {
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

inline const std::vector<std::string> kContractColumns = {
    "t", "roll", "roll_unwrapped", "rate", "gyro_bias", "gyro_scale_error", "roll_sigma"};

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};

inline Csv parse_csv(const std::string& text) {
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

inline std::ptrdiff_t column_of(const Csv& csv, std::string_view name) {
  for (std::size_t i = 0; i < csv.header.size(); ++i)
    if (csv.header[i] == name) return static_cast<std::ptrdiff_t>(i);
  return -1;
}

/// The number in a cell: strtod over the whole cell (spaces around allowed).
inline std::optional<double> number(const std::string& cell) {
  const char* begin = cell.c_str();
  char* end = nullptr;
  const double v = std::strtod(begin, &end);
  if (end == begin) return std::nullopt;
  while (*end == ' ' || *end == '\t') ++end;
  if (*end != '\0' || !std::isfinite(v)) return std::nullopt;
  return v;
}

/// Checks the estimate against docs/formats.md section 3 and parses it into `csv`.
inline void check_estimate_file(const std::string& path, Csv& csv) {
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
inline ::testing::AssertionResult names_location(const std::string& err, const std::string& path,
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

inline std::size_t count_lines_containing(const std::string& text, std::string_view what) {
  std::size_t n = 0;
  for (const std::string& line : split_lines(text))
    if (line.find(what) != std::string::npos) ++n;
  return n;
}

/// No temporary output file (`*.tmp.*`) left in the directory.
inline ::testing::AssertionResult no_temp_files(const TempDir& dir) {
  for (const std::string& name : dir.entries())
    if (name.find(".tmp.") != std::string::npos)
      return ::testing::AssertionFailure() << "temporary file left behind: " << name;
  return ::testing::AssertionSuccess();
}

inline const std::string kPrevious = "previous output, must survive a failed run\n1,2,3\n";

}  // namespace spinroll::test::cli
