// `spinroll simulate` (docs/formats.md section 5): seeds, the log it writes, scenarios with
// an error located at their key's line (exit status 3, no output file).
#include <gtest/gtest.h>

#include <cstddef>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "cli/inputs_outputs.hpp"

namespace spinroll::test::cli {
namespace {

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

}  // namespace
}  // namespace spinroll::test::cli
