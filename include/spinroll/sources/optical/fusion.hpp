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

struct OpticalCounts {
  std::uint64_t optical_events{0};    ///< events located (valid or not)
  std::uint64_t optical_rejected{0};  ///< events invalid or gated out
  std::uint64_t optical_accepted{0};  ///< updates from events and the resolver
  std::uint64_t resolver_updates{0};
};

/// On the filter's scalar T, the event detectors' angle psi an EventAngle<T>.
template <typename T>
class OpticalFusion {
 public:
  using Counts = OpticalCounts;

  OpticalFusion() = default;
  OpticalFusion(const EstimatorSettings& settings, const Tuning& tuning);

  /// One row's light samples. `gyro` is told the optical roll, for the gyro's delay.
  SourceUpdate<T> update(const LightSample& sample, const FusionView<T>& view,
                         RollReference& reference, GyroFusion<T>& gyro);

  [[nodiscard]] const Counts& counts() const noexcept { return counts_; }

 private:
  /// One event of sensor `sensor`: a roll correction at the peak's instant.
  using Detector = BasicOpticalEventDetector<T>;
  SourceUpdate<T> apply_event(int sensor, const typename Detector::Event& event,
                              const FusionView<T>& view, RollReference& reference,
                              GyroFusion<T>& gyro);

  OpticalSourceSettings settings_{};
  T delay_s_{0};
  std::array<T, 2> sigma_{T(0), T(0)};  // per-sample noise of light_1, light_2
  T gyro_noise_psd_{0};
  double last_t_{0};
  bool have_t_{false};
  std::array<Detector, 2> detectors_{};
  BasicOpticalResolver<T> resolver_{T(0), kPi<T> / T(2)};
  // The source angle that events and resolver refer to: configured, or fixed by the
  // first optical measurement (the roll is then relative to it).
  std::optional<T> source_fixed_rad_;
  std::array<T, 2> phi_rad_{T(0), kPi<T> / T(2)};
  std::optional<T> source_configured_rad_;
  Counts counts_{};
};

extern template class OpticalFusion<float>;
extern template class OpticalFusion<double>;

}  // namespace spinroll
