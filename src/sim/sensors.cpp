#include "spinroll/sim/sensors.hpp"

#include <algorithm>
#include <numbers>

namespace spinroll::sim {

double light_response(const LightModel& m, const Eigen::Vector3d& normal_b,
                      const Eigen::Vector3d& source_b) noexcept {
  const double c = std::clamp(normal_b.dot(source_b), -1.0, 1.0);
  if (m.response == LightModel::Response::sinusoid) return m.amplitude * 0.5 * (1.0 + c);
  // The angle from the normal, for the field of view and the pulse (not the sinusoid's).
  const double theta = std::acos(c);
  const double half_fov = 0.5 * m.fov_deg * std::numbers::pi / 180.0;
  if (theta > half_fov) return 0.0;
  if (m.response == LightModel::Response::pulse) {
    const double w = m.pulse_width_deg * std::numbers::pi / 180.0;
    return m.amplitude * std::exp(-theta * theta / (2.0 * w * w));
  }
  return m.amplitude * std::max(0.0, c);  // "cosine"
}

}  // namespace spinroll::sim
