#include "drives/canopen_drive_system.h"

#include <stdexcept>

namespace rapr::drives {

using namespace rapr::canopen;

DriveBankConfig CanopenDriveSystemConfig::drive_bank() const {
  DriveBankConfig c;
  c.drive = drive;
  c.belt_ratio = belt_ratio;
  c.encoder_zero_offset_rad = encoder_zero_offset_rad;
  if (static_cast<int>(master.nodes.size()) != kNumJoints)
    throw std::invalid_argument("CanopenDriveSystem: the master must list 9 nodes (one per joint)");
  for (int k = 0; k < kNumJoints; ++k) c.node_ids[k] = master.nodes[k].node_id;
  return c;
}

CanopenDriveSystem::CanopenDriveSystem(const CanopenDriveSystemConfig& config)
    : cfg_(config),
      bus_(kNumJoints + 1, 512),
      master_(config.master,
              config.master_belt_ratio > 0 ? config.master_belt_ratio : config.belt_ratio),
      drives_(config.drive_bank()) {
  for (int k = 0; k < kNumJoints; ++k) {
    drive_ports_[k] = &bus_.port(k + 1);
    if (cfg_.acceptance_filters)
      bus_.port(k + 1).SetAcceptance(&Sgd7sNode::AcceptFrame, &drives_.drive(k),
                                     drives_.drive(k).acceptance_epoch());
  }
  Reset();
}

// The frames are handed over in place in the port's queue (no copy): what a receiver sends goes
// to the other ports only, so the frame stays put until Pop().
void CanopenDriveSystem::DeliverToDrives() noexcept {
  for (int k = 0; k < kNumJoints; ++k) {
    MemoryBus::Port& p = bus_.port(k + 1);
    p.Drain([&](Frame& f) {
      if (!tap_ || tap_(tap_ctx_, k + 1, &f)) drives_.Deliver(k, f, p);
    });
  }
}

void CanopenDriveSystem::DeliverToMaster() noexcept {
  MemoryBus::Port& p = bus_.port(0);
  p.Drain([&](Frame& f) {
    if (!tap_ || tap_(tap_ctx_, 0, &f)) master_.master().OnFrame(f, p);
  });
}

void CanopenDriveSystem::WriteCommand(const JointCommand& command) noexcept {
  DeliverToMaster();
  master_.WriteCommand(command, cfg_.period_us, bus_.port(0));
}

void CanopenDriveSystem::ProcessCycle(uint32_t elapsed_us, PlantJointTorque* applied) noexcept {
  DeliverToDrives();
  drives_.Process(elapsed_us, drive_ports_, applied);
}

void CanopenDriveSystem::SampleFeedback(const PlantJointState& state) noexcept {
  last_state_ = state;
  DeliverToDrives();  // frames sent during ProcessCycle by other nodes (EMCY, heartbeats)
  drives_.Sample(state, drive_ports_);
}

bool CanopenDriveSystem::ReadFeedback(JointFeedback* fb) noexcept {
  DeliverToMaster();
  return master_.ReadFeedback(fb);
}

void CanopenDriveSystem::Reset() noexcept {
  bus_.Clear();
  drives_.PowerOn();
  // Boot-up frames of the drives go out at their first Process; the master starts with a reset
  // communication to all, so it sees them whatever the order.
  master_.master().Start(bus_.port(0));
  JointCommand zero;
  PlantJointTorque sink;
  JointFeedback fb;
  booted_ = false;
  for (int i = 0; i < cfg_.boot_max_cycles; ++i) {
    WriteCommand(zero);
    ProcessCycle(cfg_.period_us, &sink);
    // Stop right after a SYNC: the TPDOs are due, so the first SampleFeedback after Reset (whatever
    // order the tick calls us in) delivers the plant's real state to the first ReadFeedback.
    if (master_.master().state() == MasterState::kOperational) {
      booted_ = true;
      break;
    }
    if (master_.master().state() == MasterState::kFailed) break;
    SampleFeedback(last_state_);
    ReadFeedback(&fb);
  }
}

}  // namespace rapr::drives
