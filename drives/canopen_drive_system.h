// DriveSystem over CANopen: the master + nine emulated SGD7S drives + an in-memory CAN FD bus, for
// the HIL tick (drives/joint_io.h). Joint side at the interface; the drives work on the motor side
// of the belt: joint torque = belt_ratio * motor torque, motor angle = belt_ratio * (joint angle -
// offset). The rotor inertia is in MuJoCo's armature: the drives only turn the plant's joint state
// into encoder counts and output torque (no motor dynamics integrated here).
#pragma once

#include <array>
#include <memory>

#include "drives/canopen/memory_bus.h"
#include "drives/joint_io.h"
#include "drives/master/master.h"
#include "drives/sgd7s/sgd7s_node.h"

namespace rapr::drives {

struct CanopenDriveSystemConfig {
  double belt_ratio = 2.117647058824;  ///< rapr9.yaml actuation.belt_ratio_unitless (72/34)
  Sgd7sConfig drive;                   ///< motor (SGMCS-05B defaults) and identity of every drive
  MasterConfig master = DefaultRobotMasterConfig();   ///< nodes 1..9 = joints q11..q33
  uint32_t period_us = 500;                           ///< bus cycle (SYNC period)
  std::array<double, kNumJoints> joint_offset_rad{};  ///< joint angle at encoder count 0
  int boot_max_cycles = 8000;  ///< Reset() gives up after this many cycles (4 s at 2 kHz)
};

class CanopenDriveSystem final : public DriveSystem {
 public:
  /// Builds the drives, master and bus and boots them (Reset()).
  /// @throws std::invalid_argument when the master configuration does not list kNumJoints nodes.
  explicit CanopenDriveSystem(const CanopenDriveSystemConfig& config = {});

  void WriteCommand(const JointCommand& command) noexcept override;
  void ProcessCycle(uint32_t elapsed_us, PlantJointTorque* applied) noexcept override;
  void SampleFeedback(const PlantJointState& state) noexcept override;
  bool ReadFeedback(JointFeedback* feedback) noexcept override;
  /// Power-on of every drive, master boot over the bus (simulated time, at most boot_max_cycles).
  void Reset() noexcept override;

  /// True when the last Reset() reached Operation enabled on all nodes.
  bool booted() const noexcept { return booted_; }
  Master& master() noexcept { return master_; }
  Sgd7sNode& drive(int joint) noexcept { return *drives_[static_cast<size_t>(joint)]; }
  canopen::MemoryBus& bus() noexcept { return bus_; }
  const CanopenDriveSystemConfig& config() const noexcept { return cfg_; }

 private:
  void DeliverToDrives() noexcept;
  void DeliverToMaster() noexcept;

  CanopenDriveSystemConfig cfg_;
  canopen::MemoryBus bus_;
  Master master_;
  std::array<std::unique_ptr<Sgd7sNode>, kNumJoints> drives_;
  PlantJointState last_state_{};
  bool booted_ = false;
};

}  // namespace rapr::drives
