#include "spinroll/estimation/robust_noise.hpp"

#include <algorithm>
#include <cmath>

namespace spinroll {
namespace {
constexpr std::size_t kMaxResiduals = std::size_t{1} << 20;
}

void RobustNoise::add(double t_s, double y) {
  if (count_ < 4) {
    t_[count_] = t_s;
    y_[count_] = y;
    ++count_;
  } else {
    for (std::size_t i = 0; i < 3; ++i) {
      t_[i] = t_[i + 1];
      y_[i] = y_[i + 1];
    }
    t_[3] = t_s;
    y_[3] = y;
  }
  if (count_ < 4 || residuals_.size() >= kMaxResiduals) return;
  // Four equal values are a flat top (a saturated or stuck sensor), not noise.
  if (y_[0] == y_[1] && y_[1] == y_[2] && y_[2] == y_[3]) return;
  // Third divided difference: w_i = 1 / prod_{j != i} (t_i - t_j), normalised by the
  // first time step so that the weights stay of order one.
  const double scale = t_[1] - t_[0];
  double num = 0.0;
  double norm = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    double prod = 1.0;
    for (std::size_t j = 0; j < 4; ++j)
      if (j != i) prod *= (t_[i] - t_[j]) / scale;
    const double w = 1.0 / prod;
    num += w * y_[i];
    norm += w * w;
  }
  if (std::isfinite(num) && norm > 0.0 && std::isfinite(norm))
    residuals_.push_back(num * num / norm);
}

std::optional<double> RobustNoise::sigma(std::size_t min_samples) const {
  if (residuals_.size() < min_samples || residuals_.empty()) return std::nullopt;
  std::vector<double> r = residuals_;
  const auto mid = r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2);
  std::nth_element(r.begin(), mid, r.end());
  return std::sqrt(*mid / kChi2Median1);
}

}  // namespace spinroll
