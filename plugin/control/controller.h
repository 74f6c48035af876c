// The controller tick: joint measurements in, joint torques out (kinematics + dynamics + impedance
// law (17) + torque distribution (18) + saturation). This is what runs at 2 kHz on the real robot.
//
// Contract of Step*(): noexcept, no heap allocation, no exceptions. A NaN/Inf input, a failed FK or
// a failed factorisation gives zero torque with kFlagFault (and the cause's flag) set.
#pragma once

#include <array>
#include <cstdint>

#include "plugin/control/impedance.h"
#include "plugin/control/torque_distribution.h"
#include "plugin/robot/dynamics.h"

namespace rapr::control {

using robot::KinematicState;
using robot::Vector9d;

/// Control modes of the paper.
enum class ControlMode : uint8_t {
  kCollaborative = 0,  ///< K = 0, t* = 0, damping D_collab (default 0): gravity compensation
  kTask = 1,           ///< K, D of eq. (23), target from a trajectory
  kVirtualWall = 2,    ///< collaborative inside a vertical cylinder, task-mode K, D outside it
};
const char* ToString(ControlMode m) noexcept;

/// How a torque vector that exceeds the per-joint limits is brought back inside them.
enum class SaturationPolicy : uint8_t {
  /// tau *= min_k(limit_k / |tau_k|): keeps the direction of tau (and so of the wrench J^T tau),
  /// shrinks its magnitude. Default: a pure scaling never creates a wrench the law did not ask for.
  kScaleUniform = 0,
  /// tau_k = clamp(tau_k, -limit_k, limit_k) per joint: keeps the unsaturated joints' torque, but
  /// the resulting wrench generally points elsewhere (and prestress is not preserved).
  kClipPerJoint = 1,
};

/// Vertical cylinder of the virtual wall (Fig. 10), base frame.
struct VirtualWall {
  Eigen::Vector2d centre_xy_m = Eigen::Vector2d::Zero();
  double radius_m = 0.1;
};

enum ControllerFlag : uint32_t {
  kFlagNone = 0,
  kFlagSaturated = 1u << 0,    ///< the torque limit bit this tick
  kFlagFault = 1u << 1,        ///< zero torque was output (see the other bits for the cause)
  kFlagNotFinite = 1u << 2,    ///< an input was NaN/Inf
  kFlagFkFailed = 1u << 3,     ///< forward kinematics had no solution
  kFlagSolveFailed = 1u << 4,  ///< J^T W^-1 J could not be factorised, or K_l is singular
  kFlagOutsideWall = 1u << 5,  ///< virtual wall mode: the platform is outside the cylinder
  /// Degraded: some actuators or joint sensors are out of service (SetMasks) this tick.
  kFlagDegraded = 1u << 6,
  /// Degraded, and the remaining actuators or sensors do not determine the platform at this pose
  /// (too few, or singular: see DegradedConfig::min_conditioning_ratio): zero torque output.
  kFlagDegradedSingular = 1u << 7,
};

/// What the bench does when ONE drive is lost (its fault, overcurrent/overtemperature/I2t, or its
/// silence, power loss).
enum class DriveFaultPolicy : uint8_t {
  /// The master isolates that drive and keeps the others enabled; the controller drops the
  /// actuator from (18) (and its encoder from the kinematics when it no longer reports) and holds
  /// the pose at the fault. Default: the robot has 9 actuators for 6 DoF.
  kDegraded = 0,
  kQuickStop = 1,  ///< the master quick-stops every drive (the platform, without brakes, sinks)
};
/// What the controller side does when the encoder consistency monitor names a joint.
enum class EncoderFaultPolicy : uint8_t {
  kDegraded = 0,  ///< drop that joint from the kinematics (8 encoders), hold the pose. Default.
  kStop = 1,      ///< the controller side stops (zero torque, drives disabled)
};

/// The degraded mode and the encoder consistency monitor (plugin/tick ControllerSide applies them;
/// scenario key `controller:`).
struct DegradedConfig {
  DriveFaultPolicy on_drive_fault = DriveFaultPolicy::kDegraded;
  EncoderFaultPolicy on_encoder_fault = EncoderFaultPolicy::kDegraded;
  /// The remaining rows J_r of J (actuators, and sensors) must keep
  /// lambda_min(J_r^T J_r) >= ratio * lambda_min(J^T J): a whole leg lost leaves rank 5 (the
  /// platform can turn about the line through the other two spherical joints), ratio ~ 1e-16.
  double min_conditioning_ratio = 0.02;
  /// A drive whose feedback is flagged (JointFeedback::fault_mask) this many cycles in a row, its
  /// statusword not showing Fault, no longer reports: its encoder is dropped with its actuator
  /// (one or two lost frames are ridden through: the master holds the last sample).
  int silent_cycles = 3;
  /// Encoder consistency monitor (9 encoders for 6 DoF: a 3-dimensional parity space). Over the
  /// last `monitor_window_ticks` (<= 100) ticks evaluated with every encoder, dq = q(now) -
  /// q(now - window) and Jm = (J(now) + J(now - window)) / 2 (trapezoid: dq = integral of J t dt
  /// up to second order in the window); the parity residual r = (I9 - Jm (Jm^T Jm)^-1 Jm^T) dq
  /// must stay below monitor_threshold_rad + monitor_relative * |dq| + |(J(now) - J(now -
  /// window)) dx| (the model's error, e.g. an as-built robot against the nominal file, scales with
  /// the motion; the last term, dx the least-squares motion, bounds the linearisation's error,
  /// which dominates near a leg's singular configuration where the joints move fast). Above it for
  /// `monitor_confirm_ticks` in a row naming the same joint: the joint m whose column of the
  /// projector best explains r (max |r_m| / sqrt(P_mm)) is named. It watches while the platform
  /// moves, with every joint slower than 1/54 of twice the drives' overspeed (1 rad/s here;
  /// ControllerSide): faster moves (near a leg's singular configuration, a free fall) leave
  /// residuals that are not a fault's. A frozen joint the motion does not turn leaves no residual
  /// (and no pose error).
  bool encoder_monitor = true;
  int monitor_window_ticks = 20;
  double monitor_threshold_rad = 2e-4;
  double monitor_relative = 0.1;
  int monitor_confirm_ticks = 2;
};
const char* ToString(DriveFaultPolicy p) noexcept;
const char* ToString(EncoderFaultPolicy p) noexcept;

/// The joint velocity the friction compensation evaluates its model at.
enum class FrictionVelocity : uint8_t {
  /// Task mode: the target's joint velocity J t* (feedforward, free of the velocity estimate's
  /// noise); collaborative and virtual-wall modes: the measured J t. Default.
  kTargetInTask = 0,
  kMeasured = 1,  ///< always the measured joint velocity J t
};

/// Joint friction compensation (NOT the paper's law, which models no friction; off by default).
/// tau_f,k = F_c,k tanh(qdot_k / v_s) + F_v,k qdot_k is added to the torque of (18) before the
/// saturation. The smoothing: tanh(qdot / v_s) replaces sign(qdot) so that the compensation is
/// continuous through zero velocity (slope F_c / v_s there, so |tau_f| < F_c always and a robot at
/// rest, whose estimated velocity is encoder noise, gets a small torque the joint's static friction
/// holds); v_s = `smoothing_rad_per_s`. F_c, F_v: the robot file's per-joint `friction` (fitted by
/// `rapr fit dynamics`).
struct FrictionCompensation {
  bool enabled = false;
  std::array<double, 9> coulomb_Nm{};           ///< F_c per joint (robot order)
  std::array<double, 9> viscous_Nms_per_rad{};  ///< F_v per joint
  double smoothing_rad_per_s = 0.01;            ///< v_s, > 0
  FrictionVelocity velocity = FrictionVelocity::kTargetInTask;
};

/// tau_f of FrictionCompensation at joint velocity `qdot` (whether or not it is enabled).
Vector9d FrictionTorque(const FrictionCompensation& f, const Vector9d& qdot_rad_per_s) noexcept;

struct ControllerConfig {
  ControlMode mode = ControlMode::kTask;
  ImpedanceGains task_gains;                    ///< eq. (23) by default (from the robot file)
  Matrix6d collaborative_D = Matrix6d::Zero();  ///< damping in collaborative mode
  VirtualWall wall;
  Matrix9d W = Matrix9d::Identity();        ///< distribution weight, SPD
  Vector9d tau0_Nm = Vector9d::Zero();      ///< prestress, projected into the null space of J^T
  std::array<double, 9> torque_limit_Nm{};  ///< per joint (robot file: joint_torque_limit_Nm)
  SaturationPolicy saturation = SaturationPolicy::kScaleUniform;
  robot::DynamicsOptions dynamics;
  FrictionCompensation friction;  ///< off by default (the paper's law)
  DegradedConfig degraded;        ///< lost drives, inconsistent encoders

  /// Defaults from the robot file: eq. (23) gains, W = I, tau0 = 0, its torque limit, its per-joint
  /// friction in `friction` (compensation off).
  static ControllerConfig FromDescription(const robot::RobotDescription& d);
};

/// One tick's result (everything a log row or `rapr model` reports).
struct ControllerOutput {
  Vector9d tau_Nm = Vector9d::Zero();              ///< commanded (saturated) joint torque
  Vector9d tau_unsaturated_Nm = Vector9d::Zero();  ///< eq. (18) (+ tau_f) before saturation
  Vector9d tau_friction_Nm = Vector9d::Zero();     ///< the friction compensation (0 when off)
  double saturation_scale = 1;                     ///< max_k |tau_k| / limit_k before saturation
  robot::Pose pose;                                ///< estimated pose (FK of the measured q)
  Vector6d twist = Vector6d::Zero();               ///< estimated twist [v; ω], W
  /// Task-space wrench command, [f_W N; n_P_W N·m] (force at P, torque about P, base frame): eq.
  /// (17) u = M ṫ* + C t* + g + D (t* − t) + K̃ ζ with the gains and target of the active mode —
  /// collaborative: K = 0, D = collaborative_D, the target the present pose at rest (u = g − D t);
  /// virtual wall outside the wall: task gains toward the nearest wall point. The joint torque is
  /// (18) of this u.
  Vector6d u = Vector6d::Zero();
  /// Configuration error ζ = [p* − p (m); μ (unitless)], μ the vector part of the unit error
  /// quaternion (η, μ) of Rᵀ R* (impedance.h); zero when no task-mode spring acts.
  Vector6d zeta = Vector6d::Zero();
  /// Scalar part η ≥ 0 of that error quaternion (1 = no orientation error; cos of half the
  /// angle).
  double eta = 1;
  ControlMode active_mode = ControlMode::kTask;  ///< wall mode: which law acted this tick
  uint32_t flags = kFlagNone;
};

class Controller {
 public:
  /// @throws std::invalid_argument when `config.W` is not SPD, a torque limit is not positive, or
  ///         the friction compensation has a negative or non-finite coefficient or v_s <= 0.
  Controller(const robot::RobotDescription& description, const ControllerConfig& config);

  /// Replaces the configuration (not on the tick path).
  /// @throws std::invalid_argument as the constructor.
  void SetConfig(const ControllerConfig& config);
  const ControllerConfig& config() const noexcept { return config_; }
  /// Mode switch from the tick thread: noexcept, no allocation.
  void SetMode(ControlMode mode) noexcept { config_.mode = mode; }

  /// Degraded mode (noexcept, no allocation): bit k of `actuated` = joint k takes torque (the
  /// distribution (18) of TorqueDistribution::DistributeMasked), bit k of `sensed` = joint k's
  /// angle and velocity are used by StepFromJoints. 0x1FF, 0x1FF (default): the full robot.
  void SetMasks(uint32_t actuated, uint32_t sensed) noexcept;
  uint32_t actuated_mask() const noexcept { return actuated_; }
  uint32_t sensed_mask() const noexcept { return sensed_; }
  /// lambda_min(J_r^T J_r) / lambda_min(J^T J) of the rows `mask` at the last step's J (1 for the
  /// full mask): what DegradedConfig::min_conditioning_ratio bounds.
  double ConditioningRatio(uint32_t mask) const noexcept;
  /// Forgets the last pose (the start of the 8-encoder FK) and restores the full masks.
  void ResetDegraded() noexcept;

  /// The HIL tick: measured joint angles and velocities -> pose by FK, twist by least squares,
  /// then StepFromPose. With a sensor dropped (SetMasks), the FK is a Gauss-Newton fit of the pose
  /// to the sensed joints, min_x sum_k sensed (q_k - IK_k(x))^2, from the last pose (3 iterations
  /// at most, warm-started: the pose moves little in a tick), and the twist the least-squares fit
  /// of the sensed rows; the dropped joints' angles are taken from the IK of that pose.
  void StepFromJoints(const Vector9d& q_rad, const Vector9d& qdot_rad_per_s, const Target& target,
                      ControllerOutput* out) noexcept;

  /// The law at a known pose/twist and the joint angles that realise the pose.
  void StepFromPose(const robot::Pose& pose, const Vector6d& twist, const Vector9d& q_rad,
                    const Target& target, ControllerOutput* out) noexcept;

  /// The intermediate results of the last step. The law uses C only as the product C t* (eq.
  /// 17), which the step evaluates without forming C or J_dot (RobotDynamics::CoriolisTimes):
  /// StepFromPose (`rapr model`, tests) forms them besides, for inspection; after StepFromJoints
  /// (the HIL tick) dynamics_terms().C and Jdot() are NaN (M, g, g_links are the step's).
  const KinematicState& kinematic_state() const noexcept { return state_; }
  const robot::DynamicsTerms& dynamics_terms() const noexcept { return dyn_; }
  const Matrix96d& Jdot() const noexcept { return Jdot_; }
  const ImpedanceOutput& impedance() const noexcept { return imp_; }
  const robot::RobotKinematics& kinematics() const noexcept { return kin_; }
  const robot::RobotDynamics& dynamics() const noexcept { return dynm_; }

 private:
  void Fault(uint32_t cause, ControllerOutput* out) noexcept;
  // The law once state_ holds the kinematics of `pose`.
  // `form_matrices`: also form J_dot and C (Jdot_, dyn_.C), which the law does not need.
  void StepEvaluated(const robot::Pose& pose, const Vector6d& twist, const Target& target,
                     bool form_matrices, ControllerOutput* out) noexcept;

  // The 8-encoder FK (sensed_ != 0x1FF): fills state_ and *twist; false on failure.
  bool FitFromSensed(const Vector9d& q, const Vector9d& qdot, Vector6d* twist) noexcept;

  robot::RobotKinematics kin_;
  robot::RobotDynamics dynm_;
  uint32_t actuated_ = 0x1FF, sensed_ = 0x1FF;
  robot::Pose last_pose_;
  bool have_last_pose_ = false;
  ControllerConfig config_;
  TorqueDistribution dist_;
  KinematicState state_;
  robot::DynamicsTerms dyn_;
  Matrix96d Jdot_ = Matrix96d::Zero();
  bool matrices_formed_ = true;  // Jdot_ and dyn_.C hold the last step's (or their initial zero)
  robot::Cholesky6 JtJ_chol_;  // of state_.JtJ: the twist estimate and, W = I, (18)
  ImpedanceGains collaborative_gains_;  // K = 0, D = config_.collaborative_D
  ImpedanceOutput imp_;
};

}  // namespace rapr::control
