// The fuzz targets: each takes arbitrary bytes as one input file, runs a part of spinroll
// on it and checks what must hold whatever the input (no crash, bounded time and memory:
// the sanitizers and libFuzzer watch those; finite values within the contract: checked
// here). They run under libFuzzer (fuzz_main.cpp, `make fuzz`) and, on the committed
// corpora, as regression tests in `make test` (tests/test_fuzz_corpus.cpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace spinroll::fuzz {

/// What a target found wrong with its result; nothing when all held.
using Finding = std::optional<std::string>;
using Target = Finding (*)(const std::uint8_t* data, std::size_t size);

/// The CSV reader over a sensor log: every row it returns holds finite values within the
/// limits, time strictly increasing; or an error with a position.
Finding csv_reader(const std::uint8_t* data, std::size_t size);
/// The estimator fed from the CSV reader: every estimate row finite, the roll in [-pi, pi].
Finding estimator(const std::uint8_t* data, std::size_t size);
/// The estimator configuration loader (TOML): a valid configuration validates.
Finding estimator_config(const std::uint8_t* data, std::size_t size);
/// The scenario loader (TOML); a valid, small scenario is simulated: every row finite.
Finding scenario(const std::uint8_t* data, std::size_t size);
/// The import map loader and reader: the input is a map (TOML), a line "#--", then the raw
/// data (CSV or binary records); every imported row finite.
Finding import_map(const std::uint8_t* data, std::size_t size);

struct NamedTarget {
  const char* name;
  Target run;
};
/// Every target, by the name of its corpus folder (fuzz/corpus/NAME).
const std::vector<NamedTarget>& all_targets();

}  // namespace spinroll::fuzz
