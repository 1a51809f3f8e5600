// Tests of `spinroll campaign`: the campaign file's rules, runs.csv byte for byte the same
// for any number of threads, MPI ranks and merged shards, one run reproduced by hand with
// simulate, estimate and evaluate, and a campaign cut short taken up where it stopped.
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>
#include <regex>
#include <string>
#include <vector>

#include "cli_helpers.hpp"
#include "spinroll/campaign/campaign.hpp"
#include "spinroll/campaign/results.hpp"
#include "spinroll/campaign/runner.hpp"

namespace spinroll::test {
namespace {

std::string paper_scenario() {
  return source_dir() + "/scenarios/paper-fig3-magnetometer.toml";
}
std::string wmm_file() {
  return source_dir() + "/data/wmm2025/WMM.COF";
}

/// A campaign of short runs of the paper's scenario: 14 s, scored after 10 s.
std::string short_campaign(const std::string& seeds, const std::string& grid = "") {
  return "[campaign]\nscenario = \"" + paper_scenario() + "\"\nseeds = " + seeds +
         "\nsettle_s = 10.0\n\n[grid]\nsimulation.duration_s = [14.0]\n" + grid;
}

std::map<std::string, std::string> row_of(const std::string& runs_csv, std::size_t row) {
  const auto lines = split_lines(runs_csv);
  EXPECT_GT(lines.size(), row + 2);
  const auto header = split_cells(lines.at(1));
  const auto cells = split_cells(lines.at(row + 2));
  std::map<std::string, std::string> out;
  for (std::size_t i = 0; i < header.size() && i < cells.size(); ++i) out[header[i]] = cells[i];
  return out;
}

double number(const std::string& text) {
  double v = std::nan("");
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  EXPECT_EQ(r.ec, std::errc{}) << text;
  return v;
}

/// A number of `evaluate --json`'s object.
double json_number(const std::string& json, const std::string& key) {
  const std::regex re("\"" + key + "\": ([-0-9.eE+]+)");
  std::smatch m;
  EXPECT_TRUE(std::regex_search(json, m, re)) << key << " in " << json;
  return m.size() > 1 ? number(m[1].str()) : std::nan("");
}

RunResult run_campaign(const std::vector<std::string>& args) {
  std::vector<std::string> full{spinroll_binary(), "campaign"};
  full.insert(full.end(), args.begin(), args.end());
  return run_program(full, 600);
}

// ---------------------------------------------------------------------------------------
// The campaign file

TEST(CampaignFile, GridPointsTimesSeeds) {
  TempDir dir;
  write_file(dir.file("c.toml"),
             "[campaign]\nscenario = \"" + paper_scenario() +
                 "\"\nseeds = [5, 7, 9]\n[grid]\ngyro.bias_rad_s = [0.01, 0.02]\n"
                 "\"magnetometer.noise_relative\" = [0.01, 0.02]\n");
  campaign::Campaign c;
  const auto e = campaign::load_campaign(dir.file("c.toml"), wmm_file(), c);
  ASSERT_FALSE(e) << e->to_string();
  EXPECT_EQ(c.runs(), 12u);
  ASSERT_EQ(c.grid_keys,
            (std::vector<std::string>{"gyro.bias_rad_s", "magnetometer.noise_relative"}));
  ASSERT_EQ(c.points.size(), 4u);
  EXPECT_EQ(c.points[1].cells, (std::vector<std::string>{"0.01", "0.02"}));
  EXPECT_EQ(c.points[2].scenario.gyro.bias_rad_s, 0.02);
  EXPECT_EQ(c.points[2].scenario.magnetometer.noise_relative, 0.01);
  EXPECT_EQ(c.seed_of(4), 7u);
  EXPECT_EQ(c.point_of(4), 1u);
}

TEST(CampaignFile, AGridValueOutOfRangeIsReportedWhereItIsWritten) {
  TempDir dir;
  write_file(dir.file("c.toml"), "[campaign]\nscenario = \"" + paper_scenario() +
                                     "\"\n[grid]\ngyro.scale_error = [0.0,\n  -5.0]\n");
  campaign::Campaign c;
  const auto e = campaign::load_campaign(dir.file("c.toml"), wmm_file(), c);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->file, dir.file("c.toml"));
  EXPECT_EQ(e->line, 5u);
  EXPECT_EQ(e->kind, io::Error::Kind::data);
  EXPECT_NE(e->message.find("gyro.scale_error"), std::string::npos) << e->message;
}

TEST(CampaignFile, AGridValueReplacesTheScenariosUnderEitherName) {
  // The scenario writes the gyro's range under its first name; the grid under its name with
  // the unit, once with a datasheet unit.
  TempDir dir;
  write_file(dir.file("s.toml"), "[simulation]\nduration_s = 1.0\n[gyro]\nrange = 30.0\n");
  write_file(dir.file("c.toml"),
             "[campaign]\nscenario = \"s.toml\"\nsettle_s = 0.5\n[grid]\n"
             "gyro.range_rad_s = [10.0, \"1000 deg/s\"]\n");
  campaign::Campaign c;
  const auto e = campaign::load_campaign(dir.file("c.toml"), wmm_file(), c);
  ASSERT_FALSE(e) << e->to_string();
  ASSERT_EQ(c.points.size(), 2u);
  EXPECT_EQ(c.points[0].scenario.gyro.chain.range, 10.0);
  EXPECT_NEAR(c.points[1].scenario.gyro.chain.range, 1000.0 * std::numbers::pi / 180.0, 1e-12);
}

TEST(CampaignFile, UnknownKeysAndBadSeedsAreErrors) {
  TempDir dir;
  const auto load = [&](const std::string& text) {
    write_file(dir.file("c.toml"), text);
    campaign::Campaign c;
    return campaign::load_campaign(dir.file("c.toml"), wmm_file(), c);
  };
  const std::string head = "[campaign]\nscenario = \"" + paper_scenario() + "\"\n";
  auto e = load(head + "[grid]\ngyro.no_such_key = [1.0]\n");
  ASSERT_TRUE(e);
  EXPECT_NE(e->message.find("gyro.no_such_key"), std::string::npos) << e->to_string();
  EXPECT_EQ(e->file, dir.file("c.toml"));
  e = load(head + "seeds = [1, 2, 1]\n");
  ASSERT_TRUE(e);
  EXPECT_EQ(e->line, 3u);
  e = load(head + "seedz = 3\n");
  ASSERT_TRUE(e);
  EXPECT_NE(e->message.find("campaign.seedz"), std::string::npos);
  e = load(head + "settle_s = 100.0\n");
  ASSERT_TRUE(e);
  EXPECT_NE(e->message.find("duration_s"), std::string::npos);
  e = load("[campaign]\nseeds = 3\n");
  ASSERT_TRUE(e);
  EXPECT_NE(e->message.find("campaign.scenario"), std::string::npos);
}

TEST(CampaignFile, ReadsNoFileWithoutBound) {
  // /dev/zero as the campaign, as its scenario, and a results file that is a link to it:
  // each refused at once (they grew 0.5-1 GB a second), with exit 3 and the file named.
  TempDir dir;
  const auto expect_refused = [&](const std::vector<std::string>& args, const std::string& what) {
    const RunResult r = run_spinroll(args);
    EXPECT_EQ(r.status, 3) << r;
    EXPECT_NE(r.err.find(what), std::string::npos) << r;
  };
  expect_refused({"campaign", "/dev/zero", "-o", dir.file("a")}, "larger than 16 MiB");
  write_file(dir.file("zero.toml"), "[campaign]\nscenario = \"/dev/zero\"\nseeds = 1\n");
  expect_refused({"campaign", dir.file("zero.toml"), "-o", dir.file("b")}, "larger than 16 MiB");
  write_file(dir.file("c.toml"), "[campaign]\nscenario = \"" + source_dir() +
                                     "/scenarios/paper-fig3-magnetometer.toml\"\nseeds = 1\n");
  std::filesystem::create_directory(dir.file("out"));
  std::filesystem::create_symlink("/dev/zero", dir.file("out/runs.csv"));
  expect_refused({"campaign", dir.file("c.toml"), "-o", dir.file("out")}, "not a regular file");
}

TEST(CampaignResults, ALineReadsBackAsItWasWritten) {
  campaign::ResultsHeader h;
  h.fingerprint = 0x0123456789abcdefull;
  h.runs = 10;
  h.settle_s = 10;
  h.grid_keys = {"light.source_angle_deg", "simulation.name"};
  campaign::Record r;
  r.run = 3;
  r.seed = 42;
  r.cells = {"[1 2.5]", "a, \"quoted\" name"};
  r.status = campaign::RunStatus::diverged;
  r.samples = 1234;
  r.rms_deg = 0.1 + 0.2;
  r.max_deg = 12.5;
  r.offset_deg = -1e-300;
  r.gyro_bias_error = 1.0 / 3.0;
  r.nees_series = {1.25, campaign::kNaN, 3e-7};
  const std::string text = campaign::format_header(h) + campaign::format_record(r);
  campaign::ResultsHeader h2;
  std::vector<campaign::Record> back;
  const auto e = campaign::parse_results(text, "t", false, h2, back);
  ASSERT_FALSE(e) << e->to_string();
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(h2.fingerprint, h.fingerprint);
  EXPECT_EQ(h2.grid_keys, h.grid_keys);
  EXPECT_EQ(back[0].cells, r.cells);
  EXPECT_EQ(back[0].rms_deg, r.rms_deg);
  EXPECT_EQ(back[0].offset_deg, r.offset_deg);
  EXPECT_EQ(back[0].gyro_bias_error, r.gyro_bias_error);
  EXPECT_TRUE(std::isnan(back[0].gyro_scale_error_error));
  EXPECT_EQ(back[0].status, campaign::RunStatus::diverged);
  ASSERT_EQ(back[0].nees_series.size(), 3u);
  EXPECT_TRUE(std::isnan(back[0].nees_series[1]));
  EXPECT_EQ(campaign::format_header(h2) + campaign::format_record(back[0]), text);
  // A torn last line is an error, except in a journal.
  const std::string torn = text + "4,43,[1 2.5],x,0.1";
  EXPECT_TRUE(campaign::parse_results(torn, "t", false, h2, back));
  EXPECT_FALSE(campaign::parse_results(torn, "t", true, h2, back));
  EXPECT_EQ(back.size(), 1u);
}

TEST(CampaignResults, SummaryPercentilesAndBounds) {
  campaign::ResultsHeader h;
  h.runs = 5;
  std::vector<campaign::Record> rs(5);
  for (std::size_t i = 0; i < rs.size(); ++i) {
    rs[i].run = i;
    rs[i].status = campaign::RunStatus::ok;
    rs[i].rms_deg = static_cast<double>(i + 1);  // 1..5
    rs[i].roll_nees_mean = 1.0;
    rs[i].nees_series = {static_cast<double>(i)};
  }
  rs[4].status = campaign::RunStatus::failed;
  const auto points = campaign::summarise(h, rs);
  ASSERT_EQ(points.size(), 1u);
  EXPECT_EQ(points[0].runs, 5u);
  EXPECT_EQ(points[0].failed, 1u);
  EXPECT_DOUBLE_EQ(points[0].rms_p50, 2.5);         // of 1, 2, 3, 4
  EXPECT_DOUBLE_EQ(points[0].rms_p95, 3.0 + 0.85);  // 3 * 0.95 = 2.85 between the 3rd and 4th
  EXPECT_DOUBLE_EQ(points[0].rms_max, 4.0);
  EXPECT_DOUBLE_EQ(points[0].nees_over_time[0], 1.5);
  // chi-square(4)/4 two-sided 95 %: [0.121, 2.786]; Wilson-Hilferty is within 2 % there.
  EXPECT_NEAR(points[0].nees_lo, 0.121, 0.01);
  EXPECT_NEAR(points[0].nees_hi, 2.786, 0.05);
}

// ---------------------------------------------------------------------------------------
// The command

class CampaignCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    write_file(dir_.file("c.toml"), short_campaign("3", "gyro.bias_rad_s = [0.01, 0.03]\n"));
  }
  std::string campaign_file() const { return dir_.file("c.toml"); }
  std::string out(const std::string& name) const { return dir_.file(name); }
  TempDir dir_;
};

TEST_F(CampaignCommand, RunsCsvIsTheSameForAnyThreadsRanksAndShards) {
  const auto one = run_campaign({campaign_file(), "-o", out("j1"), "-j", "1"});
  ASSERT_EQ(one.status, 0) << one;
  const std::string reference = read_file(out("j1/runs.csv"));
  const auto lines = split_lines(reference);
  ASSERT_EQ(lines.size(), 2u + 6u);
  for (std::size_t i = 2; i < lines.size(); ++i)
    EXPECT_NE(lines[i].find(",ok,"), std::string::npos) << lines[i];
  for (const char* f : {"summary.json", "summary.csv", "rms.png", "nees.png"})
    EXPECT_TRUE(file_exists(out(std::string("j1/") + f))) << f;
  // No journal is left once the outputs are written.
  for (const auto& e : std::filesystem::directory_iterator(out("j1")))
    EXPECT_EQ(e.path().filename().string().find("journal"), std::string::npos) << e.path();

  const auto two = run_campaign({campaign_file(), "-o", out("j2"), "-j", "2"});
  ASSERT_EQ(two.status, 0) << two;
  EXPECT_EQ(read_file(out("j2/runs.csv")), reference);
  EXPECT_EQ(read_file(out("j2/summary.json")), read_file(out("j1/summary.json")));

  for (int k = 1; k <= 3; ++k) {
    const auto s =
        run_campaign({campaign_file(), "-o", out("shards"), "--shard", std::to_string(k) + "/3"});
    ASSERT_EQ(s.status, 0) << s;
  }
  EXPECT_FALSE(file_exists(out("shards/runs.csv")));
  const auto merged = run_program({spinroll_binary(), "campaign", "merge", out("shards")});
  ASSERT_EQ(merged.status, 0) << merged;
  EXPECT_EQ(read_file(out("shards/runs.csv")), reference);
  EXPECT_EQ(read_file(out("shards/summary.json")), read_file(out("j1/summary.json")));
  EXPECT_EQ(read_file(out("shards/summary.csv")), read_file(out("j1/summary.csv")));
}

TEST_F(CampaignCommand, SlurmArrayVariablesChooseTheShard) {
  ::setenv("SLURM_ARRAY_TASK_ID", "5", 1);
  ::setenv("SLURM_ARRAY_TASK_MIN", "4", 1);
  ::setenv("SLURM_ARRAY_TASK_COUNT", "3", 1);
  const auto r = run_campaign({campaign_file(), "-o", out("slurm")});
  ::unsetenv("SLURM_ARRAY_TASK_ID");
  ::unsetenv("SLURM_ARRAY_TASK_MIN");
  ::unsetenv("SLURM_ARRAY_TASK_COUNT");
  ASSERT_EQ(r.status, 0) << r;
  const auto lines = split_lines(read_file(out("slurm/shard-2-of-3.csv")));
  ASSERT_EQ(lines.size(), 2u + 2u);
  EXPECT_EQ(lines[2].substr(0, 2), "1,");
  EXPECT_EQ(lines[3].substr(0, 2), "4,");
  EXPECT_NE(lines[0].find("shard=2/3"), std::string::npos);
}

TEST_F(CampaignCommand, MpirunWithTwoRanksWritesTheSameRunsCsv) {
#ifndef SPINROLL_HAVE_MPI
  GTEST_SKIP() << "built without MPI";
#else
  const auto one = run_campaign({campaign_file(), "-o", out("j1"), "-j", "2"});
  ASSERT_EQ(one.status, 0) << one;
  const auto r = run_program({MPIRUN, "--allow-run-as-root", "--oversubscribe", "-np", "2",
                              spinroll_binary(), "campaign", campaign_file(), "-o", out("mpi")},
                             600);
  ASSERT_EQ(r.status, 0) << r;
  EXPECT_EQ(read_file(out("mpi/runs.csv")), read_file(out("j1/runs.csv")));
  EXPECT_EQ(read_file(out("mpi/summary.json")), read_file(out("j1/summary.json")));
  for (const auto& e : std::filesystem::directory_iterator(out("mpi")))
    EXPECT_EQ(e.path().filename().string().find("journal"), std::string::npos) << e.path();
#endif
}

TEST_F(CampaignCommand, ARunReproducedByHandGivesTheSameFigures) {
  // The campaign's second run (bias 0.01 rad/s, seed 2), made by hand from a scenario file
  // with the grid's values.
  const auto c = run_campaign({campaign_file(), "-o", out("c"), "-j", "2"});
  ASSERT_EQ(c.status, 0) << c;
  const auto row = row_of(read_file(out("c/runs.csv")), 1);
  ASSERT_EQ(row.at("seed"), "2");
  ASSERT_EQ(row.at("gyro.bias_rad_s"), "0.01");
  std::string scenario = read_file(paper_scenario());
  scenario = std::regex_replace(scenario, std::regex("duration_s = 60.0"), "duration_s = 14.0");
  ASSERT_NE(scenario.find("duration_s = 14.0"), std::string::npos);
  write_file(out("s.toml"), scenario);
  auto r = run_spinroll({"simulate", out("s.toml"), "-o", out("log.csv"), "--seed", "2"});
  ASSERT_EQ(r.status, 0) << r;
  r = run_spinroll({"estimate", out("log.csv"), "-o", out("est.csv")});
  ASSERT_EQ(r.status, 0) << r;
  r = run_spinroll(
      {"evaluate", out("est.csv"), "--truth", out("log.csv"), "--json", "--settle", "10"});
  ASSERT_EQ(r.status, 0) << r;
  // The estimate file rounds the roll to 1e-9 rad (5.7e-8 deg) and the bias and scale factor
  // to 1e-9: the only differences between the two ways.
  EXPECT_NEAR(number(row.at("rms_deg")), json_number(r.out, "rms_deg"), 1e-7);
  EXPECT_NEAR(number(row.at("max_deg")), json_number(r.out, "max_deg"), 1e-7);
  EXPECT_NEAR(number(row.at("offset_deg")), json_number(r.out, "offset_deg"), 1e-7);
  EXPECT_NEAR(number(row.at("gyro_bias_error")), json_number(r.out, "gyro_bias_error"), 1e-9);
  EXPECT_NEAR(number(row.at("gyro_scale_error_error")),
              json_number(r.out, "gyro_scale_error_error"), 1e-9);
  EXPECT_NEAR(number(row.at("roll_nees_mean")), json_number(r.out, "roll_nees_mean"),
              1e-5 * json_number(r.out, "roll_nees_mean"));
  EXPECT_EQ(number(row.at("samples")), json_number(r.out, "samples"));
  // And not trivially: another seed's run differs by far more.
  const auto other = row_of(read_file(out("c/runs.csv")), 0);
  EXPECT_GT(std::fabs(number(other.at("rms_deg")) - number(row.at("rms_deg"))), 1e-4);
}

TEST_F(CampaignCommand, AResumedCampaignRunsOnlyWhatIsMissing) {
  const auto full = run_campaign({campaign_file(), "-o", out("full"), "-j", "2"});
  ASSERT_EQ(full.status, 0) << full;
  EXPECT_NE(full.out.find("6 run now"), std::string::npos) << full.out;
  const std::string reference = read_file(out("full/runs.csv"));

  // A campaign cut short: its journal holds runs 0, 2 and 5 and half a line.
  const auto lines = split_lines(reference);
  std::filesystem::create_directory(out("cut"));
  write_file(out("cut/journal.csv"), lines[0] + "\n" + lines[1] + "\n" + lines[2] + "\n" +
                                         lines[4] + "\n" + lines[7] + "\n" +
                                         lines[3].substr(0, 20));
  const auto resumed = run_campaign({campaign_file(), "-o", out("cut"), "-j", "2"});
  ASSERT_EQ(resumed.status, 0) << resumed;
  EXPECT_NE(resumed.out.find("3 run now"), std::string::npos) << resumed.out;
  EXPECT_EQ(read_file(out("cut/runs.csv")), reference);
  EXPECT_FALSE(file_exists(out("cut/journal.csv")));

  // Done: running it again runs nothing; more seeds run only the new ones.
  const auto again = run_campaign({campaign_file(), "-o", out("cut")});
  ASSERT_EQ(again.status, 0) << again;
  EXPECT_NE(again.out.find("0 run now"), std::string::npos) << again.out;
  EXPECT_EQ(read_file(out("cut/runs.csv")), reference);
  write_file(campaign_file(), short_campaign("4", "gyro.bias_rad_s = [0.01, 0.03]\n"));
  const auto more = run_campaign({campaign_file(), "-o", out("cut")});
  ASSERT_EQ(more.status, 0) << more;
  EXPECT_NE(more.out.find("8 runs"), std::string::npos) << more.out;
  EXPECT_NE(more.out.find("2 run now"), std::string::npos) << more.out;
  const auto grown = split_lines(read_file(out("cut/runs.csv")));
  ASSERT_EQ(grown.size(), 2u + 8u);
  // Run 4 of the grown campaign (bias 0.03, seed 1) is run 3 of the first, re-indexed.
  EXPECT_EQ(grown[2 + 4].substr(grown[2 + 4].find(',')),
            lines[2 + 3].substr(lines[2 + 3].find(',')));
}

TEST_F(CampaignCommand, ResultsOfAnotherCampaignOrAnotherProgramAreNotOverwritten) {
  const auto first = run_campaign({campaign_file(), "-o", out("d"), "-j", "2"});
  ASSERT_EQ(first.status, 0) << first;
  const std::string before = read_file(out("d/runs.csv"));
  // Another scoring makes another campaign: refused, nothing changed.
  write_file(out("other.toml"),
             std::regex_replace(read_file(campaign_file()), std::regex("settle_s = 10.0"),
                                "settle_s = 11.0"));
  auto r = run_campaign({out("other.toml"), "-o", out("d")});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_NE(r.err.find("another campaign"), std::string::npos) << r.err;
  EXPECT_EQ(read_file(out("d/runs.csv")), before);

  // A runs.csv that is not a campaign's.
  std::filesystem::create_directory(out("e"));
  write_file(out("e/runs.csv"), "my,own\n1,2\n");
  r = run_campaign({campaign_file(), "-o", out("e")});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_EQ(read_file(out("e/runs.csv")), "my,own\n1,2\n");
  EXPECT_FALSE(file_exists(out("e/summary.json")));

  // Merging with a shard missing writes nothing.
  ASSERT_EQ(run_campaign({campaign_file(), "-o", out("m"), "--shard", "1/2"}).status, 0);
  r = run_program({spinroll_binary(), "campaign", "merge", out("m")});
  EXPECT_EQ(r.status, 1) << r;
  EXPECT_NE(r.err.find("shard-2-of-2.csv"), std::string::npos) << r.err;
  EXPECT_FALSE(file_exists(out("m/runs.csv")));

  // Usage errors.
  EXPECT_EQ(run_campaign({campaign_file()}).status, 2);
  EXPECT_EQ(run_campaign({campaign_file(), "-o", out("u"), "--shard", "4/3"}).status, 2);
  EXPECT_EQ(run_campaign({out("missing.toml"), "-o", out("u")}).status, 1);
}

}  // namespace
}  // namespace spinroll::test
