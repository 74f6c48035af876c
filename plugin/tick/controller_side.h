// The controller side of the tick, as on the real robot's controller PC: drive feedback in (encoder
// counts), joint torque command out. Encoder counts -> joint angles (drives/encoder.h's
// JointEncoder with the controller's robot file: belt ratio and encoder zero offsets), filtered
// differentiated velocities, the controller (FK pose, impedance law, distribution, saturation).
// No MuJoCo: the in-process plugin (plugin/mujoco/hil_plugin.h) and the split `rapr controller`
// process both run exactly this. Tick() is noexcept and allocates nothing.
#pragma once

#include <array>
#include <memory>

#include "drives/encoder.h"
#include "drives/joint_io.h"
#include "plugin/control/controller.h"
#include "plugin/tick/velocity_estimator.h"

namespace rapr::tick {

/// ControllerOutput::flags bits set by ControllerSide (beside control::ControllerFlag's).
enum ControllerSideFlag : uint32_t {
  /// The controller side stopped: zero torque and `enable = false` to the drives (a torque-free
  /// state), latched until Reset(). Causes: the controller's kFlagNotFinite (a NaN/Inf input), or
  /// kFlagEncoderImplausible.
  kFlagSideStopped = 1u << 8,
  /// A joint angle moved more in one tick than the drives' overspeed allows (twice that speed):
  /// a corrupted or jumping encoder reading, not motion.
  kFlagEncoderImplausible = 1u << 9,
};

/// The nine joints' encoders as a robot file describes them (belt ratio, zero offsets).
std::array<drives::JointEncoder, 9> JointEncoders(const robot::RobotDescription& robot);

class ControllerSide {
 public:
  /// @throws std::invalid_argument as control::Controller.
  ControllerSide(const robot::RobotDescription& robot, const control::ControllerConfig& config,
                 double period_s, double velocity_filter_hz);

  /// Forgets the velocity filter's history and the held target.
  void Reset() noexcept;

  /// One tick. `target` null: hold the pose estimated at the first tick after Reset().
  /// Guards: a non-finite input (the controller's kFlagNotFinite) or an
  /// implausible encoder step stops the controller side (kFlagSideStopped, latched): zero torque
  /// and enable = false, which the drives turn into a torque-free state.
  void Tick(const drives::JointFeedback& feedback, const control::Target* target,
            drives::JointCommand* command) noexcept;

  control::Controller& controller() noexcept { return *controller_; }
  const control::Controller& controller() const noexcept { return *controller_; }
  /// The encoders the controller assumes (its robot file's belt ratio and zero offsets).
  const std::array<drives::JointEncoder, 9>& encoders() const noexcept { return encoders_; }
  /// Results of the last tick.
  const std::array<double, 9>& q_meas_rad() const noexcept { return q_; }
  const std::array<double, 9>& qdot_est_rad_per_s() const noexcept { return velocity_.value(); }
  const control::ControllerOutput& output() const noexcept { return out_; }
  const control::Target& target() const noexcept { return target_; }
  bool stopped() const noexcept { return stopped_; }
  /// Largest plausible joint step per tick, rad (2 x the drives' overspeed over one period).
  double max_step_rad() const noexcept { return max_step_rad_; }

 private:
  robot::RobotDescription robot_;
  std::unique_ptr<control::Controller> controller_;
  std::array<drives::JointEncoder, 9> encoders_;
  VelocityEstimator<9> velocity_;
  std::array<double, 9> q_{};
  control::Target target_, hold_target_;
  bool hold_target_set_ = false;
  control::ControllerOutput out_;
  std::array<double, 9> q_prev_{};
  bool have_prev_ = false, stopped_ = false;
  double max_step_rad_ = 0;
};

}  // namespace rapr::tick
