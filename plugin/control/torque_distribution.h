// Torque distribution of eq. (18) for the redundantly actuated robot (9 joints, 6 DoF):
//
//   tau = (J^T)^+ u + N_J tau0,   (J^T)^+ = W^-1 J (J^T W^-1 J)^-1,   N_J = I9 - (J^T)^+ J^T
//
// so that J^T tau = u for any SPD weight W, and J^T N_J tau0 = 0 (tau0 is internal prestress).
// N_J is the W-weighted projector of the paper: idempotent, W N_J symmetric; it is the orthogonal
// projector onto ker J^T only when W = c I.
// noexcept, no allocation.
#pragma once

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

 private:
  Matrix9d W_inv_ = Matrix9d::Identity();
};

}  // namespace rapr::control
