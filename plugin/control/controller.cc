#include "plugin/control/controller.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

namespace rapr::control {

const char* ToString(ControlMode m) noexcept {
  switch (m) {
    case ControlMode::kCollaborative:
      return "collaborative";
    case ControlMode::kTask:
      return "task";
    case ControlMode::kVirtualWall:
      return "virtual_wall";
  }
  return "?";
}

const char* ToString(DriveFaultPolicy p) noexcept {
  return p == DriveFaultPolicy::kDegraded ? "degraded" : "quick_stop";
}
const char* ToString(EncoderFaultPolicy p) noexcept {
  return p == EncoderFaultPolicy::kDegraded ? "degraded" : "stop";
}

namespace {
constexpr uint32_t kAllJoints = 0x1FFu;
Vector9d MaskVector(uint32_t mask) noexcept {
  Vector9d s;
  for (int k = 0; k < 9; ++k) s[k] = (mask >> k) & 1u ? 1.0 : 0.0;
  return s;
}
}  // namespace

Vector9d FrictionTorque(const FrictionCompensation& f, const Vector9d& qd) noexcept {
  Vector9d tau;
  for (int k = 0; k < 9; ++k)
    tau[k] = f.coulomb_Nm[k] * std::tanh(qd[k] / f.smoothing_rad_per_s) +
             f.viscous_Nms_per_rad[k] * qd[k];
  return tau;
}

ControllerConfig ControllerConfig::FromDescription(const robot::RobotDescription& d) {
  ControllerConfig c;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) {
      const robot::FrictionDescription f = robot::JointFriction(d, i, k);
      c.friction.coulomb_Nm[3 * i + k] = f.coulomb_Nm;
      c.friction.viscous_Nms_per_rad[3 * i + k] = f.viscous_Nms_per_rad;
    }
  c.task_gains =
      ImpedanceGains::Diagonal(d.gains.K_translational_N_per_m, d.gains.K_rotational_Nm,
                               d.gains.D_translational_Ns_per_m, d.gains.D_rotational_Nms_per_rad);
  c.torque_limit_Nm.fill(d.actuation.joint_torque_limit_Nm);
  return c;
}

Controller::Controller(const robot::RobotDescription& description, const ControllerConfig& config)
    : kin_(description), dynm_(description) {
  SetConfig(config);
}

void Controller::SetConfig(const ControllerConfig& config) {
  TorqueDistribution dist;
  if (!dist.SetWeight(config.W))
    throw std::invalid_argument("controller: W is not symmetric positive definite");
  for (int k = 0; k < 9; ++k)
    if (!(config.torque_limit_Nm[k] > 0))
      throw std::invalid_argument("controller: torque_limit_Nm[" + std::to_string(k) +
                                  "] must be > 0");
  if (!config.tau0_Nm.allFinite() || !config.task_gains.K.allFinite() ||
      !config.task_gains.D.allFinite() || !config.collaborative_D.allFinite())
    throw std::invalid_argument("controller: gains and tau0 must be finite");
  for (int k = 0; k < 9; ++k)
    if (!(config.friction.coulomb_Nm[k] >= 0) || !(config.friction.viscous_Nms_per_rad[k] >= 0) ||
        !std::isfinite(config.friction.coulomb_Nm[k]) ||
        !std::isfinite(config.friction.viscous_Nms_per_rad[k]))
      throw std::invalid_argument("controller: friction coefficients of joint " +
                                  std::to_string(k) + " must be finite and >= 0");
  if (!(config.friction.smoothing_rad_per_s > 0) ||
      !std::isfinite(config.friction.smoothing_rad_per_s))
    throw std::invalid_argument("controller: friction smoothing_rad_per_s must be > 0");
  const DegradedConfig& dg = config.degraded;
  if (!(dg.min_conditioning_ratio > 0) || !(dg.min_conditioning_ratio < 1) ||
      dg.silent_cycles < 1 || dg.monitor_window_ticks < 1 || dg.monitor_window_ticks > 100 ||
      !(dg.monitor_threshold_rad > 0) || !std::isfinite(dg.monitor_threshold_rad) ||
      !(dg.monitor_relative >= 0) || !std::isfinite(dg.monitor_relative) ||
      dg.monitor_confirm_ticks < 1)
    throw std::invalid_argument(
        "controller: degraded: min_conditioning_ratio in (0, 1), silent_cycles >= 1, "
        "monitor_window_ticks in [1, 100], monitor_threshold_rad > 0, monitor_relative >= 0, "
        "monitor_confirm_ticks >= 1");
  if (!(config.wall.radius_m > 0))
    throw std::invalid_argument("controller: virtual wall radius_m must be > 0");
  config_ = config;
  dist_ = dist;
  collaborative_gains_.K.setZero();
  collaborative_gains_.D = config_.collaborative_D;
}

void Controller::Fault(uint32_t cause, ControllerOutput* out) noexcept {
  out->tau_Nm.setZero();
  out->tau_unsaturated_Nm.setZero();
  out->tau_friction_Nm.setZero();
  out->saturation_scale = 0;
  out->flags |= kFlagFault | cause;
}

void Controller::SetMasks(uint32_t actuated, uint32_t sensed) noexcept {
  actuated_ = actuated & kAllJoints;
  sensed_ = sensed & kAllJoints;
}

void Controller::ResetDegraded() noexcept {
  actuated_ = sensed_ = kAllJoints;
  have_last_pose_ = false;
}

double Controller::ConditioningRatio(uint32_t mask) const noexcept {
  if ((mask & kAllJoints) == kAllJoints) return 1.0;
  const Vector9d s = MaskVector(mask);
  Matrix96d Js = s.asDiagonal() * state_.J;
  const Eigen::SelfAdjointEigenSolver<Matrix6d> full(state_.JtJ, Eigen::EigenvaluesOnly);
  const Eigen::SelfAdjointEigenSolver<Matrix6d> part(robot::TransposeTimes(Js, Js),
                                                     Eigen::EigenvaluesOnly);
  if (full.info() != Eigen::Success || part.info() != Eigen::Success) return 0.0;
  const double lf = full.eigenvalues()[0];
  if (!(lf > 0)) return 0.0;
  const double r = part.eigenvalues()[0] / lf;
  return std::isfinite(r) ? std::max(r, 0.0) : 0.0;
}

bool Controller::FitFromSensed(const Vector9d& q, const Vector9d& qdot, Vector6d* twist) noexcept {
  if (!have_last_pose_) return false;
  const Vector9d s = MaskVector(sensed_);
  robot::Pose x = last_pose_;
  x.R_WB = Eigen::Quaterniond(x.R_WB).normalized().toRotationMatrix();
  Vector9d q_ik;
  Matrix96d Js;
  Eigen::LLT<Matrix6d> llt;
  constexpr int kMaxIterations = 3;
  bool converged = false;
  for (int it = 0;; ++it) {
    const robot::IkStatus st = kin_.InverseKinematics(x, &q_ik);
    if (st == robot::IkStatus::kUnreachable || st == robot::IkStatus::kNotFinite) return false;
    kin_.Evaluate(x, q_ik, &state_);  // state_ at x, with the joint angles that realise x
    if (!state_.valid) return false;
    Js = s.asDiagonal() * state_.J;
    llt.compute(robot::TransposeTimes(Js, Js));
    if (llt.info() != Eigen::Success) return false;
    if (converged || it == kMaxIterations) break;
    Vector9d r;
    for (int k = 0; k < 9; ++k) r[k] = s[k] * std::remainder(q[k] - q_ik[k], 2 * M_PI);
    Vector6d rhs;
    rhs.noalias() = Js.transpose() * r;
    const Vector6d dx = llt.solve(rhs);
    if (!dx.allFinite()) return false;
    // x <- x (+) dx: dx = [dp; dphi] in the base frame, as the twist t = [v; w] of q_dot = J t.
    x.p_WP_W += dx.head<3>();
    const double th = dx.tail<3>().norm();
    if (th > 0) x.R_WB = Eigen::AngleAxisd(th, dx.tail<3>() / th).toRotationMatrix() * x.R_WB;
    converged = dx.norm() < 1e-12;
  }
  Vector6d rhs;
  rhs.noalias() = Js.transpose() * qdot.cwiseProduct(s);
  *twist = llt.solve(rhs);
  // The full J^T J: (18) with every actuator reuses it (W = I).
  return JtJ_chol_.Factor(state_.JtJ) && twist->allFinite();
}

void Controller::StepFromJoints(const Vector9d& q, const Vector9d& qdot, const Target& target,
                                ControllerOutput* out) noexcept {
  out->flags = kFlagNone;
  bool finite = true;
  for (int k = 0; k < 9; ++k)
    if ((sensed_ >> k) & 1u) finite &= std::isfinite(q[k]) && std::isfinite(qdot[k]);
  if (!finite) return Fault(kFlagNotFinite, out);
  Vector6d twist;
  if (sensed_ == kAllJoints) {
    // FK and the Jacobians in one pass (crank tips shared), then the twist by least squares
    // through the Cholesky factor of J^T J, which the distribution reuses when W = I.
    if (!kin_.EvaluateFromJoints(q, &state_)) return Fault(kFlagFkFailed, out);
    if (!state_.valid) return Fault(kFlagSolveFailed, out);
    if (!JtJ_chol_.Factor(state_.JtJ)) return Fault(kFlagSolveFailed, out);
    Vector6d rhs;
    rhs.noalias() = state_.J.transpose() * qdot;
    twist = JtJ_chol_.Solve(rhs);
  } else {
    // Degraded: too few sensed rows, or rank-deficient ones, do not determine the pose.
    if (ConditioningRatio(sensed_) < config_.degraded.min_conditioning_ratio)
      return Fault(kFlagDegraded | kFlagDegradedSingular, out);
    if (!FitFromSensed(q, qdot, &twist)) return Fault(kFlagDegraded | kFlagFkFailed, out);
  }
  last_pose_ = state_.pose;
  have_last_pose_ = true;
  if (actuated_ != kAllJoints || sensed_ != kAllJoints) {
    out->flags |= kFlagDegraded;
    if (ConditioningRatio(actuated_) < config_.degraded.min_conditioning_ratio ||
        ConditioningRatio(sensed_) < config_.degraded.min_conditioning_ratio)
      return Fault(kFlagDegradedSingular, out);
  }
  StepEvaluated(state_.pose, twist, target, /*form_matrices=*/false, out);
}

void Controller::StepFromPose(const robot::Pose& pose, const Vector6d& twist, const Vector9d& q,
                              const Target& target, ControllerOutput* out) noexcept {
  out->flags = kFlagNone;
  if (!pose.p_WP_W.allFinite() || !pose.R_WB.allFinite() || !twist.allFinite() || !q.allFinite())
    return Fault(kFlagNotFinite, out);
  kin_.Evaluate(pose, q, &state_);
  if (!state_.valid) return Fault(kFlagSolveFailed, out);
  if (!JtJ_chol_.Factor(state_.JtJ)) return Fault(kFlagSolveFailed, out);
  StepEvaluated(pose, twist, target, /*form_matrices=*/true, out);
}

void Controller::StepEvaluated(const robot::Pose& pose, const Vector6d& twist, const Target& target,
                               bool form_matrices, ControllerOutput* out) noexcept {
  if (!target.pose.p_WP_W.allFinite() || !target.pose.R_WB.allFinite() ||
      !target.twist.allFinite() || !target.accel.allFinite())
    return Fault(kFlagNotFinite, out);
  out->pose = pose;
  out->twist = twist;

  // Mode: which gains and which target act this tick (copied only when the mode changes them).
  const Target* tp = &target;
  const ImpedanceGains* gp = &config_.task_gains;
  Target t;
  ControlMode active = config_.mode;
  if (config_.mode == ControlMode::kVirtualWall) {
    Eigen::Vector2d r = pose.p_WP_W.head<2>() - config_.wall.centre_xy_m;
    double rho = r.norm();
    if (rho > config_.wall.radius_m) {
      out->flags |= kFlagOutsideWall;
      active = ControlMode::kTask;
      t = target;
      t.pose.R_WB = pose.R_WB;
      t.pose.p_WP_W = pose.p_WP_W;
      t.pose.p_WP_W.head<2>() = config_.wall.centre_xy_m + r * (config_.wall.radius_m / rho);
    } else {
      active = ControlMode::kCollaborative;
    }
    t.twist.setZero();
    t.accel.setZero();
    tp = &t;
  }
  if (active == ControlMode::kCollaborative) {
    t = target;
    t.pose = pose;
    t.twist.setZero();
    t.accel.setZero();
    tp = &t;
    gp = &collaborative_gains_;
  }
  out->active_mode = active;
  // M, g, and C t*: the paper's C x_dot* evaluated without forming C (RobotDynamics::
  // CoriolisTimes, J_dot t* from RobotKinematics::JacobianDerivativeTimes: 3-vectors per leg, no
  // 9x6 J_dot, no 6x6 C). t* = 0 (collaborative, the wall) gives C t* = 0 exactly (C is finite).
  // StepFromPose forms J_dot and C as well, for inspection (Jdot(), dynamics_terms()).
  if (form_matrices) {
    kin_.JacobianDerivative(state_, twist, &Jdot_);
    dynm_.Compute(state_, twist, Jdot_, config_.dynamics, &dyn_);
    matrices_formed_ = true;
  } else {
    dynm_.ComputeInertiaGravity(state_, config_.dynamics, &dyn_);
    if (matrices_formed_) {  // not formed this step: no stale J_dot, C of another state
      Jdot_.setConstant(std::numeric_limits<double>::quiet_NaN());
      dyn_.C.setConstant(std::numeric_limits<double>::quiet_NaN());
      matrices_formed_ = false;
    }
  }
  Vector6d C_tstar = Vector6d::Zero();
  if (!tp->twist.isZero(0.0)) {
    Vector9d Jdot_tstar;
    kin_.JacobianDerivativeTimes(state_, twist, tp->twist, &Jdot_tstar);
    C_tstar = dynm_.CoriolisTimes(state_, twist, tp->twist, Jdot_tstar);
  }
  ComputeImpedance(pose, twist, *tp, *gp, dyn_, C_tstar, &imp_);
  out->u = imp_.u;
  out->zeta = imp_.zeta;
  out->eta = imp_.eta;
  if (actuated_ == kAllJoints) {
    if (!dist_.Distribute(state_.J, JtJ_chol_, imp_.u, config_.tau0_Nm, &out->tau_unsaturated_Nm))
      return Fault(kFlagSolveFailed, out);
  } else if (!dist_.DistributeMasked(state_.J, actuated_, imp_.u, config_.tau0_Nm,
                                     &out->tau_unsaturated_Nm)) {
    return Fault(kFlagSolveFailed, out);
  }
  if (config_.friction.enabled) {
    // Not the paper: joint friction compensation (controller.h). In task mode the target's joint
    // velocity J t* (feedforward), else (collaborative, virtual wall) the measured J t.
    const bool target_v = config_.friction.velocity == FrictionVelocity::kTargetInTask &&
                          config_.mode == ControlMode::kTask;
    Vector9d qd;
    qd.noalias() = state_.J * (target_v ? tp->twist : twist);
    out->tau_friction_Nm = FrictionTorque(config_.friction, qd);
    if (actuated_ != kAllJoints) out->tau_friction_Nm.array() *= MaskVector(actuated_).array();
    out->tau_unsaturated_Nm += out->tau_friction_Nm;
  } else {
    out->tau_friction_Nm.setZero();
  }

  // Saturation.
  double over = 0;
  for (int k = 0; k < 9; ++k)
    over = std::max(over, std::abs(out->tau_unsaturated_Nm[k]) / config_.torque_limit_Nm[k]);
  out->saturation_scale = over;
  out->tau_Nm = out->tau_unsaturated_Nm;
  if (over > 1.0) {
    out->flags |= kFlagSaturated;
    if (config_.saturation == SaturationPolicy::kScaleUniform) {
      out->tau_Nm /= over;
    } else {
      for (int k = 0; k < 9; ++k)
        out->tau_Nm[k] =
            std::clamp(out->tau_Nm[k], -config_.torque_limit_Nm[k], config_.torque_limit_Nm[k]);
    }
  }
}

}  // namespace rapr::control
