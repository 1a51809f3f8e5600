#include "spinroll/sources/fusion.hpp"

#include <algorithm>
#include <cmath>

namespace spinroll {
namespace {

// The accelerometers' zero against another absolute source: averaged over this long,
// used after this many samples; an accelerometer sample this recent (s) is compared.
constexpr double kZeroWindowS = 30.0;
constexpr std::uint64_t kZeroSettleSamples = 500;
constexpr double kGravityRecentS = 0.01;

}  // namespace

void RollReference::absolute_sample(double t_s, double roll_at_state_rad, double filter_roll_rad) {
  if (!gravity_) return;
  // zero = roll - gravity roll = (measured - filter) - (gravity - filter), the latter from
  // the latest accelerometer sample used (the filter carries the roll between).
  if (!(t_s - gravity_t_ < kGravityRecentS)) return;
  const double d =
      wrap_pi(wrap_pi(roll_at_state_rad - filter_roll_rad) - gravity_minus_filter_rad_);
  ++zero_n_;
  const double w = std::max(std::min(1.0, (t_s - zero_last_t_) / kZeroWindowS),
                            1.0 / static_cast<double>(zero_n_));
  zero_last_t_ = t_s;
  zero_sin_ += w * (std::sin(d) - zero_sin_);
  zero_cos_ += w * (std::cos(d) - zero_cos_);
  gravity_zero_rad_ = std::atan2(zero_sin_, zero_cos_);
}

std::optional<double> RollReference::gravity_zero() {
  if (referenced_) {
    if (zero_n_ < kZeroSettleSamples) return std::nullopt;
  } else if (!gravity_zero_rad_) {
    gravity_zero_rad_ = 0.0;
  }
  return gravity_zero_rad_;
}

}  // namespace spinroll
