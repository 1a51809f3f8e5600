#include "spinroll/sim/rigid_body.hpp"

#include <cmath>

#include "spinroll/core/angle.hpp"

namespace spinroll::sim {

RigidBodyDerivative rigid_body_derivative(const RigidBodyState& x, const Eigen::Vector3d& inertia,
                                          const Eigen::Vector3d& torque) noexcept {
  RigidBodyDerivative d;
  const Eigen::Vector3d& w = x.rate_rad_s;
  const Eigen::Vector3d Jw = inertia.cwiseProduct(w);
  d.rate_dot = (torque - w.cross(Jw)).cwiseQuotient(inertia);
  const Eigen::Quaterniond& q = x.attitude;
  // q' = q (0, w) / 2
  d.attitude_dot(0) = -0.5 * (q.x() * w.x() + q.y() * w.y() + q.z() * w.z());
  d.attitude_dot(1) = 0.5 * (q.w() * w.x() + q.y() * w.z() - q.z() * w.y());
  d.attitude_dot(2) = 0.5 * (q.w() * w.y() + q.z() * w.x() - q.x() * w.z());
  d.attitude_dot(3) = 0.5 * (q.w() * w.z() + q.x() * w.y() - q.y() * w.x());
  return d;
}

double twist_about_x(const Eigen::Quaterniond& q) noexcept {
  return wrap_pi(2.0 * std::atan2(q.x(), q.w()));
}

double kinetic_energy(const RigidBodyState& x, const Eigen::Vector3d& inertia) noexcept {
  return 0.5 * x.rate_rad_s.dot(inertia.cwiseProduct(x.rate_rad_s));
}

Eigen::Vector3d angular_momentum(const RigidBodyState& x, const Eigen::Vector3d& inertia) noexcept {
  return x.attitude * inertia.cwiseProduct(x.rate_rad_s);
}

}  // namespace spinroll::sim
