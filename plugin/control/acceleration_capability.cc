#include "plugin/control/acceleration_capability.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <stdexcept>

namespace rapr::control {

double MaxScale(const Vector9d& b, const Vector9d& c, const std::array<double, 9>& lim) noexcept {
  double alpha = INFINITY;
  for (int k = 0; k < 9; ++k) {
    if (std::abs(b[k]) > lim[k]) return 0;
    if (c[k] > 0) alpha = std::min(alpha, (lim[k] - b[k]) / c[k]);
    if (c[k] < 0) alpha = std::min(alpha, (-lim[k] - b[k]) / c[k]);
  }
  return alpha;
}

AccelerationCapability ComputeAccelerationCapability(const robot::RobotDescription& d,
                                                     const ControllerConfig& config,
                                                     const robot::Pose& pose, int samples) {
  robot::RobotKinematics kin(d);
  robot::RobotDynamics dyn(d);
  Vector9d q;
  robot::IkStatus ik = kin.InverseKinematics(pose, &q);
  if (ik == robot::IkStatus::kUnreachable || ik == robot::IkStatus::kNotFinite)
    throw std::runtime_error(std::string("accel: the pose has no IK solution (") + ToString(ik) +
                             ")");
  robot::KinematicState st;
  kin.Evaluate(pose, q, &st);
  if (!st.valid) throw std::runtime_error("accel: K_l is singular at this pose");
  robot::DynamicsTerms terms;
  dyn.Compute(st, Vector6d::Zero(), Matrix96d::Zero(), config.dynamics, &terms);
  TorqueDistribution dist;
  if (!dist.SetWeight(config.W)) throw std::runtime_error("accel: W is not SPD");
  // T = W^-1 J (J^T W^-1 J)^-1, column by column through Distribute with tau0 = 0.
  Eigen::Matrix<double, 9, 6> T;
  for (int c = 0; c < 6; ++c) {
    Vector9d col;
    if (!dist.Distribute(st.J, Vector6d::Unit(c), Vector9d::Zero(), &col))
      throw std::runtime_error("accel: J^T W^-1 J is singular");
    T.col(c) = col;
  }
  const Vector9d b = T * terms.g;
  AccelerationCapability r;
  r.holds_gravity = true;
  for (int k = 0; k < 9; ++k) r.holds_gravity &= std::abs(b[k]) <= config.torque_limit_Nm[k];
  auto reach = [&](const Vector3d& n, bool angular) {
    Vector6d a = Vector6d::Zero();
    (angular ? a.tail<3>() : a.head<3>()) = n;
    Vector9d c = T * (terms.M * a);
    return MaxScale(b, c, config.torque_limit_Nm);
  };
  r.worst_linear_mps2 = r.worst_angular_rad_per_s2 = INFINITY;
  auto consider = [&](const Vector3d& n) {
    double l = reach(n, false), a = reach(n, true);
    if (l < r.worst_linear_mps2) {
      r.worst_linear_mps2 = l;
      r.worst_linear_direction = n;
    }
    if (a < r.worst_angular_rad_per_s2) {
      r.worst_angular_rad_per_s2 = a;
      r.worst_angular_direction = n;
    }
  };
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < samples; ++i) {
    double z = 1.0 - 2.0 * (i + 0.5) / samples;
    double rr = std::sqrt(1 - z * z);
    consider(Vector3d(rr * std::cos(golden * i), rr * std::sin(golden * i), z));
  }
  for (int k = 0; k < 6; ++k) {
    Vector3d n = Vector3d::Zero();
    n[k / 2] = (k % 2) ? -1.0 : 1.0;
    consider(n);
    r.linear_axis_mps2[k] = reach(n, false);
    r.angular_axis_rad_per_s2[k] = reach(n, true);
  }
  return r;
}

}  // namespace rapr::control
