// Reads a simulation scenario from TOML (keys in docs/scenario.md). An unknown key,
// a wrong type or a value out of range is an error naming the key and its line.
#pragma once

#include <optional>
#include <string>

#include "spinroll/io/error.hpp"
#include "spinroll/sim/scenario.hpp"

namespace spinroll::config {

[[nodiscard]] std::optional<io::Error> load_scenario(const std::string& path,
                                                     sim::Scenario& scenario);

}  // namespace spinroll::config
