// The fuzz targets' committed corpora (fuzz/corpus/NAME: seeds, and every input that once
// crashed, hung or broke an invariant) replayed as regression tests.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "../fuzz/targets.hpp"
#include "cli_helpers.hpp"

namespace spinroll::fuzz {
namespace {

class FuzzCorpus : public ::testing::TestWithParam<NamedTarget> {};

TEST_P(FuzzCorpus, EveryInputHolds) {
  const NamedTarget target = GetParam();
  const std::filesystem::path dir =
      std::filesystem::path(SPINROLL_SOURCE_DIR) / "fuzz" / "corpus" / target.name;
  ASSERT_TRUE(std::filesystem::is_directory(dir)) << dir;
  std::size_t inputs = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    const std::string data = test::read_file(entry.path().string());
    const auto finding =
        target.run(reinterpret_cast<const std::uint8_t*>(data.data()), data.size());
    EXPECT_FALSE(finding.has_value()) << entry.path() << ": " << finding.value_or("");
    ++inputs;
  }
  EXPECT_GE(inputs, 3u) << "a corpus of a few seeds at least";
}

INSTANTIATE_TEST_SUITE_P(Targets, FuzzCorpus, ::testing::ValuesIn(all_targets()),
                         [](const ::testing::TestParamInfo<NamedTarget>& p) {
                           return std::string(p.param.name);
                         });

}  // namespace
}  // namespace spinroll::fuzz
