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
  /// Degraded mode (control::DegradedConfig): a drive was lost (its statusword shows Fault, or it
  /// was silent for silent_cycles) and its actuator dropped from (18); latched until Reset().
  kFlagDriveDropped = 1u << 10,
  /// The encoder consistency monitor named a joint (inconsistent_joint()): frozen or jumped.
  kFlagEncoderInconsistent = 1u << 11,
  /// The degraded mode holds the pose at the fault (the trajectory is no longer followed).
  kFlagDegradedHold = 1u << 12,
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
  /// and enable = false, which the drives turn into a torque-free state (and a master with an
  /// isolated node into a quick stop of every drive).
  /// Degraded mode (the controller config's DegradedConfig, latched until Reset()):
  ///  - on_drive_fault = degraded: a drive whose statusword shows Fault loses its actuator (its
  ///    encoder still reports and is kept); one flagged in fault_mask for silent_cycles in a row
  ///    without Fault in its statusword (no supply, no frames) loses actuator and encoder;
  ///  - the encoder consistency monitor (9 encoders, 6 DoF; DegradedConfig) names a frozen or
  ///    jumped joint: on_encoder_fault = degraded drops its encoder (not its actuator), stop stops;
  ///  - then the pose estimated at the tick before is held in task mode (kFlagDegradedHold); when
  ///    the remaining actuators or encoders do not determine the platform (the controller's
  ///    kFlagDegradedSingular, e.g. a whole leg out) or a second encoder is named, the side stops.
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
  /// Degraded mode: bits of the joints whose actuator / encoder is out of service.
  uint32_t dropped_actuators() const noexcept { return dropped_act_; }
  uint32_t dropped_sensors() const noexcept { return dropped_sen_; }
  bool degraded() const noexcept { return degraded_; }
  /// The joint the encoder monitor named (-1: none).
  int inconsistent_joint() const noexcept { return inconsistent_joint_; }
  /// The monitor's last parity residual |r| and its threshold, rad (0 before the window fills).
  double parity_residual_rad() const noexcept { return parity_rad_; }
  double parity_threshold_rad() const noexcept { return parity_thr_rad_; }
  /// The largest |r| / threshold seen since Reset() (the monitor's margin; < 1: never tripped).
  double parity_peak_ratio() const noexcept { return parity_peak_ratio_; }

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

  // Degraded mode.
  void DropDrives(const drives::JointFeedback& fb) noexcept;
  // The encoder consistency monitor (before the step, on the history up to the last tick);
  // returns the joint to drop (-1: none). RecordForMonitor (after the step) adds this tick.
  int Monitor() noexcept;
  void RecordForMonitor() noexcept;
  static constexpr int kMaxWindow = 100;
  std::array<int, 9> silent_{};
  uint32_t dropped_act_ = 0, dropped_sen_ = 0;
  bool degraded_ = false, have_pose_ = false;
  robot::Pose last_pose_, hold_pose_;
  std::array<std::array<double, 9>, kMaxWindow + 1> ring_q_{};
  std::array<robot::Matrix96d, kMaxWindow + 1> ring_J_{};
  int ring_head_ = 0, ring_count_ = 0, confirm_ = 0, confirm_joint_ = -1;
  int inconsistent_joint_ = -1;
  double parity_rad_ = 0, parity_thr_rad_ = 0, parity_peak_ratio_ = 0;
};

}  // namespace rapr::tick
