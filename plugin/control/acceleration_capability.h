// The acceleration the robot can reach at a pose, at rest, under the per-joint torque limit, with
// the torque distribution of eq. (18) and gravity: tau = T (M a + g), T = W^-1 J (J^T W^-1 J)^-1.
// For each direction n the largest alpha with |tau_k(alpha n)| <= limit_k for all k is found in
// closed form (tau is affine in alpha); the worst direction is searched over a Fibonacci sphere.
#pragma once

#include "plugin/control/controller.h"

namespace rapr::control {

struct AccelerationCapability {
  double worst_linear_mps2 = 0;  ///< min over directions of the reachable |a_lin|
  Vector3d worst_linear_direction = Vector3d::Zero();
  double worst_angular_rad_per_s2 = 0;
  Vector3d worst_angular_direction = Vector3d::Zero();
  /// Along +x, -x, +y, -y, +z, -z.
  std::array<double, 6> linear_axis_mps2{}, angular_axis_rad_per_s2{};
  bool holds_gravity = false;  ///< the static torque T g is within the limit
};

/// @param samples directions on the sphere searched for the worst case (plus the six axes).
AccelerationCapability ComputeAccelerationCapability(const robot::RobotDescription& d,
                                                     const ControllerConfig& config,
                                                     const robot::Pose& pose, int samples = 4000);

/// Largest alpha >= 0 with |b + alpha c| <= limit componentwise (0 when b itself is outside).
double MaxScale(const Vector9d& b, const Vector9d& c,
                const std::array<double, 9>& limit_Nm) noexcept;

}  // namespace rapr::control
