// Sensor models of the simulator. Each sensor turns the truth into an ideal signal at
// every integration step, passes it through its analogue chain (first-order anti-alias
// filter, latency) and, at its sample instants, through its error model (scale factor,
// bias, noise, saturation, quantisation).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <deque>

#include "spinroll/sim/scenario.hpp"

namespace spinroll::sim {

/// The truth at one instant, as the sensors see it.
struct TruthSample {
  double t_s{0};
  Eigen::Quaterniond attitude{Eigen::Quaterniond::Identity()};  ///< body -> reference
  Eigen::Vector3d rate_rad_s{Eigen::Vector3d::Zero()};
  Eigen::Vector3d rate_dot_rad_s2{Eigen::Vector3d::Zero()};
  double roll_rad{0};  ///< unwrapped
  double spin_torque_n_m{0};
};

/// The analogue part of a sensor with N outputs: a first-order low-pass filter and a
/// latency, evaluated by linear interpolation between integration steps.
template <int N>
class AnalogueChain {
 public:
  using Vec = Eigen::Matrix<double, N, 1>;

  void configure(const SensorChain& c) {
    corner_hz_ = c.lowpass_hz;
    latency_s_ = c.latency_s;
  }

  /// Advances the filter by one step of length h to time t with the input x. The filter
  /// is solved exactly for an input that changes linearly over the step, so its delay is
  /// 1 / (2 pi f_c) at low frequencies whatever the step (a step-wise update would delay it
  /// by half a step less, and the integration step changes with the spin rate).
  void push(double t, const Vec& x, double h) {
    if (!started_) {
      y_ = x;
      started_ = true;
    } else if (corner_hz_ > 0.0 && h > 0.0) {
      const double tau = 1.0 / (2.0 * 3.14159265358979323846 * corner_hz_);
      const double e = std::exp(-h / tau);
      const Vec slope_tau = (x - x_) * (tau / h);
      y_ = x - slope_tau + (y_ - x_ + slope_tau) * e;
    } else {
      y_ = x;
    }
    x_ = x;
    if (latency_s_ > 0.0) {
      history_.push_back({t, y_});
      while (history_.size() > 2 && history_[1].t < t - latency_s_ - h) history_.pop_front();
    }
  }

  /// The chain's output for a sample stamped at time t (the filtered signal at t - latency).
  [[nodiscard]] Vec at(double t) const {
    if (latency_s_ <= 0.0 || history_.empty()) return y_;
    const double tq = t - latency_s_;
    if (tq <= history_.front().t) {
      // Before the first step: the signal went on before the run started (a body spinning
      // at t = 0), so extend the first step's slope backwards rather than hold the value.
      if (history_.size() < 2) return history_.front().y;
      const auto& a = history_[0];
      const auto& b = history_[1];
      return a.y + (tq - a.t) / (b.t - a.t) * (b.y - a.y);
    }
    for (std::size_t i = 1; i < history_.size(); ++i) {
      if (history_[i].t >= tq) {
        const auto& a = history_[i - 1];
        const auto& b = history_[i];
        const double w = (tq - a.t) / (b.t - a.t);
        return a.y + w * (b.y - a.y);
      }
    }
    return history_.back().y;
  }

 private:
  struct Entry {
    double t;
    Vec y;
  };
  double corner_hz_{0};
  double latency_s_{0};
  bool started_{false};
  Vec y_{Vec::Zero()};
  Vec x_{Vec::Zero()};  // the previous input
  std::deque<Entry> history_;
};

/// Saturation at +-range and quantisation to the step lsb.
[[nodiscard]] inline double digitise(double v, const SensorChain& c) noexcept {
  if (v > c.range) v = c.range;
  if (v < -c.range) v = -c.range;
  if (c.lsb > 0.0) v = std::round(v / c.lsb) * c.lsb;
  return v;
}

/// Ideal light level of a sensor whose normal points along `normal_b` (body frame)
/// when the source lies along `source_b` (body frame), without ambient light and noise.
[[nodiscard]] double light_response(const LightModel& m, const Eigen::Vector3d& normal_b,
                                    const Eigen::Vector3d& source_b) noexcept;

}  // namespace spinroll::sim
