// Internal: a scenario read with some of its keys replaced, for the campaigns' grids
// (the public reader is config/scenario_file.hpp).
#pragma once

#include <toml++/toml.h>

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "spinroll/io/error.hpp"
#include "spinroll/sim/scenario.hpp"

namespace spinroll::config {

/// Scenario keys "section.key" with the TOML values that replace (or add to) the file's.
/// A value keeps its own source (file, line), so an error in it is reported where it was
/// written.
/// (Moved in: toml++ copies a node without its source.)
using ScenarioOverrides = std::vector<std::pair<std::string, std::unique_ptr<toml::node>>>;

/// load_scenario() with `overrides` applied before the keys are read and checked.
[[nodiscard]] std::optional<io::Error> load_scenario(const std::string& path,
                                                     ScenarioOverrides overrides,
                                                     sim::Scenario& scenario);

}  // namespace spinroll::config
