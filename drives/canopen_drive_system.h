// DriveSystem over CANopen, in one process: the master side (master_side.h) + the nine emulated
// SGD7S drives (drive_bank.h) on an in-memory CAN FD bus, for the HIL tick (drives/joint_io.h). The
// split processes run the same two halves over real buses. Joint side at the interface; the drives
// work on the motor side of the belt: joint torque = belt_ratio · motor torque, and the encoders
// read drives/encoder.h's JointEncoder. The rotor inertia is in MuJoCo's armature: the drives only
// turn the plant's joint state into encoder counts and output torque (no motor dynamics here).
#pragma once

#include <array>
#include <memory>

#include "drives/canopen/memory_bus.h"
#include "drives/drive_bank.h"
#include "drives/joint_io.h"
#include "drives/master_side.h"

namespace rapr::drives {

/// Every figure from the robot file (plugin/tick/drive_config.h's CanopenConfigFor builds it); no
/// robot defaults here.
struct CanopenDriveSystemConfig {
  double belt_ratio = 0;  ///< the drives' belts: the plant's robot file actuation.belt_ratio; > 0
  /// The belt ratio the master side converts with: the controller's robot file's (0: belt_ratio).
  /// It differs from belt_ratio only when the controller's model of the robot does.
  double master_belt_ratio = 0;
  Sgd7sConfig drive;  ///< motor (rated/peak torque from the robot file) and identity
  MasterConfig master = DefaultRobotMasterConfig();  ///< nodes 1..9 = joints in robot order
  uint32_t period_us = 500;                          ///< bus cycle (SYNC period)
  /// Joint angle at which joint k's encoder reads 0 (robot file encoder_zero_offset_rad): the
  /// drives' encoders use it; the controller side adds it back (plugin/tick's ControllerSide).
  std::array<double, kNumJoints> encoder_zero_offset_rad{};
  int boot_max_cycles = 8000;  ///< Reset() gives up after this many cycles (4 s at 2 kHz)
  /// Each drive's port of the memory bus accepts only the frames its node takes
  /// (Sgd7sNode::AcceptFrame: other nodes' PDOs are not queued). The same frames reach the drives'
  /// protocol objects either way (tests/drives/test_system.cc); only the cost differs.
  bool acceptance_filters = true;

  /// The drive half's configuration (node-IDs from `master`).
  DriveBankConfig drive_bank() const;
};

class CanopenDriveSystem final : public DriveSystem {
 public:
  /// Builds the drives, master and bus and boots them (Reset()).
  /// @throws std::invalid_argument when the master configuration does not list kNumJoints nodes or
  ///         belt_ratio <= 0.
  explicit CanopenDriveSystem(const CanopenDriveSystemConfig& config);

  void WriteCommand(const JointCommand& command) noexcept override;
  void ProcessCycle(uint32_t elapsed_us, PlantJointTorque* applied) noexcept override;
  void SampleFeedback(const PlantJointState& state) noexcept override;
  bool ReadFeedback(JointFeedback* feedback) noexcept override;
  /// Power-on of every drive, master boot over the bus (simulated time, at most boot_max_cycles).
  void Reset() noexcept override;

  /// Fault injection on the wire (hil/sim/faults.h): called for every frame a receiver takes off
  /// the bus (receiver port 0 = the master, k + 1 = joint k's drive) before it is handed over;
  /// false loses the frame, *f may be altered. nullptr (default): no tap. Set after the boot.
  using WireTap = bool (*)(void* ctx, int receiver_port, canopen::Frame* f);
  void SetWireTap(WireTap tap, void* ctx) noexcept {
    tap_ = tap;
    tap_ctx_ = ctx;
  }

  /// True when the last Reset() reached Operation enabled on all nodes.
  bool booted() const noexcept { return booted_; }
  Master& master() noexcept { return master_.master(); }
  MasterSide& master_side() noexcept { return master_; }
  DriveBank& drive_bank() noexcept { return drives_; }
  Sgd7sNode& drive(int joint) noexcept { return drives_.drive(joint); }
  canopen::MemoryBus& bus() noexcept { return bus_; }
  const CanopenDriveSystemConfig& config() const noexcept { return cfg_; }

 private:
  void DeliverToDrives() noexcept;
  void DeliverToMaster() noexcept;

  CanopenDriveSystemConfig cfg_;
  canopen::MemoryBus bus_;
  MasterSide master_;
  DriveBank drives_;
  std::array<canopen::FrameSink*, kNumJoints> drive_ports_{};
  PlantJointState last_state_{};
  bool booted_ = false;
  WireTap tap_ = nullptr;
  void* tap_ctx_ = nullptr;
};

}  // namespace rapr::drives
