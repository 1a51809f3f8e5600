// Plausibility with a cause: after a run, the checks that name the likely mistake behind a
// log that the estimator could not make sense of (a gyro in deg/s, a gyro axis of the other
// sign, a scale-factor estimate no MEMS gyro has, most corrections rejected, the
// estimate not `ok` for much of the log). Each is a warning with the key or column to check;
// the library returns them, the tools print them (docs/formats.md section 5.4, `warnings`).
#pragma once

#include <string>
#include <vector>

#include "spinroll/estimation/estimate_log.hpp"

namespace spinroll {

struct PlausibilityWarning {
  std::string check;    ///< a short name: "gyro_unit", "gyro_sign", "scale_error", ...
  std::string key;      ///< the key, column or setting to check
  std::string message;  ///< what was seen and what it likely means
};

/// The checks over a run's summary.
[[nodiscard]] std::vector<PlausibilityWarning> plausibility_warnings(
    const EstimateSummary& summary);

}  // namespace spinroll
