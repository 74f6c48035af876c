// The impedance law of eq. (17) with the K-tilde of eq. (21), read as scenes/robot/README.md says:
//
//   u = M t_dot* + C t* + g + D (t* - t) + K~ zeta
//   zeta = [p* - p; mu],  (eta, mu) the unit quaternion of R^T R*, eta >= 0
//   K~   = blockdiag(I3, 1/2 R (eta I3 + [mu]x)) K
//
// With this K~, (t* - t)^T K~ = zeta_dot^T K holds exactly, so V = 1/2 e^T M e + 1/2 zeta^T K zeta
// (e = t* - t) has V_dot = -e^T D e - e^T w_e (eqs. 19-22). noexcept, no allocation.
#pragma once

#include "plugin/robot/dynamics.h"

namespace rapr::control {

using robot::Matrix3d;
using robot::Matrix6d;
using robot::Pose;
using robot::Vector3d;
using robot::Vector6d;

/// Desired motion: pose, twist [v; w] (base frame) and its time derivative.
struct Target {
  Pose pose;
  Vector6d twist = Vector6d::Zero();
  Vector6d accel = Vector6d::Zero();
};

/// Stiffness K (6x6, [N/m | N m]) and damping D (6x6, [N s/m | N m s/rad]).
struct ImpedanceGains {
  Matrix6d K = Matrix6d::Zero();
  Matrix6d D = Matrix6d::Zero();
  /// Eq. (23): K = diag(Kt I3, Kr I3), D = diag(Dt I3, Dr I3).
  static ImpedanceGains Diagonal(double Kt, double Kr, double Dt, double Dr) {
    ImpedanceGains g;
    g.K.diagonal() << Kt, Kt, Kt, Kr, Kr, Kr;
    g.D.diagonal() << Dt, Dt, Dt, Dr, Dr, Dr;
    return g;
  }
};

struct ImpedanceOutput {
  Vector6d u = Vector6d::Zero();     ///< task-space wrench command [N; N m]
  Vector6d zeta = Vector6d::Zero();  ///< configuration error [m; unitless]
  double eta = 1;                    ///< scalar part of the error quaternion
  Matrix6d Ktilde = Matrix6d::Zero();
};

/// Error quaternion (eta, mu) of R^T R*, sign chosen so that eta >= 0.
void OrientationError(const Matrix3d& R, const Matrix3d& R_target, double* eta,
                      Vector3d* mu) noexcept;

/// K~ of eq. (21).
Matrix6d KTilde(const Matrix3d& R, double eta, const Vector3d& mu, const Matrix6d& K) noexcept;

/// Eq. (17), with C t* = dyn.C * target.twist.
void ComputeImpedance(const Pose& pose, const Vector6d& twist, const Target& target,
                      const ImpedanceGains& gains, const robot::DynamicsTerms& dyn,
                      ImpedanceOutput* out) noexcept;

/// Eq. (17) with the term C t* given (`C_times_target_twist`, e.g. RobotDynamics::CoriolisTimes:
/// the paper's C x_dot* evaluated without forming C); dyn.C is not read. The same u as the
/// overload above up to the round-off of C t* (tests/control/test_impedance.cc).
void ComputeImpedance(const Pose& pose, const Vector6d& twist, const Target& target,
                      const ImpedanceGains& gains, const robot::DynamicsTerms& dyn,
                      const Vector6d& C_times_target_twist, ImpedanceOutput* out) noexcept;

}  // namespace rapr::control
