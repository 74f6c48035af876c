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
  const Matrix6d A = J.transpose() * WiJ;
  Eigen::LLT<Matrix6d> llt(A);
  const Matrix6d JtJ = J.transpose() * J;
  Eigen::LLT<Matrix6d> llt2(JtJ);
  if (llt.info() != Eigen::Success || llt2.info() != Eigen::Success) {
    tau->setZero();
    return false;
  }
  *tau = WiJ * llt.solve(u);
  // N_J tau0 = tau0 - J (J^T J)^-1 J^T tau0.
  *tau += tau0 - J * llt2.solve(J.transpose() * tau0);
  if (N_J) *N_J = Matrix9d::Identity() - J * llt2.solve(J.transpose());
  if (!tau->allFinite()) {
    tau->setZero();
    return false;
  }
  return true;
}

}  // namespace rapr::control
