// The drive interface of the HIL tick: what sits between the controller and the plant's motors.
//
// One tick (2 kHz, `period_us` = 500), with one cycle of latency, as on the real robot:
//   1. controller: ReadFeedback()  -> state estimate -> torque -> WriteCommand()
//   2. drives:     ProcessCycle()  -> joint-side torque to apply to the plant this step
//   3. plant:      mj_step
//   4. drives:     SampleFeedback() with the plant's new joint state (encoders are sampled here)
// The ideal drive (plugin) and the emulated CANopen drives with their master (drives/) both implement
// DriveSystem; the tick does not change between them. Every method is noexcept and allocates nothing.
//
// Units: joint side unless a name says motor. Joint order: q11 q12 q13 q21 ... q33 (rapr9.yaml).
#pragma once

#include <array>
#include <cstdint>

namespace rapr::drives {

inline constexpr int kNumJoints = 9;

/// What the controller asks of the drives for one cycle.
struct JointCommand {
  std::array<double, kNumJoints> torque_Nm{};  ///< joint-side torque demand, N·m
  bool enable = true;  ///< false: drives go to a torque-free state (CiA 402: disable operation)
};

/// What the controller gets back each cycle (what a real master reads from the TPDOs).
struct JointFeedback {
  /// Motor encoder position, counts (0x6064): 2^20 counts per motor turn, multi-turn, motor side
  /// of the belt. Joint angle_rad = counts * 2*pi / (2^20 * belt_ratio) + offset.
  std::array<int64_t, kNumJoints> motor_position_counts{};
  std::array<double, kNumJoints> torque_actual_Nm{};  ///< joint side, from 0x6077
  std::array<uint16_t, kNumJoints> statusword{};      ///< 0x6041 (ideal drive: 0x0237 op. enabled)
  uint32_t fault_mask = 0;      ///< bit k set: joint k's drive is in Fault or did not answer
  bool all_fresh = false;       ///< every node delivered feedback for this cycle
  uint64_t cycle = 0;           ///< cycle counter of the sample
};

/// The plant's true joint state, handed to the drives after each step (encoder sampling).
struct PlantJointState {
  std::array<double, kNumJoints> position_rad{};
  std::array<double, kNumJoints> velocity_rad_per_s{};
};

/// Joint-side torque the drives apply to the plant during the next step.
struct PlantJointTorque {
  std::array<double, kNumJoints> torque_Nm{};
};

/// The drives and the bus between them and the controller.
class DriveSystem {
 public:
  virtual ~DriveSystem() = default;
  /// Controller side: queue this cycle's command (master: build SYNC + RPDOs).
  virtual void WriteCommand(const JointCommand& command) noexcept = 0;
  /// Advances the drives by one cycle of `elapsed_us` and gives the torque they apply during the
  /// next plant step.
  virtual void ProcessCycle(uint32_t elapsed_us, PlantJointTorque* applied) noexcept = 0;
  /// Plant side, after the step: the drives sample their encoders and send feedback.
  virtual void SampleFeedback(const PlantJointState& state) noexcept = 0;
  /// Controller side: the latest feedback. Returns false when no feedback arrived this cycle.
  virtual bool ReadFeedback(JointFeedback* feedback) noexcept = 0;
  /// Back to the power-on state.
  virtual void Reset() noexcept = 0;
};

}  // namespace rapr::drives
