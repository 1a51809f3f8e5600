#include "spinroll/estimation/time_line.hpp"

#include <algorithm>
#include <cmath>

namespace spinroll {

template <typename T>
GyroTimeLine<T>::GyroTimeLine(const EstimatorSettings& settings, const Tuning& tuning,
                              bool saturation_hold)
    : initial_errors_{static_cast<T>(settings.gyro.initial_scale_error),
                      static_cast<T>(settings.gyro.initial_bias_rad_s)},
      filter_(settings_as<T>(tuning.filter)),
      gate_sigma_(static_cast<T>(settings.gate.sigma)),
      gyro_(settings, tuning, saturation_hold) {}

template <typename T>
TimeLineCounts GyroTimeLine<T>::counts() const {
  TimeLineCounts c;
  static_cast<GyroCounts&>(c) = gyro_.counts();
  c.rows = rows_;
  c.gyro_rows = gyro_rows_;
  return c;
}

template class GyroTimeLine<float>;
template class GyroTimeLine<double>;

}  // namespace spinroll
