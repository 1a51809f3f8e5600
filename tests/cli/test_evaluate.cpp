// `spinroll evaluate` (docs/formats.md section 5): the keys of --json against the truth and
// against the encoder, the default settling time, estimates that do not match the log.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <map>
#include <optional>
#include <regex>
#include <string>
#include <string_view>
#include <vector>

#include "cli/inputs_outputs.hpp"

namespace spinroll::test::cli {
namespace {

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
  text += "5,0,0,150,0,0,0.01,0,0,0,ok\n";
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
}  // namespace spinroll::test::cli
