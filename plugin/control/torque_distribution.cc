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
  const Matrix96d WiJ = W_inv_ * J;
  Eigen::LLT<Matrix6d> llt(J.transpose() * WiJ);
  if (llt.info() != Eigen::Success) {
    tau->setZero();
    return false;
  }
  *tau = WiJ * llt.solve(u);
  // N_J tau0 = tau0 - J (J^T J)^-1 J^T tau0; J^T J is only factorised when it is needed.
  const bool need_null = N_J != nullptr || !tau0.isZero(0.0);
  if (need_null) {
    Eigen::LLT<Matrix6d> llt2(J.transpose() * J);
    if (llt2.info() != Eigen::Success) {
      tau->setZero();
      return false;
    }
    *tau += tau0 - J * llt2.solve(J.transpose() * tau0);
    if (N_J) *N_J = Matrix9d::Identity() - J * llt2.solve(J.transpose());
  }
  if (!tau->allFinite()) {
    tau->setZero();
    return false;
  }
  return true;
}

}  // namespace rapr::control
