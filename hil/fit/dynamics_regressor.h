// The identification regressor of the robot's dynamics, derived analytically:
//
//   J^T tau = Y(q, q_dot, q_ddot) theta          (6 rows per sample: the twist coordinates)
//
// Only J^T tau is seen by the dynamics of a redundantly actuated robot: the 3 internal-force
// directions of the 9 torques (the null space of J^T) load the closed chains, not the motion, so
// 6 equations per sample, not 9. theta (kNumDynamicsParameters, names in DynamicsParameterNames)
// is linear in the model:
//
//   platform (+ payload) as one rigid body about P, body frame: m, h = m c (3), I_P (6):
//     f   = m (p_ddot - g) + ([w_dot]x + [w]x[w]x) R h
//     n_P = (R h) x (p_ddot - g) + I_W w_dot + w x I_W w,       I_W = R I_P R^T
//   joint side (I_m q_ddot_k), per joint Coulomb (F_c,k tanh(q_dot_k / v_s)), viscous (F_v,k
//   q_dot_k) and torque offset (tau_0,k): J^T e_k times the factor;
//   crank k (same in every leg): inertia about its axis I_A,k (q_ddot_k) and first moment
//   m_k f_k (the weight: -g . t_k);
//   distal link and rods as slender bars (zero axial inertia, as the model's LinkInertia): a bar
//   from X (B or C_j) along the unit u (d or u_j) is the line mass with zeroth, first and second
//   moments about X: m0 = m, m1 = m f l, m2 = I_perp + m (f l)^2. Its virtual work gives
//     J_X^T (m0 (X_ddot - g) + m1 u_ddot) + J_u^T (m1 (X_ddot - g) + m2 u_ddot)
//   with J_X, J_u the Jacobians of X and u with respect to the twist.
//
// Why analytic and not ceres::Jet through a templated robot model: the model is linear in theta, so
// Y is the exact Jacobian of the residual and costs one pass of closed-form kinematics per sample;
// measured (rapr bench fit) against RobotDynamics::Compute + LinkInertia, which a Jet version would
// run with 53 partials per scalar. See hil/fit/README.md for the figures.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "plugin/robot/kinematics.h"

namespace rapr::fit {

/// Indices into theta.
enum DynamicsParameter : int {
  kPlatformMass = 0,       ///< kg, platform + payload
  kPlatformFirstMoment,    ///< 3: m c, body frame, kg m (x, y, z)
  kPlatformInertia = 4,    ///< 6: about P, body frame: xx yy zz xy xz yz, kg m^2
  kJointSideInertia = 10,  ///< I_m, kg m^2
  kCrankInertia = 11,      ///< 3: I_A,k about the crank axis, kg m^2
  kCrankFirstMoment = 14,  ///< 3: m_k f_k, kg (times the crank vector: the lever of the weight)
  kDistalM0 = 17,          ///< distal bar: m0 kg, m1 kg m, m2 kg m^2 (about B)
  kRodM0 = 20,             ///< rod j: m0, m1, m2 at 20 + 3 j (about C_j)
  kCoulomb = 26,           ///< 9: F_c,k N m
  kViscous = 35,           ///< 9: F_v,k N m s/rad
  kTorqueOffset = 44,      ///< 9: tau_0,k N m
  kNumDynamicsParameters = 53
};

/// Parameter names, e.g. "platform.mass_kg", "friction.q11.coulomb_Nm" (joint names of the file).
std::vector<std::string> DynamicsParameterNames(const robot::RobotDescription& d);

/// theta of a robot file (its links, platform + payload, per-joint friction; offsets 0).
Eigen::VectorXd DynamicsParametersOf(const robot::RobotDescription& d);

/// Writes theta back into a robot file's schema: platform mass and inertia stay the nominal
/// `base`'s, what theta carries beyond them becomes the payload (mass, COM, inertia about its COM);
/// links from the bar moments (the cranks' masses are not identifiable, only m f: the mass is kept
/// and f changed); per-joint friction. A value that cannot be written (a non-physical payload, a
/// COM fraction outside [0, 1], ...) keeps `base`'s value and is named in `*warnings`.
robot::RobotDescription DescriptionFromParameters(const robot::RobotDescription& base,
                                                  const Eigen::VectorXd& theta,
                                                  std::vector<std::string>* warnings);

using RegressorRow = Eigen::Matrix<double, 6, kNumDynamicsParameters>;

/// Evaluates Y for one sample. Geometry (the kinematics) is the description's; the inertial and
/// friction values in it are not used. Thread-compatible; no allocation per call.
class DynamicsRegressor {
 public:
  /// @param smooth_sign_velocity_rad_per_s v_s of the Coulomb term tanh(q_dot / v_s), > 0.
  DynamicsRegressor(const robot::RobotDescription& geometry, double smooth_sign_velocity_rad_per_s);

  /// Y at (q, q_dot, q_ddot) and, optionally, the platform's pose, twist and twist rate (from FK,
  /// the least-squares twist and t_dot = (J^T J)^-1 J^T (q_ddot - J_dot t)).
  /// @return false when FK fails or J is singular at q (the sample must be skipped).
  bool Evaluate(const robot::Vector9d& q_rad, const robot::Vector9d& qdot_rad_per_s,
                const robot::Vector9d& qddot_rad_per_s2, RegressorRow* Y,
                robot::KinematicState* state = nullptr) const noexcept;

  /// Y at a known pose, twist and twist rate, with q the IK of the pose (the synthetic path: no FK,
  /// no least-squares twist). q_dot = J t, q_ddot = J t_dot + J_dot t are returned.
  bool EvaluateAtPose(const robot::Pose& pose, const robot::Vector6d& twist,
                      const robot::Vector6d& twist_rate, RegressorRow* Y, robot::Vector9d* q_rad,
                      robot::Vector9d* qdot, robot::Vector9d* qddot,
                      robot::KinematicState* state = nullptr) const noexcept;

  const robot::RobotKinematics& kinematics() const noexcept { return kin_; }
  double smooth_sign_velocity() const noexcept { return v_s_; }

 private:
  void Fill(const robot::KinematicState& st, const robot::Vector6d& t, const robot::Vector6d& tdot,
            const robot::Vector9d& qd, const robot::Vector9d& qdd, RegressorRow* Y) const noexcept;

  robot::RobotKinematics kin_;
  double v_s_;
};

}  // namespace rapr::fit
