// Scoring against the reference encoder (docs/formats.md section 5) on a simulated bench log:
// edges captured by the logger or a sampled count, against the truth-based score, and
// missed and doubled counts found and corrected.
#include <gtest/gtest.h>

#include <cmath>
#include <regex>
#include <string>

#include "cli_helpers.hpp"

namespace spinroll {
namespace {

using test::read_file;
using test::run_spinroll;
using test::split_cells;
using test::split_lines;
using test::write_file;

/// The number after "key": in a one-line JSON object.
double json_value(const std::string& json, const std::string& key) {
  const std::regex re("\"" + key + "\": (-?[0-9.eE+-]+)");
  std::smatch m;
  if (!std::regex_search(json, m, re)) {
    ADD_FAILURE() << "no " << key << " in " << json;
    return std::nan("");
  }
  return std::stod(m[1].str());
}

class EncoderEvaluation : public ::testing::Test {
 protected:
  /// The bench scenario, 20 s, with the encoder captured at edges or sampled at 10 kHz.
  void make(bool edges) {
    std::string scenario = read_file(test::source_dir() + "/scenarios/bench-7000-10000dps.toml");
    const auto replace = [&](const std::string& from, const std::string& to) {
      const auto at = scenario.find(from);
      ASSERT_NE(at, std::string::npos) << from;
      scenario.replace(at, from.size(), to);
    };
    replace("duration_s = 60.0", "duration_s = 20.0");
    if (!edges) replace("mode = \"edges\"", "mode = \"sampled\"\nrate_hz = 10000.0");
    write_file(dir_.file("bench.toml"), scenario);
    const auto sim =
        run_spinroll({"simulate", dir_.file("bench.toml"), "-o", dir_.file("log.csv")});
    ASSERT_EQ(sim.status, 0) << sim;
    const auto est = run_spinroll({"estimate", dir_.file("log.csv"), "-o", dir_.file("est.csv")});
    ASSERT_EQ(est.status, 0) << est;
  }
  std::string evaluate(const std::string& reference, const std::string& log = "log.csv") {
    const auto r = run_spinroll({"evaluate", dir_.file("est.csv"), "--truth", dir_.file(log),
                                 "--reference", reference, "--json"});
    EXPECT_EQ(r.status, 0) << r;
    return r.out;
  }
  test::TempDir dir_;
};

TEST_F(EncoderEvaluation, CapturedEdgesAgreeWithTheTruth) {
  make(/*edges=*/true);
  const std::string truth = evaluate("truth");
  const std::string enc = evaluate("encoder");
  EXPECT_EQ(json_value(enc, "encoder_anomalies"), 0.0);
  EXPECT_EQ(json_value(enc, "encoder_unscored"), 0.0);
  EXPECT_GT(json_value(enc, "samples"), 4000.0);  // 24 edges per revolution over 10 s
  // Exact edge times: the two scores differ by the edge jitter (1 us, 0.01 deg at this
  // rate) and by sampling the error at the edges instead of every row.
  EXPECT_NEAR(json_value(enc, "rms_deg"), json_value(truth, "rms_deg"), 0.02);
  // The encoder's zero is 7 deg from the roll's.
  EXPECT_NEAR(json_value(enc, "offset_deg") - json_value(truth, "offset_deg"), 7.0, 0.05);
  EXPECT_NEAR(json_value(enc, "edge_jitter_s"), 1e-6, 0.2e-6);
}

TEST_F(EncoderEvaluation, ASampledEncoderAddsItsHalfInterval) {
  make(/*edges=*/false);
  const std::string truth = evaluate("truth");
  const std::string enc = evaluate("encoder");
  const double h = json_value(enc, "edge_uncertainty_deg");
  EXPECT_GT(h, 0.2);  // 10 kHz at up to 175 rad/s: about 0.5 deg between rows
  EXPECT_LT(h, 0.6);
  // An edge anywhere in the interval around the midpoint: a uniform error of RMS h / sqrt 3.
  const double expected = std::hypot(json_value(truth, "rms_deg"), h / std::sqrt(3.0));
  EXPECT_NEAR(json_value(enc, "rms_deg"), expected, 0.1 * expected);
}

TEST_F(EncoderEvaluation, MissedAndDoubledCountsAreFoundAndCorrected) {
  make(/*edges=*/true);
  const std::string clean = evaluate("encoder");
  // Three edges not counted (no row, every later count one less), one edge counted twice
  // (every later count one more) and one edge row lost (the counts stay), after the
  // settling time.
  const auto lines = split_lines(read_file(dir_.file("log.csv")));
  std::size_t header = 0;
  while (lines[header].rfind("#", 0) == 0) ++header;
  const auto names = split_cells(lines[header]);
  const auto column = [&](const std::string& n) {
    return static_cast<std::size_t>(std::find(names.begin(), names.end(), n) - names.begin());
  };
  const std::size_t t_col = column("t"), enc_col = column("encoder");
  ASSERT_LT(enc_col, names.size());
  std::string out;
  int edge = 0, dropped = 0;
  long shift = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (i <= header) {
      out += lines[i] + "\n";
      continue;
    }
    auto cells = split_cells(lines[i]);
    const double t = std::stod(cells[t_col]);
    const bool edge_row = !cells[enc_col].empty() && cells[(enc_col + 1) % names.size()].empty() &&
                          cells[(enc_col + names.size() - 1) % names.size()].empty();
    if (edge_row && t > 12.0) {
      ++edge;
      if (edge % 1000 == 0 && dropped < 3) {
        ++dropped;
        --shift;
        continue;
      }
      if (edge == 3500) ++shift;
      if (edge == 4200) continue;  // a lost row
    }
    if (!cells[enc_col].empty() && shift != 0)
      cells[enc_col] = std::to_string(std::stol(cells[enc_col]) + shift);
    std::string row;
    for (std::size_t c = 0; c < cells.size(); ++c) row += (c ? "," : "") + cells[c];
    out += row + "\n";
  }
  ASSERT_EQ(dropped, 3);
  ASSERT_EQ(shift, -2);
  write_file(dir_.file("faulty.csv"), out);
  const std::string faulty = evaluate("encoder", "faulty.csv");
  EXPECT_EQ(json_value(faulty, "encoder_missed"), 3.0);
  EXPECT_EQ(json_value(faulty, "encoder_doubled"), 1.0);
  EXPECT_EQ(json_value(faulty, "encoder_anomalies"), 4.0);
  EXPECT_EQ(json_value(faulty, "encoder_lost_rows"), 1.0);
  // Corrected, the score is the clean one (a few edges fewer).
  EXPECT_NEAR(json_value(faulty, "rms_deg"), json_value(clean, "rms_deg"), 0.005);
  EXPECT_NEAR(json_value(faulty, "offset_deg"), json_value(clean, "offset_deg"), 0.01);
}

}  // namespace
}  // namespace spinroll
