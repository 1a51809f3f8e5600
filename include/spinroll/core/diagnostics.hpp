// What every measurement update reports (innovation, its variance, test ratio, verdict).
#pragma once

#include <cstdint>
#include <string_view>

namespace spinroll {

enum class UpdateStatus : std::uint8_t {
  accepted,
  rejected_gate,        ///< test ratio above 1: the innovation failed the chi-square gate
  rejected_non_finite,  ///< measurement, its variance or the result was not finite
  rejected_variance,    ///< innovation variance not above the measurement variance (S <= R)
  skipped,              ///< not attempted (source disabled or not adequate)
};

[[nodiscard]] constexpr std::string_view to_string(UpdateStatus s) noexcept {
  switch (s) {
    case UpdateStatus::accepted:
      return "accepted";
    case UpdateStatus::rejected_gate:
      return "rejected_gate";
    case UpdateStatus::rejected_non_finite:
      return "rejected_non_finite";
    case UpdateStatus::rejected_variance:
      return "rejected_variance";
    case UpdateStatus::skipped:
      return "skipped";
  }
  return "unknown";
}

/// Innovation triad of one scalar update: nu = z - H x, S = H P H^T + R and the
/// test ratio nu^2 / (gate^2 S); the update is accepted when the ratio is at most 1.
template <typename T>
struct UpdateDiagnostics {
  T innovation{0};
  T innovation_variance{0};
  T test_ratio{0};
  UpdateStatus status{UpdateStatus::skipped};

  [[nodiscard]] constexpr bool accepted() const noexcept {
    return status == UpdateStatus::accepted;
  }
  /// Normalised innovation squared nu^2 / S (chi-square with one degree of freedom).
  [[nodiscard]] constexpr T nis() const noexcept {
    return innovation_variance > T(0) ? innovation * innovation / innovation_variance : T(0);
  }
};

}  // namespace spinroll
