// The light sensors' part of the estimator: the resolver's continuous roll of two sensors
// and the detectors' events, once a revolution each (sources/optical/model.hpp), as roll
// corrections referred to the light source's angle (docs/optical.md). Their roll also
// measures the gyro's delay (GyroFusion::track_delay).
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "spinroll/estimation/settings.hpp"
#include "spinroll/estimation/tuning.hpp"
#include "spinroll/sources/fusion.hpp"
#include "spinroll/sources/gyro/fusion.hpp"
#include "spinroll/sources/optical/model.hpp"

namespace spinroll {

class OpticalFusion {
 public:
  struct Counts {
    std::uint64_t optical_events{0};    ///< events located (valid or not)
    std::uint64_t optical_rejected{0};  ///< events invalid or gated out
    std::uint64_t optical_accepted{0};  ///< updates from events and the resolver
    std::uint64_t resolver_updates{0};
  };

  OpticalFusion() = default;
  OpticalFusion(const EstimatorSettings& settings, const Tuning& tuning);

  /// One row's light samples. `gyro` is told the optical roll, for the gyro's delay.
  SourceUpdate update(const LightSample& sample, const FusionView& view, RollReference& reference,
                      GyroFusion& gyro);

  [[nodiscard]] const Counts& counts() const noexcept { return counts_; }

 private:
  /// One event of sensor `sensor`: a roll correction at the peak's instant.
  SourceUpdate apply_event(int sensor, const OpticalEvent& event, const FusionView& view,
                           RollReference& reference, GyroFusion& gyro);

  OpticalSourceSettings settings_{};
  std::array<double, 2> sigma_{0.0, 0.0};  // per-sample noise of light_1, light_2
  double gyro_noise_psd_{0};
  double last_t_{0};
  bool have_t_{false};
  std::array<OpticalEventDetector, 2> detectors_{};
  OpticalResolver resolver_{0.0, 1.5707963267948966};
  // The source angle that events and resolver refer to: configured, or fixed by the
  // first optical measurement (the roll is then relative to it).
  std::optional<double> source_fixed_rad_;
  std::array<double, 2> phi_rad_{0.0, 1.5707963267948966};
  std::optional<double> source_configured_rad_;
  Counts counts_{};
};

}  // namespace spinroll
