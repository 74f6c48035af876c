#include "plugin/control/torque_distribution.h"

#include <Eigen/Cholesky>

namespace rapr::control {

TorqueDistribution::TorqueDistribution() = default;

bool TorqueDistribution::SetWeight(const Matrix9d& W) noexcept {
  if (!W.allFinite() || (W - W.transpose()).norm() > 1e-12 * (1.0 + W.norm())) return false;
  Eigen::LLT<Matrix9d> llt(W);
  if (llt.info() != Eigen::Success) return false;
  W_inv_ = llt.solve(Matrix9d::Identity());
  return true;
}

bool TorqueDistribution::SetWeightDiagonal(const Vector9d& w) noexcept {
  if (!w.allFinite() || !(w.minCoeff() > 0)) return false;
  W_inv_ = w.cwiseInverse().asDiagonal();
  return true;
}

bool TorqueDistribution::Distribute(const Matrix96d& J, const Vector6d& u, const Vector9d& tau0,
                                    Vector9d* tau, Matrix9d* N_J) const noexcept {
  // (J^T)^+ = W^-1 J (J^T W^-1 J)^-1 and N_J = I9 - (J^T)^+ J^T, both through one factorisation
  // of J^T W^-1 J:  tau = (J^T)^+ u + N_J tau0 = tau0 + W^-1 J (J^T W^-1 J)^-1 (u - J^T tau0).
  // (Algebraically identical to (18); the form saves a second solve. N_J is only formed on
  // request.)
  const Matrix96d WiJ = W_inv_ * J;
  Eigen::LLT<Matrix6d> llt(J.transpose() * WiJ);
  if (llt.info() != Eigen::Success) {
    tau->setZero();
    return false;
  }
  *tau = tau0 + WiJ * llt.solve(u - J.transpose() * tau0);
  if (N_J) *N_J = Matrix9d::Identity() - WiJ * llt.solve(J.transpose());
  if (!tau->allFinite()) {
    tau->setZero();
    return false;
  }
  return true;
}

}  // namespace rapr::control
