// The binary estimate (docs/formats.md section 3.5): the same rows and columns as the CSV
// estimate, unrounded; evaluate reads either; a file cut within a record is an error.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "cli_helpers.hpp"
#include "spinroll/io/binary_estimate.hpp"
#include "spinroll/io/csv_reader.hpp"
#include "spinroll/io/estimate_reader.hpp"

namespace spinroll {
namespace {

using test::read_file;
using test::run_spinroll;
using test::TempDir;

class BinaryEstimate : public ::testing::Test {
 protected:
  void SetUp() override {
    // The optical scenario, 5 s of it: magnetometer and light diagnostics both.
    std::string scenario = read_file(test::source_dir() + "/scenarios/paper-fig4-optical.toml");
    const auto at = scenario.find("duration_s = 60.0");
    ASSERT_NE(at, std::string::npos);
    scenario.replace(at, 17, "duration_s = 5.0");
    test::write_file(dir_.file("scenario.toml"), scenario);
    const auto sim =
        run_spinroll({"simulate", dir_.file("scenario.toml"), "-o", dir_.file("log.csv")});
    ASSERT_EQ(sim.status, 0) << sim;
    const auto csv = run_spinroll(
        {"estimate", dir_.file("log.csv"), "-o", dir_.file("est.csv"), "--diagnostics"});
    ASSERT_EQ(csv.status, 0) << csv;
    const auto bin = run_spinroll({"estimate", dir_.file("log.csv"), "-o", dir_.file("est.bin"),
                                   "--diagnostics", "--format", "binary"});
    ASSERT_EQ(bin.status, 0) << bin;
  }
  TempDir dir_;
};

TEST_F(BinaryEstimate, HoldsTheCsvEstimateUnrounded) {
  io::CsvReader csv;
  ASSERT_FALSE(csv.open(dir_.file("est.csv")));
  // Every numeric column (health is a word in the CSV, its code in the binary: below).
  std::size_t health = 0;
  for (std::size_t c = 0; c < csv.header().size(); ++c)
    if (csv.header()[c] == "health")
      health = c;
    else
      csv.select(c);
  ASSERT_EQ(health, 10u);
  // The CSV's health words, a row each (the header's line first).
  std::vector<std::string> words;
  {
    std::ifstream in(dir_.file("est.csv"));
    std::string line;
    while (std::getline(in, line)) {
      std::size_t start = 0;
      for (std::size_t c = 0; c < health; ++c) start = line.find(',', start) + 1;
      words.push_back(line.substr(start, line.find(',', start) - start));
    }
  }
  io::BinaryEstimateReader bin;
  const int fd = ::open(dir_.file("est.bin").c_str(), O_RDONLY | O_CLOEXEC);
  ASSERT_GE(fd, 0);
  ASSERT_FALSE(bin.open(fd, "est.bin", {}));
  ASSERT_EQ(bin.columns().size(), csv.header().size());
  for (std::size_t c = 0; c < csv.header().size(); ++c)
    EXPECT_EQ(bin.columns()[c].name, csv.header()[c]);
  EXPECT_EQ(bin.columns()[7].type, io::BinaryType::u8);  // sources
  std::size_t rows = 0, diagnostics = 0;
  std::optional<io::Error> error;
  while (csv.next() == io::ReadStatus::row) {
    ASSERT_TRUE(bin.next(error)) << "the binary estimate ends at record " << rows + 1;
    ++rows;
    // The word's code (docs/formats.md section 3.5).
    ASSERT_LT(rows, words.size());
    const std::string& word = words[rows];
    double code = -1.0;
    for (std::size_t h = 0; h < kHealthStates; ++h)
      if (word == to_string(static_cast<Health>(h))) code = static_cast<double>(h);
    EXPECT_EQ(bin.value(health), code) << "row " << rows << " '" << word << "'";
    for (std::size_t c = 0; c < csv.header().size(); ++c) {
      if (c == health) continue;
      const double b = bin.value(c);
      if (!csv.present(c)) {
        EXPECT_TRUE(std::isnan(b)) << csv.header()[c] << " row " << rows;
        continue;
      }
      // The CSV holds the value rounded to its column's decimals (12 at most, 6 at least).
      const double decimals =
          c == 3 || csv.header()[c].find("test_ratio") != std::string::npos ? 6.0 : 9.0;
      if (c == 0) {
        EXPECT_EQ(b, csv.value(c));
      } else {
        EXPECT_NEAR(b, csv.value(c), 0.5 * std::pow(10.0, -decimals) * (1.0 + 1e-9))
            << csv.header()[c] << " row " << rows;
      }
      if (c > health) ++diagnostics;
    }
  }
  EXPECT_FALSE(bin.next(error));
  EXPECT_FALSE(error);
  EXPECT_GT(rows, 3000u);
  EXPECT_GT(diagnostics, 1000u);
}

TEST_F(BinaryEstimate, EvaluateScoresBothAlike) {
  const auto a = run_spinroll({"evaluate", dir_.file("est.csv"), "--truth", dir_.file("log.csv"),
                               "--settle", "1", "--json"});
  const auto b = run_spinroll({"evaluate", dir_.file("est.bin"), "--truth", dir_.file("log.csv"),
                               "--settle", "1", "--json"});
  ASSERT_EQ(a.status, 0) << a;
  ASSERT_EQ(b.status, 0) << b;
  const auto number = [](const std::string& json, const std::string& key) {
    const auto at = json.find("\"" + key + "\":");
    EXPECT_NE(at, std::string::npos) << key << " in " << json;
    return at == std::string::npos ? std::nan("")
                                   : std::strtod(json.c_str() + at + key.size() + 3, nullptr);
  };
  EXPECT_EQ(number(a.out, "samples"), number(b.out, "samples"));
  // The CSV's rounding (5e-10 rad) is all that differs.
  EXPECT_NEAR(number(a.out, "rms_deg"), number(b.out, "rms_deg"), 1e-6);
  EXPECT_NEAR(number(a.out, "max_deg"), number(b.out, "max_deg"), 1e-6);
}

TEST_F(BinaryEstimate, AFileCutWithinARecordIsInvalid) {
  std::string data = read_file(dir_.file("est.bin"));
  data.resize(data.size() - 5);
  test::write_file(dir_.file("cut.bin"), data);
  const auto r = run_spinroll(
      {"evaluate", dir_.file("cut.bin"), "--truth", dir_.file("log.csv"), "--settle", "1"});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_NE(r.err.find("cut.bin"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("ends within record"), std::string::npos) << r.err;
}

TEST_F(BinaryEstimate, ABadHeaderIsInvalid) {
  std::string data = read_file(dir_.file("est.bin"));
  data[20] = 9;  // the first column's type code
  test::write_file(dir_.file("bad.bin"), data);
  const auto r = run_spinroll({"evaluate", dir_.file("bad.bin"), "--truth", dir_.file("log.csv")});
  EXPECT_EQ(r.status, 3) << r;
  EXPECT_NE(r.err.find("unknown type code 9"), std::string::npos) << r.err;
}

TEST_F(BinaryEstimate, StandardInputIsReadInEitherEncoding) {
  // evaluate's estimate from a pipe: the first bytes decide, the reader keeps them.
  for (const char* name : {"est.csv", "est.bin"}) {
    const auto r =
        test::run_program({"/bin/sh", "-c",
                           test::spinroll_binary() + " evaluate - --truth " + dir_.file("log.csv") +
                               " --settle 1 < " + dir_.file(name)});
    EXPECT_EQ(r.status, 0) << name << ": " << r;
    EXPECT_NE(r.out.find("rms"), std::string::npos) << r.out;
  }
}

}  // namespace
}  // namespace spinroll
