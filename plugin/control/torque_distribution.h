// Torque distribution of eq. (18) for the redundantly actuated robot (9 joints, 6 DoF):
//
//   tau = (J^T)^+ u + N_J tau0,   (J^T)^+ = W^-1 J (J^T W^-1 J)^-1,   N_J = I9 - (J^T)^+ J^T
//
// so that J^T tau = u for any SPD weight W, and J^T N_J tau0 = 0 (tau0 is internal prestress).
// N_J is the W-weighted projector of the paper: idempotent, W N_J symmetric; it is the orthogonal
// projector onto ker J^T only when W = c I.
// noexcept, no allocation.
#pragma once

#include <cstdint>

#include <Eigen/Cholesky>

#include "plugin/robot/cholesky6.h"
#include "plugin/robot/types.h"

namespace rapr::control {

using robot::Matrix6d;
using robot::Matrix96d;
using robot::Matrix9d;
using robot::Vector6d;
using robot::Vector9d;

class TorqueDistribution {
 public:
  /// W = identity.
  TorqueDistribution();
  /// @return false (and keeps the previous W) when W is not symmetric positive definite.
  bool SetWeight(const Matrix9d& W) noexcept;
  bool SetWeightDiagonal(const Vector9d& w) noexcept;
  const Matrix9d& weight_inverse() const noexcept { return W_inv_; }

  /// tau from u and tau0 at Jacobian J, eq. (18). `N_J` (optional) receives I9 - (J^T)^+ J^T with
  /// the W-weighted (J^T)^+ = W^-1 J (J^T W^-1 J)^-1.
  /// @return false when J^T W^-1 J cannot be factorised or the result is not finite; tau is then
  ///         zero.
  bool Distribute(const Matrix96d& J, const Vector6d& u, const Vector9d& tau0, Vector9d* tau,
                  Matrix9d* N_J = nullptr) const noexcept;

  /// The same tau, given the Cholesky factorisation of J^T J at this J (the controller has it from
  /// the twist estimate): with W = I it is J^T W^-1 J and is reused; any other W factorises its
  /// own.
  /// @return as Distribute (false as well when `JtJ_chol` failed, !ok(), and W = I).
  bool Distribute(const Matrix96d& J, const robot::Cholesky6& JtJ_chol, const Vector6d& u,
                  const Vector9d& tau0, Vector9d* tau) const noexcept;

  /// Eq. (18) with some actuators out of service (the degraded mode of a lost drive): bit k of
  /// `active_mask` set = joint k takes torque. The form chosen: J's rows (J^T's columns) of the
  /// inactive joints removed, i.e. with the active set a,
  ///   tau_a = tau0_a + W_aa^-1 J_a (J_a^T W_aa^-1 J_a)^-1 (u - J_a^T tau0_a),   tau_k = 0 (k not
  ///   in a)
  /// which is the minimiser of (tau - tau0)^T W (tau - tau0) subject to J^T tau = u and tau_k = 0
  /// (the full distribution with those torques forced to zero; tests/control compares the two).
  /// Implemented with 9x9 masks (W_aa^-1 embedded, zero elsewhere): no allocation. A full mask
  /// (0x1FF) gives Distribute(J, u, tau0, tau).
  /// @return false (tau zero) when J_a^T W_aa^-1 J_a cannot be factorised (too few actuators or a
  ///         singular configuration for the remaining ones) or the result is not finite.
  bool DistributeMasked(const Matrix96d& J, uint32_t active_mask, const Vector6d& u,
                        const Vector9d& tau0, Vector9d* tau) const noexcept;

  /// True when W = I exactly (then J^T W^-1 J = J^T J).
  bool weight_is_identity() const noexcept { return kind_ == WeightKind::kIdentity; }

 private:
  enum class WeightKind : uint8_t { kIdentity, kDiagonal, kFull };
  // W^-1 J without a 9x9 product where W^-1 is the identity or diagonal.
  void WeightedJ(const Matrix96d& J, Matrix96d* WiJ) const noexcept;
  // tau = tau0 + W^-1 J (J^T W^-1 J)^-1 (u - J^T tau0), from the factorisation of J^T W^-1 J
  // (Eigen::LLT, or robot::Cholesky6 without N_J); `factored` false: tau zero, false returned.
  template <class Factor>
  static bool Finish(const Matrix96d& J, const Matrix96d& WiJ, const Factor& llt, bool factored,
                     const Vector6d& u, const Vector9d& tau0, Vector9d* tau,
                     Matrix9d* N_J) noexcept;

  Matrix9d W_inv_ = Matrix9d::Identity();
  Vector9d W_inv_diagonal_ = Vector9d::Ones();
  WeightKind kind_ = WeightKind::kIdentity;
};

}  // namespace rapr::control
