#include "drives/canopen_drive_system.h"

#include <stdexcept>

namespace rapr::drives {

using namespace rapr::canopen;

CanopenDriveSystem::CanopenDriveSystem(const CanopenDriveSystemConfig& config)
    : cfg_(config), bus_(kNumJoints + 1, 512), master_(config.master) {
  if (static_cast<int>(cfg_.master.nodes.size()) != kNumJoints)
    throw std::invalid_argument("CanopenDriveSystem: the master must list 9 nodes (q11..q33)");
  if (!(cfg_.belt_ratio > 0)) throw std::invalid_argument("CanopenDriveSystem: belt_ratio <= 0");
  for (int k = 0; k < kNumJoints; ++k)
    drives_[k] = std::make_unique<Sgd7sNode>(cfg_.master.nodes[k].node_id, cfg_.drive);
  Reset();
}

void CanopenDriveSystem::DeliverToDrives() noexcept {
  Frame f;
  for (int k = 0; k < kNumJoints; ++k) {
    MemoryBus::Port& p = bus_.port(k + 1);
    while (p.Receive(&f)) drives_[k]->OnFrame(f, p);
  }
}

void CanopenDriveSystem::DeliverToMaster() noexcept {
  Frame f;
  MemoryBus::Port& p = bus_.port(0);
  while (p.Receive(&f)) master_.OnFrame(f, p);
}

void CanopenDriveSystem::WriteCommand(const JointCommand& command) noexcept {
  std::array<double, kNumJoints> motor{};
  for (int k = 0; k < kNumJoints; ++k) motor[k] = command.torque_Nm[k] / cfg_.belt_ratio;
  DeliverToMaster();
  master_.SetCommand(motor.data(), command.enable);
  master_.BeginCycle(cfg_.period_us, bus_.port(0));
}

void CanopenDriveSystem::ProcessCycle(uint32_t elapsed_us, PlantJointTorque* applied) noexcept {
  DeliverToDrives();
  for (int k = 0; k < kNumJoints; ++k) {
    drives_[k]->Process(elapsed_us, bus_.port(k + 1));
    if (applied) applied->torque_Nm[k] = drives_[k]->applied_torque_Nm() * cfg_.belt_ratio;
  }
}

void CanopenDriveSystem::SampleFeedback(const PlantJointState& state) noexcept {
  last_state_ = state;
  DeliverToDrives();  // frames sent during ProcessCycle by other nodes (EMCY, heartbeats)
  for (int k = 0; k < kNumJoints; ++k) {
    double q = (state.position_rad[k] - cfg_.joint_offset_rad[k]) * cfg_.belt_ratio;
    drives_[k]->SamplePlant(q, state.velocity_rad_per_s[k] * cfg_.belt_ratio);
    drives_[k]->SendSyncTpdos(bus_.port(k + 1));
  }
}

bool CanopenDriveSystem::ReadFeedback(JointFeedback* fb) noexcept {
  DeliverToMaster();
  master_.EndCycle();
  bool any = false;
  fb->all_fresh = true;
  fb->fault_mask = 0;
  for (int k = 0; k < kNumJoints; ++k) {
    const MasterNodeFeedback& n = master_.feedback(k);
    fb->motor_position_counts[k] = n.position_counts;
    fb->torque_actual_Nm[k] =
        n.torque_actual_per_mille * 1e-3 * master_.rated_torque_Nm(k) * cfg_.belt_ratio;
    fb->statusword[k] = n.statusword;
    if (n.fault || !n.fresh) fb->fault_mask |= 1u << k;
    fb->all_fresh &= n.fresh;
    any |= n.fresh;
  }
  fb->cycle = master_.cycle();
  return any;
}

void CanopenDriveSystem::Reset() noexcept {
  bus_.Clear();
  for (auto& d : drives_) d->PowerOn();
  // Boot-up frames of the drives go out at their first Process; the master starts with a reset
  // communication to all, so it sees them whatever the order.
  master_.Start(bus_.port(0));
  JointCommand zero;
  PlantJointTorque sink;
  JointFeedback fb;
  booted_ = false;
  for (int i = 0; i < cfg_.boot_max_cycles; ++i) {
    WriteCommand(zero);
    ProcessCycle(cfg_.period_us, &sink);
    // Stop right after a SYNC: the TPDOs are due, so the first SampleFeedback after Reset (whatever
    // order the tick calls us in) delivers the plant's real state to the first ReadFeedback.
    if (master_.state() == MasterState::kOperational) {
      booted_ = true;
      break;
    }
    if (master_.state() == MasterState::kFailed) break;
    SampleFeedback(last_state_);
    ReadFeedback(&fb);
  }
}

}  // namespace rapr::drives
