#include "plugin/control/controller.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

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

void Controller::StepFromJoints(const Vector9d& q, const Vector9d& qdot, const Target& target,
                                ControllerOutput* out) noexcept {
  out->flags = kFlagNone;
  if (!q.allFinite() || !qdot.allFinite()) return Fault(kFlagNotFinite, out);
  // FK and the Jacobians in one pass (crank tips shared), then the twist by least squares through
  // the Cholesky factor of J^T J, which the distribution reuses when W = I.
  if (!kin_.EvaluateFromJoints(q, &state_)) return Fault(kFlagFkFailed, out);
  if (!state_.valid) return Fault(kFlagSolveFailed, out);
  JtJ_llt_.compute(state_.JtJ);
  if (JtJ_llt_.info() != Eigen::Success) return Fault(kFlagSolveFailed, out);
  Vector6d rhs;
  rhs.noalias() = state_.J.transpose() * qdot;
  const Vector6d twist = JtJ_llt_.solve(rhs);
  StepEvaluated(state_.pose, twist, target, out);
}

void Controller::StepFromPose(const robot::Pose& pose, const Vector6d& twist, const Vector9d& q,
                              const Target& target, ControllerOutput* out) noexcept {
  out->flags = kFlagNone;
  if (!pose.p_WP_W.allFinite() || !pose.R_WB.allFinite() || !twist.allFinite() || !q.allFinite())
    return Fault(kFlagNotFinite, out);
  kin_.Evaluate(pose, q, &state_);
  if (!state_.valid) return Fault(kFlagSolveFailed, out);
  JtJ_llt_.compute(state_.JtJ);
  if (JtJ_llt_.info() != Eigen::Success) return Fault(kFlagSolveFailed, out);
  StepEvaluated(pose, twist, target, out);
}

void Controller::StepEvaluated(const robot::Pose& pose, const Vector6d& twist, const Target& target,
                               ControllerOutput* out) noexcept {
  if (!target.pose.p_WP_W.allFinite() || !target.pose.R_WB.allFinite() ||
      !target.twist.allFinite() || !target.accel.allFinite())
    return Fault(kFlagNotFinite, out);
  out->pose = pose;
  out->twist = twist;
  kin_.JacobianDerivative(state_, twist, &Jdot_);
  dynm_.Compute(state_, twist, Jdot_, config_.dynamics, &dyn_);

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
  ComputeImpedance(pose, twist, *tp, *gp, dyn_, &imp_);
  out->u = imp_.u;
  out->zeta = imp_.zeta;
  out->eta = imp_.eta;
  if (!dist_.Distribute(state_.J, JtJ_llt_, imp_.u, config_.tau0_Nm, &out->tau_unsaturated_Nm))
    return Fault(kFlagSolveFailed, out);
  if (config_.friction.enabled) {
    // Not the paper: joint friction compensation (controller.h). In task mode the target's joint
    // velocity J t* (feedforward), else (collaborative, virtual wall) the measured J t.
    const bool target_v = config_.friction.velocity == FrictionVelocity::kTargetInTask &&
                          config_.mode == ControlMode::kTask;
    Vector9d qd;
    qd.noalias() = state_.J * (target_v ? tp->twist : twist);
    out->tau_friction_Nm = FrictionTorque(config_.friction, qd);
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
