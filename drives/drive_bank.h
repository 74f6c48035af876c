// The drives' half of a CANopen HIL cycle: the nine emulated SGD7S drives and what joins them to
// the plant's joints (belt, encoder zero offset). Used by CanopenDriveSystem (in-process, on a
// MemoryBus) and by the split `rapr plant` (on real buses): one implementation of the drive side.
//
// Per cycle, in this order: Deliver() the frames of the bus (SYNC, RPDOs, SDO, NMT) -> Process()
// (402 machine, torque loop: the joint-side torque to apply during the next plant step) -> plant
// step -> Sample() (encoders read the plant's new joint state; the SYNC TPDOs go out).
// Joint side at the interface: joint torque = belt_ratio · motor torque; the encoder of joint k
// reads drives/encoder.h's JointEncoder with the joint's zero offset. Every method after
// construction is noexcept and allocates nothing.
#pragma once

#include <array>
#include <memory>

#include "drives/encoder.h"
#include "drives/joint_io.h"
#include "drives/sgd7s/sgd7s_node.h"

namespace rapr::drives {

struct DriveBankConfig {
  Sgd7sConfig drive;                           ///< motor and identity of every drive
  std::array<uint8_t, kNumJoints> node_ids{};  ///< CANopen node-ID of joint k's drive
  double belt_ratio = 0;                       ///< robot file actuation.belt_ratio; must be > 0
  /// Joint angle at which joint k's encoder reads 0 (robot file encoder_zero_offset_rad).
  std::array<double, kNumJoints> encoder_zero_offset_rad{};
};

class DriveBank {
 public:
  /// @throws std::invalid_argument on belt_ratio <= 0; std::logic_error on a bad node-ID.
  explicit DriveBank(const DriveBankConfig& config);

  /// Power-on of every drive (boot-up frames go out at their first Process).
  void PowerOn() noexcept;
  /// Hands a bus frame to joint k's drive; its answers go to `tx`.
  void Deliver(int joint, const canopen::Frame& f, canopen::FrameSink& tx) noexcept {
    if (powered_[static_cast<size_t>(joint)]) drives_[static_cast<size_t>(joint)]->OnFrame(f, tx);
  }
  /// Fault injection (hil/sim/faults.h): joint k's drive loses (false) or regains (true) its
  /// supply. Unpowered, it takes no frames, sends none and applies no torque; power back is a
  /// power-on (boot-up). PowerOn() powers every drive.
  void SetPowered(int joint, bool on) noexcept;
  bool powered(int joint) const noexcept { return powered_[static_cast<size_t>(joint)]; }
  /// Advances every drive by `elapsed_us`; tx[k] is joint k's bus. *applied: the joint-side
  /// torque the drives apply during the next plant step.
  void Process(uint32_t elapsed_us, const std::array<canopen::FrameSink*, kNumJoints>& tx,
               PlantJointTorque* applied) noexcept;
  /// The encoders sample the plant's joint state; the drives send their SYNC TPDOs.
  void Sample(const PlantJointState& state,
              const std::array<canopen::FrameSink*, kNumJoints>& tx) noexcept;
  /// Bit k: joint k's drive is in Fault or Fault reaction active (the drive's own state).
  uint32_t fault_mask() const noexcept;

  Sgd7sNode& drive(int joint) noexcept { return *drives_[static_cast<size_t>(joint)]; }
  const Sgd7sNode& drive(int joint) const noexcept { return *drives_[static_cast<size_t>(joint)]; }
  const JointEncoder& encoder(int joint) const noexcept {
    return encoders_[static_cast<size_t>(joint)];
  }
  const DriveBankConfig& config() const noexcept { return cfg_; }

 private:
  DriveBankConfig cfg_;
  std::array<std::unique_ptr<Sgd7sNode>, kNumJoints> drives_;
  std::array<JointEncoder, kNumJoints> encoders_;
  std::array<bool, kNumJoints> powered_{};
  /// The drives' one acceptance epoch (Sgd7sNode::ShareAcceptanceEpoch): a MemoryBus with their
  /// cached filters checks one counter per frame instead of nine. On the heap: DriveBank may move.
  std::unique_ptr<uint32_t> epoch_ = std::make_unique<uint32_t>(0);
};

}  // namespace rapr::drives
