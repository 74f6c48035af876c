// The ideal drive: the joint-side torque the controller asked for, clamped at the joint peak
// torque, applied after a fixed number of cycles of latency (default 1, as the real robot's SYNC
// cycle), with encoders sampled exactly (quantised by the controller side's EncoderModel). The
// emulated CANopen drives (drives/) replace it behind the same DriveSystem interface.
#pragma once

#include <array>

#include "drives/joint_io.h"
#include "plugin/mujoco/encoder.h"

namespace rapr::plugin {

class IdealDriveSystem final : public drives::DriveSystem {
 public:
  struct Config {
    double peak_torque_Nm = 31.76;  ///< joint side
    EncoderModel encoder;
    int latency_cycles = 1;  ///< 0 or 1
  };
  explicit IdealDriveSystem(const Config& config) : config_(config) {}

  void WriteCommand(const drives::JointCommand& command) noexcept override {
    pending_ = command;
    has_pending_ = true;
  }
  void ProcessCycle(uint32_t /*elapsed_us*/, drives::PlantJointTorque* applied) noexcept override {
    if (config_.latency_cycles == 0 && has_pending_) Latch();
    for (int k = 0; k < drives::kNumJoints; ++k) {
      double t = active_.enable ? active_.torque_Nm[k] : 0.0;
      applied->torque_Nm[k] =
          std::max(-config_.peak_torque_Nm, std::min(config_.peak_torque_Nm, t));
    }
    last_applied_ = *applied;
    if (config_.latency_cycles != 0 && has_pending_) Latch();
  }
  void SampleFeedback(const drives::PlantJointState& state) noexcept override {
    ++cycle_;
    for (int k = 0; k < drives::kNumJoints; ++k) {
      feedback_.motor_position_counts[k] = config_.encoder.Sample(state.position_rad[k]);
      feedback_.torque_actual_Nm[k] = last_applied_.torque_Nm[k];
      feedback_.statusword[k] = 0x0237;  // CiA 402 operation enabled, remote, voltage enabled
    }
    feedback_.fault_mask = 0;
    feedback_.all_fresh = true;
    feedback_.cycle = cycle_;
    fresh_ = true;
  }
  bool ReadFeedback(drives::JointFeedback* feedback) noexcept override {
    *feedback = feedback_;
    bool was_fresh = fresh_;
    fresh_ = false;
    return was_fresh;
  }
  void Reset() noexcept override {
    pending_ = active_ = drives::JointCommand{};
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
  drives::JointCommand pending_{}, active_{};
  bool has_pending_ = false, fresh_ = false;
  drives::PlantJointTorque last_applied_{};
  drives::JointFeedback feedback_{};
  uint64_t cycle_ = 0;
};

}  // namespace rapr::plugin
