#include "spinroll/sources/optical.hpp"

#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "spinroll/core/angle.hpp"

namespace spinroll {
namespace {
constexpr double kHalfTurn = std::numbers::pi;
enum Sum { kN, kC, kS, kCC, kSS, kCS, kY, kYC, kYS, kYY };
}  // namespace

void OpticalEventDetector::start_window(double psi_predicted) noexcept {
  pred_ = psi_predicted;
  sums_.fill(0.0);
}

std::optional<OpticalEvent> OpticalEventDetector::add(double psi, double light) {
  if (!std::isfinite(psi) || !std::isfinite(light)) return std::nullopt;
  if (!tracking_) {
    // Search: the brightest sample over 1.2 revolutions predicts the next peak.
    if (!searching_started_) {
      searching_started_ = true;
      search_start_psi_ = psi;
      best_light_ = -1e300;
    }
    if (light > best_light_) {
      best_light_ = light;
      best_psi_ = psi;
    }
    if (std::fabs(psi - search_start_psi_) >= 1.2 * 2.0 * kHalfTurn) {
      tracking_ = true;
      searching_started_ = false;
      dir_ = psi >= search_start_psi_ ? 1.0 : -1.0;
      // The next peak after the brightest sample whose window lies wholly ahead.
      double next = best_psi_ + dir_ * 2.0 * kHalfTurn;
      // Whole turns to add, in closed form: a loop adding 2 pi would run |psi| / 2 pi
      // times after a jump of psi, and for ever once 2 pi is below psi's resolution.
      if (const double short_by = kHalfTurn - dir_ * (next - psi); short_by > 0.0) {
        next += dir_ * std::ceil(short_by / (2.0 * kHalfTurn)) * 2.0 * kHalfTurn;
        if (!(dir_ * (next - psi) >= kHalfTurn)) next = psi + dir_ * kHalfTurn;  // rounding
      }
      start_window(next);
      misses_ = 0;
    }
    return std::nullopt;
  }

  // x: how far psi is past the predicted peak, in the direction of spin.
  const double x = dir_ * (psi - pred_);
  if (x < -kHalfTurn) {
    // Before the window. Far before it means the spin reversed or psi jumped: search.
    if (x < -3.0 * kHalfTurn) tracking_ = false;
    return std::nullopt;
  }
  if (x < kHalfTurn) {
    accumulate(x, light);
    return std::nullopt;
  }
  if (sums_[kN] == 0.0) {
    // No sample fell into the window (a gap in the data): move it to where psi is now.
    start_window(pred_ + dir_ * std::round(x / (2.0 * kHalfTurn)) * 2.0 * kHalfTurn);
    if (++misses_ >= s_.max_misses) tracking_ = false;
    return std::nullopt;
  }

  OpticalEvent e = solve();
  if (e.status == OpticalEventStatus::valid) {
    misses_ = 0;
    if (!have_running_) {
      running_amplitude_ = e.amplitude;
      running_level_ = e.level;
      have_running_ = true;
    } else {
      running_amplitude_ += 0.1 * (e.amplitude - running_amplitude_);
      running_level_ += 0.1 * (e.level - running_level_);
    }
    start_window(e.psi_peak + dir_ * 2.0 * kHalfTurn);
  } else {
    start_window(pred_ + dir_ * 2.0 * kHalfTurn);
    if (++misses_ >= s_.max_misses) {
      tracking_ = false;  // lost: search afresh
      have_running_ = false;
    }
  }
  // The sample that closed the window may belong to the next one.
  if (tracking_) {
    const double xn = dir_ * (psi - pred_);
    if (xn >= -kHalfTurn && xn < kHalfTurn) accumulate(xn, light);
  }
  return e;
}

void OpticalEventDetector::accumulate(double x, double light) noexcept {
  const double c = std::cos(x);
  const double s = std::sin(x);
  sums_[kN] += 1.0;
  sums_[kC] += c;
  sums_[kS] += s;
  sums_[kCC] += c * c;
  sums_[kSS] += s * s;
  sums_[kCS] += c * s;
  sums_[kY] += light;
  sums_[kYC] += light * c;
  sums_[kYS] += light * s;
  sums_[kYY] += light * light;
}

OpticalEvent OpticalEventDetector::solve() const noexcept {
  OpticalEvent e;
  const auto& m = sums_;
  e.samples = static_cast<int>(m[kN]);
  if (e.samples < 8) {
    e.status = OpticalEventStatus::too_few_samples;
    return e;
  }
  Eigen::Matrix3d A;
  A << m[kN], m[kC], m[kS], m[kC], m[kCC], m[kCS], m[kS], m[kCS], m[kSS];
  const Eigen::Vector3d b(m[kY], m[kYC], m[kYS]);
  const Eigen::PartialPivLU<Eigen::Matrix3d> lu(A);
  const Eigen::Vector3d p = lu.solve(b);
  const Eigen::Matrix3d cov_unit = lu.inverse();
  const double amp = std::hypot(p(1), p(2));
  e.amplitude = amp;
  e.level = p(0);
  // Noise of the samples: the measured white noise, or the fit's residual when unknown.
  const double rss = std::max(0.0, m[kYY] - p.dot(b));
  const double resid_var = rss / std::max(1.0, m[kN] - 3.0);
  const double var = noise_sigma_ > 0.0 ? std::max(noise_sigma_ * noise_sigma_, 0.0) : resid_var;
  // Variance of atan2(p2, p1) from the fit covariance.
  const Eigen::Vector2d g(-p(2) / (amp * amp), p(1) / (amp * amp));
  const double var_delta = var * g.dot(cov_unit.bottomRightCorner<2, 2>() * g);
  const double delta = std::atan2(p(2), p(1));
  e.psi_peak = pred_ + dir_ * delta;
  e.variance = var_delta;
  if (!(amp > 0.0) || !std::isfinite(var_delta) || amp * amp < s_.min_snr * s_.min_snr * var * 2.0 / m[kN]) {
    e.status = OpticalEventStatus::weak;
  } else if (std::fabs(delta) > s_.max_offset_rad) {
    e.status = OpticalEventStatus::off_period;
  } else if (have_running_ &&
             (std::fabs(amp - running_amplitude_) > s_.consistency * running_amplitude_ ||
              std::fabs(p(0) - running_level_) > s_.consistency * running_amplitude_)) {
    e.status = OpticalEventStatus::inconsistent;
  }
  return e;
}

}  // namespace spinroll
