#include "plugin/control/impedance.h"

namespace rapr::control {

void OrientationError(const Matrix3d& R, const Matrix3d& R_target, double* eta,
                      Vector3d* mu) noexcept {
  Eigen::Quaterniond q(Matrix3d(R.transpose() * R_target));
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1.0;
  *eta = q.w();
  *mu = q.vec();
}

Matrix6d KTilde(const Matrix3d& R, double eta, const Vector3d& mu, const Matrix6d& K) noexcept {
  // T = blockdiag(I3, 1/2 R (eta I + [mu]x)), so T K is K's top rows and the 3x3 block times K's
  // bottom rows (no 6x6 product with the zero blocks).
  const Matrix3d T_r = 0.5 * R * (eta * Matrix3d::Identity() + robot::Skew(mu));
  Matrix6d Kt;
  Kt.topRows<3>() = K.topRows<3>();
  Kt.bottomRows<3>().noalias() = T_r.lazyProduct(K.bottomRows<3>());
  return Kt;
}

void ComputeImpedance(const Pose& pose, const Vector6d& twist, const Target& target,
                      const ImpedanceGains& gains, const robot::DynamicsTerms& dyn,
                      ImpedanceOutput* out) noexcept {
  Vector6d Ct;
  Ct.noalias() = dyn.C * target.twist;
  ComputeImpedance(pose, twist, target, gains, dyn, Ct, out);
}

void ComputeImpedance(const Pose& pose, const Vector6d& twist, const Target& target,
                      const ImpedanceGains& gains, const robot::DynamicsTerms& dyn,
                      const Vector6d& C_times_target_twist, ImpedanceOutput* out) noexcept {
  Vector3d mu;
  OrientationError(pose.R_WB, target.pose.R_WB, &out->eta, &mu);
  out->zeta.head<3>() = target.pose.p_WP_W - pose.p_WP_W;
  out->zeta.tail<3>() = mu;
  out->Ktilde = KTilde(pose.R_WB, out->eta, mu, gains.K);
  out->u.noalias() = dyn.M * target.accel;
  out->u += C_times_target_twist;
  out->u += dyn.g;
  out->u.noalias() += gains.D * (target.twist - twist) + out->Ktilde * out->zeta;
}

}  // namespace rapr::control
