#include "drives/master_side.h"

#include <stdexcept>

namespace rapr::drives {

MasterSide::MasterSide(const MasterConfig& config, double belt_ratio)
    : master_(config), belt_ratio_(belt_ratio) {
  if (static_cast<int>(config.nodes.size()) != kNumJoints)
    throw std::invalid_argument("MasterSide: the master must list 9 nodes (one per joint)");
  if (!(belt_ratio > 0)) throw std::invalid_argument("MasterSide: belt_ratio <= 0");
}

bool MasterSide::ReadFeedback(JointFeedback* fb) noexcept {
  master_.EndCycle();
  bool any = false;
  fb->all_fresh = true;
  fb->fault_mask = 0;
  for (int k = 0; k < kNumJoints; ++k) {
    const MasterNodeFeedback& n = master_.feedback(k);
    fb->motor_position_counts[k] = n.position_counts;
    fb->torque_actual_Nm[k] =
        n.torque_actual_per_mille * 1e-3 * master_.rated_torque_Nm(k) * belt_ratio_;
    fb->statusword[k] = n.statusword;
    fb->fault_mask |= static_cast<uint32_t>(n.fault | !n.fresh) << k;  // no branch (issue 13)
    fb->all_fresh &= n.fresh;
    any |= n.fresh;
  }
  fb->cycle = master_.cycle();
  return any;
}

void MasterSide::WriteCommand(const JointCommand& command, uint32_t elapsed_us,
                              canopen::FrameSink& tx) noexcept {
  std::array<double, kNumJoints> motor;  // every element set below
  for (int k = 0; k < kNumJoints; ++k) motor[k] = command.torque_Nm[k] / belt_ratio_;
  master_.SetCommand(motor.data(), command.enable);
  master_.BeginCycle(elapsed_us, tx);
}

}  // namespace rapr::drives
