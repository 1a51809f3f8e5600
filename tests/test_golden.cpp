// Golden-output regression: `spinroll estimate` on the committed log
// tests/data/golden-log.csv must reproduce the committed estimate
// tests/data/golden-estimate.csv: the same header, the same number of rows, the same
// time stamps, and every other numeric cell within a tight tolerance. Any change in the
// estimator's numbers therefore shows up here and in review.
//
// When the numbers are MEANT to change (a deliberate change to the filter, its tuning
// or the output format), regenerate the estimate from the repository root with the
// freshly built binary and commit it together with the change, explaining why:
//
//   build/spinroll estimate tests/data/golden-log.csv -o tests/data/golden-estimate.csv
//
// The log itself only needs regenerating if the log format changes (it is input data,
// not simulator output under test); it came from the 3-second scenario beside it:
//
//   build/spinroll simulate tests/data/golden.toml -o tests/data/golden-log.csv --seed 7
//
// (`build/` stands for your build directory.)
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "cli_helpers.hpp"

namespace spinroll::test {
namespace {

const std::string kGoldenLog = source_dir() + "/tests/data/golden-log.csv";
const std::string kGoldenEstimate = source_dir() + "/tests/data/golden-estimate.csv";

/// Absolute tolerance per column. The estimate is written with 9 decimals for angles,
/// bias and scale (12 for sigma), 6 for the rate and the test ratios, so the last
/// decimal plus a rounding margin accepts a last-digit flip and nothing more.
double tolerance(const std::string& column) {
  if (column == "t" || column == "sources") return 0.0;
  if (column == "rate" || column.ends_with("test_ratio")) return 1e-6 + 1e-9;  // 6 decimals
  return 1e-9 + 1e-12;
}

std::optional<double> to_number(const std::string& cell) {
  const char* begin = cell.c_str();
  char* end = nullptr;
  const double v = std::strtod(begin, &end);
  if (end == begin || *end != '\0') return std::nullopt;
  return v;
}

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<std::size_t> lines;  ///< physical line of each row
};

Table read_table(const std::string& text) {
  Table t;
  const std::vector<std::string> lines = split_lines(text);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].empty() || lines[i].front() == '#') continue;
    if (t.header.empty()) {
      t.header = split_cells(lines[i]);
    } else {
      t.rows.push_back(split_cells(lines[i]));
      t.lines.push_back(i + 1);
    }
  }
  return t;
}

TEST(Golden, FilesArePresentAndSmall) {
  ASSERT_TRUE(file_exists(kGoldenLog)) << kGoldenLog;
  ASSERT_TRUE(file_exists(kGoldenEstimate)) << kGoldenEstimate;
  const std::size_t log_size = read_file(kGoldenLog).size();
  const std::size_t est_size = read_file(kGoldenEstimate).size();
  EXPECT_LT(log_size + est_size, 400u * 1000u) << "keep the golden files small";
  EXPECT_GT(est_size, 10000u) << "the golden estimate is suspiciously small";
}

TEST(Golden, EstimateMatchesTheCommittedResult) {
  TempDir dir;
  const std::string out = dir.file("estimate.csv");
  const RunResult r = run_spinroll({"estimate", kGoldenLog, "-o", out});
  ASSERT_EQ(r.status, 0) << r;

  const Table want = read_table(read_file(kGoldenEstimate));
  const Table got = read_table(read_file(out));
  ASSERT_FALSE(want.header.empty()) << kGoldenEstimate << " has no header";
  ASSERT_EQ(got.header, want.header) << "the estimate's columns changed";
  ASSERT_EQ(got.rows.size(), want.rows.size()) << "the number of estimate rows changed";

  std::size_t differing = 0;
  std::ostringstream first;
  double worst = 0.0;
  std::string worst_where;
  for (std::size_t i = 0; i < want.rows.size(); ++i) {
    const auto& w = want.rows[i];
    const auto& g = got.rows[i];
    ASSERT_EQ(g.size(), want.header.size()) << "output line " << got.lines[i];
    ASSERT_EQ(w.size(), want.header.size()) << kGoldenEstimate << ":" << want.lines[i];
    for (std::size_t c = 0; c < w.size(); ++c) {
      const std::string& name = want.header[c];
      bool same = false;
      double diff = 0.0;
      if (name == "health") {  // a word: the same word
        same = w[c] == g[c];
      } else if (w[c].empty() || g[c].empty()) {
        same = w[c].empty() && g[c].empty();
      } else {
        const std::optional<double> a = to_number(w[c]);
        const std::optional<double> b = to_number(g[c]);
        ASSERT_TRUE(a) << kGoldenEstimate << ":" << want.lines[i] << " column " << name
                       << ": not a number '" << w[c] << "'";
        ASSERT_TRUE(b) << "output line " << got.lines[i] << " column " << name << ": not a number '"
                       << g[c] << "'";
        diff = std::fabs(*a - *b);
        if (name == "roll") {  // wrapped: a flip between -pi and pi is no difference
          diff = std::fabs(std::remainder(*a - *b, 2.0 * std::numbers::pi));
        }
        same = diff <= tolerance(name);
      }
      if (same) continue;
      if (differing == 0) {
        first << "first difference: row " << i + 1 << " (golden line " << want.lines[i]
              << ", t = " << w[0] << "), column " << c + 1 << " '" << name << "': golden '" << w[c]
              << "', now '" << g[c] << "'";
        if (diff > 0.0) first << ", difference " << diff << " > tolerance " << tolerance(name);
      }
      ++differing;
      if (diff > worst) {
        worst = diff;
        worst_where = "row " + std::to_string(i + 1) + " column '" + name + "'";
      }
    }
  }
  EXPECT_EQ(differing, 0u) << first.str() << "\n"
                           << differing << " cells differ; largest difference " << worst << " at "
                           << worst_where
                           << "\nIf the change is intended, regenerate the golden estimate "
                              "(see the top of tests/test_golden.cpp).";
}

}  // namespace
}  // namespace spinroll::test
