// Task-space dynamics of eqs. (11)-(16): M(x) t_dot + C(x, t) t + g(x) = u = J^T tau.
//
//   M = blockdiag(m_p I3, R I_p R^T) + I_m J^T J       (I_m on the joint side, README)
//   C = blockdiag(0,      [w]x R I_p R^T) + I_m J^T J_dot
//   g = [m_p (-gravity); 0] + (links, switchable) J^T dV/dq + J_p^T dV/ds
// The moving links' masses enter g only, through their potential energy V(q, s) (eq. 16 neglects
// their inertia). With these M and C, M_dot - 2C is skew-symmetric. noexcept, no allocation.
//
// The paper's form EXTENDED (not in the paper): an optional rigid payload fixed to the platform
// (robot file `payload:` mass m_l, COM c_B in the platform frame, inertia I_l about its COM). With
// c = R c_B, I_c = R I_l R^T and T = [I3, -[c]x; 0, I3] (twist at P -> twist at the payload's COM),
// the payload adds, as the rigid body it is, written at P:
//   M_l = T^T blockdiag(m_l I3, I_c) T      = [m_l I3, -m_l [c]x; m_l [c]x, I_c - m_l [c]x [c]x]
//   C_l = T^T blockdiag(m_l I3, I_c) T_dot + T^T blockdiag(0, [w]x I_c) T
//       = [0, -m_l [w x c]x; 0, -m_l [c]x [w x c]x + [w]x I_c]
//   g_l = T^T [m_l (-gravity); 0]           = [m_l (-gravity); c x m_l (-gravity)]
// (the congruence keeps M_dot - 2C skew-symmetric). Without a payload nothing is added: M, C, g are
// the paper's expressions above, bit for bit (tests/robot/test_dynamics.cc).
#pragma once

#include "plugin/robot/kinematics.h"

namespace rapr::robot {

struct DynamicsOptions {
  bool include_link_gravity = true;  ///< add the links' weight to g (the paper's experiments do)
  /// Add the moving links' inertia to M (default off = the paper's eq. 16): each crank's rotation,
  /// each distal link's and rod's COM translation and rotation perpendicular to its axis, as
  /// M += sum m J_c^T J_c + I J_w^T J_w with J_c, J_w the Jacobians of the link's COM velocity and
  /// angular velocity with respect to the twist. C is left without the links' Coriolis terms, so
  /// M_dot - 2C is no longer skew-symmetric with this option on.
  bool include_link_inertia = false;
};

struct DynamicsTerms {
  Matrix6d M = Matrix6d::Identity();    ///< task-space inertia, [kg, kg m^2] blocks
  Matrix6d C = Matrix6d::Zero();        ///< Coriolis/centrifugal matrix
  Vector6d g = Vector6d::Zero();        ///< gravity wrench [N; N m about P], base frame
  Vector6d g_links = Vector6d::Zero();  ///< the links' part of g (zero when switched off)
};

class RobotDynamics {
 public:
  explicit RobotDynamics(const RobotDescription& description);

  /// M, C, g at `state` (as RobotKinematics::Evaluate fills it, J^T J included) with twist `twist`
  /// and the J_dot of that twist.
  void Compute(const KinematicState& state, const Vector6d& twist, const Matrix96d& Jdot,
               const DynamicsOptions& options, DynamicsTerms* out) const noexcept;

  /// M, g and g_links of Compute (bitwise the same), without C (left as it is) and so without the
  /// twist or J_dot: what the controller tick needs besides C t* (CoriolisTimes).
  void ComputeInertiaGravity(const KinematicState& state, const DynamicsOptions& options,
                             DynamicsTerms* out) const noexcept;

  /// C(x, t) v, the 6-vector, without forming C: the paper's C x_dot* of eq. (17) (v = t*)
  /// evaluated as
  ///   C v = I_m J^T (J_dot(t) v) + [0; [w]x I_W v_w]   (+ the payload's C_l v, header comment)
  /// with `Jdot_v` = J_dot(t) v from RobotKinematics::JacobianDerivativeTimes. Equal to
  /// Compute's C times v up to round-off (tests/robot/test_dynamics.cc).
  Vector6d CoriolisTimes(const KinematicState& state, const Vector6d& twist, const Vector6d& v,
                         const Vector9d& Jdot_v) const noexcept;

  /// The links' contribution to M at `state` (what include_link_inertia adds).
  Matrix6d LinkInertia(const KinematicState& state) const noexcept;

  /// Potential energy of the platform, the payload (if any) and, when included, the links, J;
  /// zero at z = 0.
  double PotentialEnergy(const KinematicState& state,
                         const DynamicsOptions& options) const noexcept;

  /// Kinetic energy 1/2 t^T M t of the model (platform + payload + reflected joint inertia), J.
  static double KineticEnergy(const DynamicsTerms& terms, const Vector6d& twist) noexcept {
    return 0.5 * twist.dot(terms.M * twist);
  }

 private:
  // M, g, g_links of Compute given I_W = R I_p R^T.
  void InertiaGravity(const KinematicState& state, const Matrix3d& I_W,
                      const DynamicsOptions& options, DynamicsTerms* out) const noexcept;
  // Adds the payload's M_l and g_l (header comment) to `out`.
  void AddPayloadInertiaGravity(const KinematicState& state, DynamicsTerms* out) const noexcept;
  // Adds the payload's C_l (header comment) to `out`.
  void AddPayloadCoriolis(const KinematicState& state, const Vector6d& twist,
                          DynamicsTerms* out) const noexcept;
  // dV/dq (9) and dV/ds (9) of the links' potential energy at `state`.
  void LinkPotentialGradient(const KinematicState& state, Vector9d* dV_dq,
                             Vector9d* dV_ds) const noexcept;

  RobotDescription d_;
  // The links' potential gradient is linear in constants of the description (issue 13: the tick
  // summed ten mass-fraction products a leg): dV/dq_k = w_q[i][k] . (a_k x (P_k - A_k)) and
  // dV/ds_i = w_s[i], with w_q[i][k] = -(the mass share that moves with crank k's tip) gravity and
  // w_s[i] = -(the share that moves with S_i) gravity (LinkPotentialGradient's comments).
  std::array<std::array<Vector3d, 3>, kNumLegs> link_weight_q_W_N_{};
  std::array<Vector3d, kNumLegs> link_weight_s_W_N_{};
};

}  // namespace rapr::robot
