#include "plugin/tick/controller_side.h"

#include <cmath>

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
  controller_->StepFromJoints(qv, qdv, target_, &out_);
  if (implausible) out_.flags |= kFlagEncoderImplausible;
  if (implausible || (out_.flags & control::kFlagNotFinite)) stopped_ = true;
  if (stopped_) {
    out_.flags |= kFlagSideStopped;
    out_.tau_Nm.setZero();
  }
  for (int k = 0; k < 9; ++k) cmd->torque_Nm[k] = out_.tau_Nm[k];
  cmd->enable = !stopped_;
}

}  // namespace rapr::tick
