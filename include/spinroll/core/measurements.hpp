// The measurements every source builds on the filter (core/roll_filter.hpp): the roll of
// another instant than the state's, and its update. The rows themselves are the filter's
// (RollFilter::roll_row_at for a delayed roll or an optical event's peak, rate_row for the
// centripetal rate); tests/test_measurement_rows.cpp checks each by perturbation.
#pragma once

#include <cmath>

#include "spinroll/core/angle.hpp"
#include "spinroll/core/diagnostics.hpp"
#include "spinroll/core/roll_filter.hpp"

namespace spinroll {

/// The filter's roll at `offset_s` from the state's instant, by the corrected rate, wrapped.
template <typename T>
[[nodiscard]] inline T roll_at(const RollFilter<T>& filter, T offset_s) noexcept {
  if (offset_s == T(0)) return filter.roll();
  return wrap_pi(filter.roll() + filter.rate() * offset_s);
}

/// A roll measurement of the instant `offset_s` from the state's (negative: before it):
/// z = roll(offset) - measured with roll(offset) = roll + rate offset and
/// d_alpha(offset) = d_alpha + c (omega dk + db) offset (docs/model.md eq. (24)). The gyro's
/// white noise over the offset is not in the error state: it adds to R.
template <typename T>
UpdateDiagnostics<T> delayed_roll_update(RollFilter<T>& filter, T offset_s, T measured_rad,
                                         T variance_rad2, T gate_sigma) noexcept {
  if (offset_s == T(0)) return filter.update_roll(measured_rad, variance_rad2, gate_sigma);
  const T c = T(1) / (T(1) + filter.errors().scale_error);
  const T R = variance_rad2 + filter.settings().gyro_noise_psd * c * c * std::fabs(offset_s);
  return filter.update(filter.roll_row_at(offset_s),
                       wrap_pi(filter.roll() + filter.rate() * offset_s - measured_rad), R,
                       gate_sigma);
}

}  // namespace spinroll
