// Reads the estimator configuration (docs/formats.md section 4 plus spinroll's own keys,
// all described there) into EstimatorSettings. Unknown keys are errors.
#pragma once

#include <optional>
#include <string>

#include "spinroll/estimation/settings.hpp"
#include "spinroll/io/error.hpp"

namespace spinroll::config {

[[nodiscard]] std::optional<io::Error> load_estimator_config(const std::string& path,
                                                             EstimatorSettings& settings);

}  // namespace spinroll::config
