// Rigid-body rotation for the simulator: Euler's equations with a diagonal inertia
// tensor and the attitude quaternion, integrated with the classical Runge-Kutta method.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace spinroll::sim {

struct RigidBodyState {
  Eigen::Quaterniond attitude{Eigen::Quaterniond::Identity()};  ///< body -> reference
  Eigen::Vector3d rate_rad_s{Eigen::Vector3d::Zero()};          ///< body angular rate
};

struct RigidBodyDerivative {
  Eigen::Vector4d attitude_dot{Eigen::Vector4d::Zero()};  ///< (w, x, y, z) components
  Eigen::Vector3d rate_dot{Eigen::Vector3d::Zero()};      ///< angular acceleration
};

/// Euler's equations J w' = tau - w x (J w) and q' = q (0, w) / 2 for a body torque `tau`.
[[nodiscard]] RigidBodyDerivative rigid_body_derivative(const RigidBodyState& x,
                                                        const Eigen::Vector3d& inertia,
                                                        const Eigen::Vector3d& torque) noexcept;

/// One RK4 step of length h; `torque(t, state)` gives the body torque. The quaternion is
/// renormalised after the step.
template <typename TorqueFn>
[[nodiscard]] RigidBodyState rk4_step(const RigidBodyState& x, double t, double h,
                                      const Eigen::Vector3d& inertia, const TorqueFn& torque) {
  const auto add = [](const RigidBodyState& s, const RigidBodyDerivative& d, double f) {
    RigidBodyState r;
    r.attitude.coeffs() = s.attitude.coeffs();
    // Eigen stores (x, y, z, w); the derivative is (w, x, y, z).
    r.attitude.w() += f * d.attitude_dot(0);
    r.attitude.x() += f * d.attitude_dot(1);
    r.attitude.y() += f * d.attitude_dot(2);
    r.attitude.z() += f * d.attitude_dot(3);
    r.rate_rad_s = s.rate_rad_s + f * d.rate_dot;
    return r;
  };
  const RigidBodyDerivative k1 = rigid_body_derivative(x, inertia, torque(t, x));
  const RigidBodyState x2 = add(x, k1, 0.5 * h);
  const RigidBodyDerivative k2 = rigid_body_derivative(x2, inertia, torque(t + 0.5 * h, x2));
  const RigidBodyState x3 = add(x, k2, 0.5 * h);
  const RigidBodyDerivative k3 = rigid_body_derivative(x3, inertia, torque(t + 0.5 * h, x3));
  const RigidBodyState x4 = add(x, k3, h);
  const RigidBodyDerivative k4 = rigid_body_derivative(x4, inertia, torque(t + h, x4));
  RigidBodyDerivative sum;
  sum.attitude_dot =
      k1.attitude_dot + 2.0 * k2.attitude_dot + 2.0 * k3.attitude_dot + k4.attitude_dot;
  sum.rate_dot = k1.rate_dot + 2.0 * k2.rate_dot + 2.0 * k3.rate_dot + k4.rate_dot;
  RigidBodyState out = add(x, sum, h / 6.0);
  out.attitude.normalize();
  return out;
}

/// The twist of the attitude about the reference x axis (swing-twist decomposition),
/// in (-pi, pi]: the roll of docs/formats.md section 1 when the body spins about x.
[[nodiscard]] double twist_about_x(const Eigen::Quaterniond& body_to_reference) noexcept;

/// Kinetic energy and angular momentum (reference frame), for conservation checks.
[[nodiscard]] double kinetic_energy(const RigidBodyState& x,
                                    const Eigen::Vector3d& inertia) noexcept;
[[nodiscard]] Eigen::Vector3d angular_momentum(const RigidBodyState& x,
                                               const Eigen::Vector3d& inertia) noexcept;

}  // namespace spinroll::sim
