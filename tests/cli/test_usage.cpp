// Usage errors of the `spinroll` command line (docs/formats.md section 5): exit status 2, a
// message, no file written; --help.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cli/inputs_outputs.hpp"

namespace spinroll::test::cli {
namespace {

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

}  // namespace
}  // namespace spinroll::test::cli
