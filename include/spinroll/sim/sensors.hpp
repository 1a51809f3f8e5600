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
/// latency, evaluated by linear interpolation between integration steps; optionally the
/// mean of the filtered signal over a window ending at the sample (a delta-angle output).
template <int N>
class AnalogueChain {
 public:
  using Vec = Eigen::Matrix<double, N, 1>;

  /// `window_s` > 0: mean() averages the signal over this window before the sample.
  void configure(const SensorChain& c, double window_s = 0.0) {
    corner_hz_ = c.lowpass_hz;
    latency_s_ = c.latency_s;
    window_s_ = window_s;
  }

  /// Advances the filter by one step of length h to time t with the input x. The filter
  /// is solved exactly for an input that changes linearly over the step, so its delay is
  /// 1 / (2 pi f_c) at low frequencies whatever the step (a step-wise update would delay it
  /// by half a step less, and the integration step changes with the spin rate).
  void push(double t, const Vec& x, double h) {
    const Vec y_prev = y_;
    if (!started_) {
      y_ = x;
    } else if (corner_hz_ > 0.0 && h > 0.0) {
      const double tau = 1.0 / (2.0 * 3.14159265358979323846 * corner_hz_);
      const double e = std::exp(-h / tau);
      const Vec slope_tau = (x - x_) * (tau / h);
      y_ = x - slope_tau + (y_ - x_ + slope_tau) * e;
    } else {
      y_ = x;
    }
    // The running integral of the output (trapezoid rule over the step), for mean().
    if (started_) integral_ += 0.5 * h * (y_prev + y_);
    started_ = true;
    x_ = x;
    if (latency_s_ > 0.0 || window_s_ > 0.0) {
      history_.push_back({t, y_, integral_});
      while (history_.size() > 2 && history_[1].t < t - latency_s_ - window_s_ - h)
        history_.pop_front();
    }
  }

  /// The chain's output for a sample stamped at time t (the filtered signal at t - latency).
  [[nodiscard]] Vec at(double t) const {
    if (history_.empty() || (latency_s_ <= 0.0 && window_s_ <= 0.0)) return y_;
    return point(t - latency_s_).y;
  }

  /// The mean of the output over (t - latency - window, t - latency]: the integral of the
  /// signal over the window divided by it (the signal is linear between integration steps).
  [[nodiscard]] Vec mean(double t) const {
    if (window_s_ <= 0.0 || history_.empty()) return at(t);
    const double tq = t - latency_s_;
    return (point(tq).integral - point(tq - window_s_).integral) / window_s_;
  }

 private:
  struct Entry {
    double t;
    Vec y;
    Vec integral;
  };

  /// The output and its integral at tq by linear interpolation of the output between the
  /// stored steps (before the first one, the first step's slope extended backwards: the
  /// signal went on before the run started, a body spinning at t = 0).
  [[nodiscard]] Entry point(double tq) const {
    const auto between = [tq](const Entry& a, const Entry& b) {
      const Vec y = b.t > a.t ? Vec(a.y + (tq - a.t) / (b.t - a.t) * (b.y - a.y)) : a.y;
      return Entry{tq, y, a.integral + 0.5 * (tq - a.t) * (a.y + y)};
    };
    if (tq <= history_.front().t) {
      if (history_.size() < 2) return between(history_.front(), history_.front());
      return between(history_[0], history_[1]);
    }
    for (std::size_t i = 1; i < history_.size(); ++i)
      if (history_[i].t >= tq) return between(history_[i - 1], history_[i]);
    return history_.back();
  }

  double corner_hz_{0};
  double latency_s_{0};
  double window_s_{0};
  bool started_{false};
  Vec y_{Vec::Zero()};
  Vec x_{Vec::Zero()};  // the previous input
  Vec integral_{Vec::Zero()};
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
