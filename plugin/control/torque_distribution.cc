#include "plugin/control/torque_distribution.h"

#include <Eigen/Cholesky>
#include <type_traits>

namespace rapr::control {

TorqueDistribution::TorqueDistribution() = default;

namespace {
Vector6d Solve(const Eigen::LLT<Matrix6d>& llt, const Vector6d& b) { return llt.solve(b); }
Vector6d Solve(const robot::Cholesky6& chol, const Vector6d& b) { return chol.Solve(b); }

bool IsDiagonal(const Matrix9d& A) {
  for (int c = 0; c < 9; ++c)
    for (int r = 0; r < 9; ++r)
      if (r != c && A(r, c) != 0.0) return false;
  return true;
}
}  // namespace

bool TorqueDistribution::SetWeight(const Matrix9d& W) noexcept {
  if (!W.allFinite() || (W - W.transpose()).norm() > 1e-12 * (1.0 + W.norm())) return false;
  Eigen::LLT<Matrix9d> llt(W);
  if (llt.info() != Eigen::Success) return false;
  W_inv_ = llt.solve(Matrix9d::Identity());
  W_inv_diagonal_ = W_inv_.diagonal();
  kind_ = W_inv_ == Matrix9d::Identity() ? WeightKind::kIdentity
          : IsDiagonal(W_inv_)           ? WeightKind::kDiagonal
                                         : WeightKind::kFull;
  return true;
}

bool TorqueDistribution::SetWeightDiagonal(const Vector9d& w) noexcept {
  if (!w.allFinite() || !(w.minCoeff() > 0)) return false;
  W_inv_ = w.cwiseInverse().asDiagonal();
  W_inv_diagonal_ = W_inv_.diagonal();
  kind_ = W_inv_ == Matrix9d::Identity() ? WeightKind::kIdentity : WeightKind::kDiagonal;
  return true;
}

void TorqueDistribution::WeightedJ(const Matrix96d& J, Matrix96d* WiJ) const noexcept {
  switch (kind_) {
    case WeightKind::kIdentity:
      *WiJ = J;
      break;
    case WeightKind::kDiagonal:
      *WiJ = W_inv_diagonal_.asDiagonal() * J;
      break;
    case WeightKind::kFull:
      WiJ->noalias() = W_inv_.lazyProduct(J);
      break;
  }
}

template <class Factor>
bool TorqueDistribution::Finish(const Matrix96d& J, const Matrix96d& WiJ, const Factor& llt,
                                bool factored, const Vector6d& u, const Vector9d& tau0,
                                Vector9d* tau, Matrix9d* N_J) noexcept {
  if (!factored) {
    tau->setZero();
    return false;
  }
  // (J^T)^+ = W^-1 J (J^T W^-1 J)^-1 and N_J = I9 - (J^T)^+ J^T, both through one factorisation
  // of J^T W^-1 J:  tau = (J^T)^+ u + N_J tau0 = tau0 + W^-1 J (J^T W^-1 J)^-1 (u - J^T tau0).
  // (Algebraically identical to (18); the form saves a second solve. N_J is only formed on
  // request.)
  Vector6d rhs = u;
  rhs.noalias() -= J.transpose() * tau0;
  *tau = tau0;
  tau->noalias() += WiJ * Solve(llt, rhs);
  if constexpr (std::is_same_v<Factor, Eigen::LLT<Matrix6d>>) {
    if (N_J) *N_J = Matrix9d::Identity() - WiJ * llt.solve(J.transpose());
  }
  if (!tau->allFinite()) {
    tau->setZero();
    return false;
  }
  return true;
}

bool TorqueDistribution::Distribute(const Matrix96d& J, const Vector6d& u, const Vector9d& tau0,
                                    Vector9d* tau, Matrix9d* N_J) const noexcept {
  Matrix96d WiJ;
  WeightedJ(J, &WiJ);
  const Eigen::LLT<Matrix6d> llt(robot::TransposeTimes(J, WiJ));
  return Finish(J, WiJ, llt, llt.info() == Eigen::Success, u, tau0, tau, N_J);
}

bool TorqueDistribution::Distribute(const Matrix96d& J, const robot::Cholesky6& JtJ_chol,
                                    const Vector6d& u, const Vector9d& tau0,
                                    Vector9d* tau) const noexcept {
  if (kind_ != WeightKind::kIdentity) return Distribute(J, u, tau0, tau);
  return Finish(J, J, JtJ_chol, JtJ_chol.ok(), u, tau0, tau, nullptr);
}

bool TorqueDistribution::DistributeMasked(const Matrix96d& J, uint32_t active_mask,
                                          const Vector6d& u, const Vector9d& tau0,
                                          Vector9d* tau) const noexcept {
  active_mask &= 0x1FFu;
  if (active_mask == 0x1FFu) return Distribute(J, u, tau0, tau);
  Vector9d s;
  for (int k = 0; k < 9; ++k) s[k] = (active_mask >> k) & 1u ? 1.0 : 0.0;
  // W_aa^-1 embedded in 9x9 (zero rows and columns for the inactive joints), and the prestress
  // the active joints aim at: with a full W the fixed tau_k = 0 of an inactive joint still
  // couples into the weighted norm, (tau - tau0)^T W (tau - tau0) = (tau_a - tau0'_a)^T W_aa
  // (tau_a - tau0'_a) + const with tau0'_a = tau0_a + W_aa^-1 W_ak tau0_k (zero coupling for a
  // diagonal W: tau0'_a = tau0_a).
  Matrix9d Wi;
  Vector9d tau0_a = tau0.cwiseProduct(s);
  if (kind_ != WeightKind::kFull) {
    Wi = (W_inv_diagonal_.cwiseProduct(s)).asDiagonal();
  } else {
    // W restricted to the active set, identity on the inactive ones, inverted, masked again.
    const Matrix9d W = W_inv_.inverse();
    Matrix9d Wm = s.asDiagonal() * W * s.asDiagonal();
    for (int k = 0; k < 9; ++k)
      if (s[k] == 0.0) Wm(k, k) = 1.0;
    const Eigen::LLT<Matrix9d> wl(Wm);
    if (wl.info() != Eigen::Success) {
      tau->setZero();
      return false;
    }
    Wi = s.asDiagonal() * wl.solve(Matrix9d::Identity()) * s.asDiagonal();
    const Vector9d tau0_off = tau0 - tau0_a;
    Vector9d w_off;
    w_off.noalias() = W * tau0_off;
    tau0_a.noalias() += Wi * w_off;
  }
  Matrix96d WiJ;
  WiJ.noalias() = Wi * J;
  const Eigen::LLT<Matrix6d> llt(robot::TransposeTimes(J, WiJ));
  if (!Finish(J, WiJ, llt, llt.info() == Eigen::Success, u, tau0_a, tau, nullptr)) return false;
  tau->array() *= s.array();  // exact zeros (WiJ's rows are zero there already)
  return true;
}

}  // namespace rapr::control
