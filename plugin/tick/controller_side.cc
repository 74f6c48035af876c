#include "plugin/tick/controller_side.h"

#include <algorithm>
#include <cmath>

#include "plugin/tick/encoder_parity.h"

namespace rapr::tick {

std::array<drives::JointEncoder, 9> JointEncoders(const robot::RobotDescription& robot) {
  std::array<drives::JointEncoder, 9> e;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) {
      drives::JointEncoder& j = e[static_cast<size_t>(3 * i + k)];
      j.belt_ratio = robot.actuation.belt_ratio;
      j.zero_offset_rad = robot.legs[i].joints[k].encoder_zero_offset_rad;
    }
  return e;
}

ControllerSide::ControllerSide(const robot::RobotDescription& robot,
                               const control::ControllerConfig& config, double period_s,
                               double velocity_filter_hz)
    : robot_(robot),
      controller_(std::make_unique<control::Controller>(robot, config)),
      encoders_(JointEncoders(robot)) {
  velocity_.Configure(period_s, velocity_filter_hz);
  // The SGD7S's overspeed trip (drives/sgd7s/motor_model.h: 550 rpm, motor side) on the joint
  // side, twice, over one period: no real motion moves a joint this far in one tick.
  constexpr double kOverspeedMotorRadPerS = 550.0 * 2 * M_PI / 60;
  max_step_rad_ = 2 * kOverspeedMotorRadPerS / robot.actuation.belt_ratio * period_s;
  Reset();
}

void ControllerSide::Reset() noexcept {
  velocity_.Reset();
  hold_target_set_ = false;
  out_ = control::ControllerOutput{};
  have_prev_ = stopped_ = false;
  controller_->ResetDegraded();
  silent_.fill(0);
  dropped_act_ = dropped_sen_ = 0;
  degraded_ = have_pose_ = false;
  ring_head_ = ring_count_ = confirm_ = 0;
  confirm_joint_ = inconsistent_joint_ = -1;
  parity_rad_ = parity_thr_rad_ = parity_peak_ratio_ = 0;
}

void ControllerSide::DropDrives(const drives::JointFeedback& fb) noexcept {
  constexpr uint16_t kSwFault = 0x0008;  // CiA 402 statusword bit 3
  const control::DegradedConfig& dg = controller_->config().degraded;
  for (int k = 0; k < 9; ++k) {
    const uint32_t bit = 1u << k;
    if (dropped_act_ & bit) continue;
    const bool faulted = (fb.statusword[k] & kSwFault) != 0;
    silent_[k] = ((fb.fault_mask & bit) && !faulted) ? silent_[k] + 1 : 0;
    if (faulted) {
      dropped_act_ |= bit;  // in Fault, still reporting: its encoder stays in the kinematics
    } else if (silent_[k] >= dg.silent_cycles) {
      dropped_act_ |= bit;  // silent: the master holds its last sample, useless for the FK
      dropped_sen_ |= bit;
    }
  }
}

void ControllerSide::RecordForMonitor() noexcept {
  // The monitor's history: the joint angles of each tick the controller evaluated with every
  // encoder, and the J of that evaluation. A gap (a faulted tick) restarts it.
  if ((out_.flags & control::kFlagFault) != 0 || dropped_sen_ != 0) {
    ring_count_ = 0;
    return;
  }
  ring_head_ = (ring_head_ + 1) % (kMaxWindow + 1);
  const size_t h = static_cast<size_t>(ring_head_);
  ring_q_[h] = q_;
  ring_J_[h] = controller_->kinematic_state().J;
  if (ring_count_ < kMaxWindow + 1) ++ring_count_;
}

int ControllerSide::Monitor() noexcept {
  const control::DegradedConfig& dg = controller_->config().degraded;
  const int window = dg.monitor_window_ticks;
  if (ring_count_ < window + 1) return -1;
  const size_t now = static_cast<size_t>(ring_head_);
  const size_t old = static_cast<size_t>((ring_head_ + kMaxWindow + 1 - window) % (kMaxWindow + 1));
  const robot::Vector9d dq = Eigen::Map<const robot::Vector9d>(ring_q_[now].data()) -
                             Eigen::Map<const robot::Vector9d>(ring_q_[old].data());
  // Watched up to a joint speed of max_step_rad_ / 54 per tick (1.0 rad/s on the robot files here,
  // 1/54 of twice the drives' overspeed): faster joints mean a fast move or one near a leg's
  // singular configuration, where the linearised residual below is not a fault's (it tripped on
  // collab_fig5_fitted at 2.9 rad/s and on the free fall of collab_drift_no_links at 1.5 rad/s,
  // where the plant's soft closure constraints give way). A frozen encoder in such a move is not
  // caught until the joints slow down.
  if (dq.cwiseAbs().maxCoeff() > window * max_step_rad_ / 54.0) {
    confirm_ = 0;
    return -1;
  }
  // The parity residual and its threshold (encoder_parity.h: Jm = (J_now + J_old) / 2, r = (I -
  // Jm (Jm^T Jm)^-1 Jm^T) dq; the trapezoid's error is of second order in the window, which keeps a
  // fast move near a singular configuration from looking inconsistent).
  EncoderParity p;
  if (!p.Evaluate(ring_J_[now], ring_J_[old], dq, dg.monitor_threshold_rad, dg.monitor_relative))
    return -1;
  parity_rad_ = p.residual_rad;
  parity_thr_rad_ = p.threshold_rad;
  parity_peak_ratio_ = std::max(parity_peak_ratio_, parity_rad_ / parity_thr_rad_);
  if (!(parity_rad_ > parity_thr_rad_)) {
    confirm_ = 0;
    return -1;
  }
  const int best = p.Isolate();
  if (best < 0) return -1;
  confirm_ = best == confirm_joint_ ? confirm_ + 1 : 1;
  confirm_joint_ = best;
  return confirm_ >= dg.monitor_confirm_ticks ? best : -1;
}

void ControllerSide::Tick(const drives::JointFeedback& fb, const control::Target* target,
                          drives::JointCommand* cmd) noexcept {
  for (int k = 0; k < 9; ++k) q_[k] = encoders_[k].JointAngle(fb.motor_position_counts[k]);
  const std::array<double, 9>& qdot = velocity_.Update(q_);
  const robot::Vector9d qv = Eigen::Map<const robot::Vector9d>(q_.data());
  const robot::Vector9d qdv = Eigen::Map<const robot::Vector9d>(qdot.data());
  if (target) {
    target_ = *target;
  } else {
    if (!hold_target_set_) {  // no trajectory: hold the pose the robot starts in
      robot::Pose p0;
      hold_target_ = control::Target{};
      hold_target_.pose = controller_->kinematics().ForwardKinematics(qv, &p0) ? p0 : robot_.home;
      hold_target_set_ = true;
    }
    target_ = hold_target_;
  }
  bool implausible = false;
  if (have_prev_)
    for (int k = 0; k < 9; ++k) implausible |= !(std::abs(q_[k] - q_prev_[k]) <= max_step_rad_);
  q_prev_ = q_;
  have_prev_ = true;
  // Degraded mode: lost drives, the encoder consistency monitor.
  const control::DegradedConfig& dg = controller_->config().degraded;
  const uint32_t act_before = dropped_act_, sen_before = dropped_sen_;
  if (!stopped_ && dg.on_drive_fault == control::DriveFaultPolicy::kDegraded) DropDrives(fb);
  if (!stopped_ && !implausible && dg.encoder_monitor && dropped_sen_ == 0) {
    const int m = Monitor();
    if (m >= 0) {
      inconsistent_joint_ = m;
      if (dg.on_encoder_fault == control::EncoderFaultPolicy::kDegraded)
        dropped_sen_ |= 1u << m;
      else
        stopped_ = true;
    }
  }
  const bool sensor_dropped = dropped_sen_ != sen_before;
  bool rehold = false;
  if (dropped_act_ != act_before || sensor_dropped) {
    if (!degraded_) {  // hold where the robot was (the last tick's estimate)
      hold_pose_ = have_pose_ ? last_pose_ : target_.pose;
      degraded_ = true;
      // That estimate used the encoder now dropped: hold the pose of this tick's fit instead.
      rehold = sensor_dropped;
    }
    controller_->SetMasks(0x1FFu & ~dropped_act_, 0x1FFu & ~dropped_sen_);
  }
  if (degraded_) {
    target_ = control::Target{};
    target_.pose = hold_pose_;
    controller_->SetMode(control::ControlMode::kTask);
  }
  controller_->StepFromJoints(qv, qdv, target_, &out_);
  if ((out_.flags & control::kFlagFault) == 0) {
    last_pose_ = out_.pose;
    have_pose_ = true;
    if (rehold) hold_pose_ = out_.pose;
  }
  if (implausible) out_.flags |= kFlagEncoderImplausible;
  if (implausible || (out_.flags & control::kFlagNotFinite)) stopped_ = true;
  // The remaining drives or encoders cannot hold the platform: stop (a degraded master then
  // quick-stops every drive).
  if (degraded_ && (out_.flags & (control::kFlagDegradedSingular | control::kFlagFkFailed)))
    stopped_ = true;
  if (dropped_act_) out_.flags |= kFlagDriveDropped;
  if (inconsistent_joint_ >= 0) out_.flags |= kFlagEncoderInconsistent;
  if (degraded_) out_.flags |= kFlagDegradedHold;
  RecordForMonitor();
  if (stopped_) {
    out_.flags |= kFlagSideStopped;
    out_.tau_Nm.setZero();
  }
  for (int k = 0; k < 9; ++k) cmd->torque_Nm[k] = out_.tau_Nm[k];
  cmd->enable = !stopped_;
}

}  // namespace rapr::tick
