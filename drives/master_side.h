// The controller's half of a CANopen HIL cycle: the CANopen master and the conversions between the
// joint-side interface of the tick (drives/joint_io.h) and the drives' motor-side objects. Used by
// CanopenDriveSystem (in-process) and by the split `rapr controller` (on real buses): one
// implementation of the master side.
//
// Per cycle: frames of the bus go to master().OnFrame -> ReadFeedback() (EndCycle: the TPDOs of
// the cycle, joint-side feedback) -> controller -> WriteCommand() (joint torque / belt = motor
// torque; SYNC + RPDOs). noexcept, no allocation after construction.
#pragma once

#include "drives/joint_io.h"
#include "drives/master/master.h"

namespace rapr::drives {

class MasterSide {
 public:
  /// @throws std::invalid_argument when `config` does not list kNumJoints nodes or belt_ratio <= 0.
  MasterSide(const MasterConfig& config, double belt_ratio);

  /// Ends the master's cycle (the TPDOs received since the last call) and converts its feedback:
  /// torque_actual_Nm = 0x6077 (‰ of rated) · rated · belt_ratio (joint side); fault_mask bit k:
  /// node k in Fault or without fresh feedback. @return true when any node delivered feedback.
  bool ReadFeedback(JointFeedback* feedback) noexcept;
  /// Joint torque -> motor torque (÷ belt_ratio), then the master's SYNC + RPDOs on `tx`.
  void WriteCommand(const JointCommand& command, uint32_t elapsed_us,
                    canopen::FrameSink& tx) noexcept;

  Master& master() noexcept { return master_; }
  const Master& master() const noexcept { return master_; }
  double belt_ratio() const noexcept { return belt_ratio_; }

 private:
  Master master_;
  double belt_ratio_;
};

}  // namespace rapr::drives
