// The ideal drive: the joint-side torque the controller asked for, clamped at the joint peak
// torque, applied after a fixed number of cycles of latency (default 1, as the real robot's SYNC
// cycle), with the encoders of drives/encoder.h (the SGD7S's quantiser, the same as the emulated
// CANopen drives'). The emulated CANopen drives (canopen_drive_system.h) replace it behind the same
// DriveSystem interface. Every figure comes from the robot file (plugin/tick/drive_config.h builds
// the configuration): no robot defaults here.
#pragma once

#include <algorithm>
#include <array>
#include <stdexcept>

#include "drives/encoder.h"
#include "drives/joint_io.h"

namespace rapr::drives {

class IdealDriveSystem final : public DriveSystem {
 public:
  struct Config {
    double peak_torque_Nm = 0;  ///< joint side (robot file actuation.joint_peak_torque_Nm), > 0
    std::array<JointEncoder, kNumJoints> encoders;  ///< belt ratio and zero offsets (robot file)
    int latency_cycles = 1;                         ///< 0 or 1
  };
  /// @throws std::invalid_argument on a non-positive peak torque or belt ratio, or a latency not
  ///         0 or 1.
  explicit IdealDriveSystem(const Config& config) : config_(config) {
    if (!(config.peak_torque_Nm > 0))
      throw std::invalid_argument("IdealDriveSystem: peak_torque_Nm must be > 0");
    for (const JointEncoder& e : config.encoders)
      if (!(e.belt_ratio > 0)) throw std::invalid_argument("IdealDriveSystem: belt_ratio <= 0");
    if (config.latency_cycles != 0 && config.latency_cycles != 1)
      throw std::invalid_argument("IdealDriveSystem: latency_cycles must be 0 or 1");
  }

  void WriteCommand(const JointCommand& command) noexcept override {
    pending_ = command;
    has_pending_ = true;
  }
  void ProcessCycle(uint32_t /*elapsed_us*/, PlantJointTorque* applied) noexcept override {
    if (config_.latency_cycles == 0 && has_pending_) Latch();
    for (int k = 0; k < kNumJoints; ++k) {
      double t = active_.enable ? active_.torque_Nm[k] : 0.0;
      applied->torque_Nm[k] =
          std::max(-config_.peak_torque_Nm, std::min(config_.peak_torque_Nm, t));
    }
    last_applied_ = *applied;
    if (config_.latency_cycles != 0 && has_pending_) Latch();
  }
  void SampleFeedback(const PlantJointState& state) noexcept override {
    ++cycle_;
    for (int k = 0; k < kNumJoints; ++k) {
      feedback_.motor_position_counts[k] = config_.encoders[k].Counts(state.position_rad[k]);
      feedback_.torque_actual_Nm[k] = last_applied_.torque_Nm[k];
      feedback_.statusword[k] = 0x0237;  // CiA 402 operation enabled, remote, voltage enabled
    }
    feedback_.fault_mask = 0;
    feedback_.all_fresh = true;
    feedback_.cycle = cycle_;
    fresh_ = true;
  }
  bool ReadFeedback(JointFeedback* feedback) noexcept override {
    *feedback = feedback_;
    bool was_fresh = fresh_;
    fresh_ = false;
    return was_fresh;
  }
  void Reset() noexcept override {
    pending_ = active_ = JointCommand{};
    active_.enable = false;
    has_pending_ = fresh_ = false;
    last_applied_ = {};
    feedback_ = {};
    cycle_ = 0;
  }

 private:
  void Latch() noexcept {
    active_ = pending_;
    has_pending_ = false;
  }
  Config config_;
  JointCommand pending_{}, active_{};
  bool has_pending_ = false, fresh_ = false;
  PlantJointTorque last_applied_{};
  JointFeedback feedback_{};
  uint64_t cycle_ = 0;
};

}  // namespace rapr::drives
