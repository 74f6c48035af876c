// Closed-form leg and platform kinematics and the Jacobians of eqs. (1)-(8)
// (scenes/robot/README.md).
//
// All methods are noexcept and allocate nothing (fixed-size Eigen): they are on the 2 kHz tick
// path.
#pragma once

#include <array>
#include <cstdint>

#include "plugin/robot/robot_description.h"
#include "plugin/robot/types.h"

namespace rapr::robot {

/// Outcome of an inverse-kinematics solve.
enum class IkStatus : uint8_t {
  kOk = 0,
  kUnreachable,    ///< |c| > hypot(alpha, beta) for some crank: no real solution
  kOutsideLimits,  ///< a solution exists but lies outside the joint's limits_rad
  kNotFinite,      ///< NaN/Inf input
};
const char* ToString(IkStatus s) noexcept;

/// Everything about one leg at one configuration (base frame unless noted).
struct LegState {
  Vector3d s_W_m = Vector3d::Zero();       ///< S_i, spherical-joint centre
  std::array<Vector3d, 3> tip_W_m{};       ///< P_k(q_k): B (k = 0), C_2, C_3
  std::array<Vector3d, 3> tip_rate_W_m{};  ///< t_k = dP_k/dq_k = a_k x (P_k - A_k)
  Vector3d d_W = Vector3d::UnitZ();        ///< unit distal-link direction (S - B)/l_d
  std::array<Vector3d, 2> e_W_m{};         ///< E_j, rod spherical joints on the distal link
  std::array<Vector3d, 2> rod_dir_W{};     ///< u_j = (E_j - C_j)/rho_j
  Matrix3d Jl = Matrix3d::Zero();          ///< J_li of eq. (6): J_li s_dot = K_li q_dot
  Matrix3d Kl = Matrix3d::Zero();          ///< K_li of eq. (6)
};

/// The robot's kinematic state at one configuration.
struct KinematicState {
  Pose pose;
  Vector9d q_rad = Vector9d::Zero();
  std::array<LegState, 3> legs;
  Matrix96d Jp = Matrix96d::Zero();  ///< eq. (5): s_dot = Jp t, block i = [I3, -[R u_i]x]
  Matrix96d J = Matrix96d::Zero();   ///< q_dot = J t, J = K_l^-1 J_l J_p
  Matrix6d JtJ = Matrix6d::Zero();   ///< J^T J = sum_i J_i^T J_i (twist estimate, M, distribution)
  bool valid = false;                ///< false when some K_li could not be inverted (NaN, singular)
};

/// Leg and platform kinematics of one robot description. Immutable after construction.
class RobotKinematics {
 public:
  explicit RobotKinematics(const RobotDescription& description);

  const RobotDescription& description() const noexcept { return d_; }

  /// Crank tip P_k(q) of joint k (0..2) of leg i, base frame.
  Vector3d CrankTip(int leg, int k, double q_rad) const noexcept;

  /// Leg IK: q (3) placing the spherical-joint centre at s_W_m, with the branch rule of the file.
  IkStatus LegInverse(int leg, const Vector3d& s_W_m, Vector3d* q_rad) const noexcept;

  /// Leg FK: S_i from the leg's three joint angles, assembly mode of the file.
  /// @return false when the rod constraints have no real solution (or NaN input).
  bool LegForward(int leg, const Vector3d& q_rad, Vector3d* s_W_m) const noexcept;

  /// Platform IK, eq. (1) and the leg IK: s_i = p + R u_i.
  IkStatus InverseKinematics(const Pose& pose, Vector9d* q_rad) const noexcept;

  /// Platform FK, eqs. (2)-(3): the leg FKs give S_i; the pose is the frame of the triangle
  /// S_1 S_2 S_3 (centroid, x towards S_1, z its normal) mapped from the same frame of the u_i:
  /// exact when the S_i are consistent. `fit_residual_m` (optional) receives the RMS distance
  /// between p + R u_i and the legs' S_i (quantisation and closure errors show up here).
  bool ForwardKinematics(const Vector9d& q_rad, Pose* pose,
                         double* fit_residual_m = nullptr) const noexcept;

  /// Fills `state` (legs, J_l, K_l, J_p, J, J^T J) at a pose and the joint angles that realise it.
  /// The spherical-joint centres are taken as p + R u_i.
  void Evaluate(const Pose& pose, const Vector9d& q_rad, KinematicState* state) const noexcept;

  /// ForwardKinematics(q) followed by Evaluate(pose, q) in one pass: the crank tips (one sincos
  /// per joint) are computed once and shared. The result is bitwise the one of the two calls.
  /// @return false when the FK has no solution (`state` is then unspecified); `state->valid` says
  ///         whether the Jacobians could be formed.
  bool EvaluateFromJoints(const Vector9d& q_rad, KinematicState* state,
                          double* fit_residual_m = nullptr) const noexcept;

  /// J_dot for twist t at `state` (analytic): J_dot = K^-1 (J_l_dot J_p + J_l J_p_dot - K_dot J).
  void JacobianDerivative(const KinematicState& state, const Vector6d& twist,
                          Matrix96d* Jdot) const noexcept;

  /// J_dot(twist) v, the 9-vector, without forming J_dot: the product JacobianDerivative(state,
  /// twist) * v evaluated leg by leg with each factor applied to v first (J_p v, J_p_dot v, J_i v
  /// are 3-vectors instead of 3x6 blocks):
  ///   (J_dot v)_i = K_li^-1 (J_li_dot (J_p v)_i + J_li (J_p_dot v)_i - K_li_dot (J_i v)),
  /// with J_li_dot, K_li_dot those of `twist`. Equal to the matrix form up to round-off
  /// (tests/robot/test_dynamics.cc). The controller tick uses it for the C t* of eq. (17).
  void JacobianDerivativeTimes(const KinematicState& state, const Vector6d& twist,
                               const Vector6d& v, Vector9d* Jdot_v) const noexcept;

  /// Least-squares twist from joint velocities: t = (J^T J)^-1 J^T q_dot (Cholesky of
  /// state.JtJ; LDLT when J^T J is not numerically positive definite).
  Vector6d TwistFromJointVelocity(const KinematicState& state, const Vector9d& qdot) const noexcept;

  /// Wraps q into [lower, lower + 2 pi); true when the result is within [lower, upper].
  bool WrapIntoLimits(int leg, int k, double* q_rad) const noexcept;

  /// The full 9x9 block-diagonal J_l and K_l of a state.
  static Matrix9d BlockJl(const KinematicState& state) noexcept;
  static Matrix9d BlockKl(const KinematicState& state) noexcept;

 private:
  using Tips = std::array<Vector3d, 3>;
  void CrankTips(int leg, const Vector3d& q_rad, Tips* tips) const noexcept;
  // The crank tips of all nine joints (q_rad[3 i + k] is joint k of leg i), bitwise CrankTip's.
  void AllCrankTips(const Vector9d& q_rad, std::array<Tips, 3>* tips) const noexcept;
  // P_k = A_k + cos q c0_k + sin q (a_k x c0_k) from sin q and cos q: CrankTip's and AllCrankTips's
  // one expression.
  Vector3d TipFrom(int leg, int k, double sin_q, double cos_q) const noexcept;
  bool LegForwardFromTips(int leg, const Tips& tips, Vector3d* s_W_m) const noexcept;
  // FK of eqs. (2)-(3) from the three spherical-joint centres of the legs' FK.
  bool PoseFromCentres(const std::array<Vector3d, 3>& s, Pose* pose,
                       double* fit_residual_m) const noexcept;
  void EvaluateLeg(int leg, const Vector3d& s_W_m, const Tips& tips, LegState* ls) const noexcept;
  // Legs, J_p, J, J^T J once the legs' crank tips are known.
  void EvaluateWithTips(const Pose& pose, const Vector9d& q_rad, const std::array<Tips, 3>& tips,
                        KinematicState* state) const noexcept;

  RobotDescription d_;
  std::array<std::array<Vector3d, 3>, 3> axis_x_c0_;  // a_k x c0_k
  Vector3d u_bar_B_m_ = Vector3d::Zero();             // centroid of the u_i
  Matrix3d frame_u_T_ = Matrix3d::Identity();         // F_u^T of eq. (3), constant
  // Per leg, from the description (issue 13: divisions by constants on the tick became products):
  // lambda_j = e_j / l (E_j's place on the distal link), 1 / l, 1 / l_j (rods), 1 / (2 e_j).
  std::array<std::array<double, 2>, 3> lambda_{}, inv_rod_length_{}, inv_two_e_{};
  std::array<double, 3> inv_distal_length_{};
};

}  // namespace rapr::robot
