#include "drives/tools/node_server.h"

namespace rapr::drives {

using namespace rapr::canopen;

NodeServer::NodeServer(uint8_t node_id, const Sgd7sConfig& config, FrameIo io)
    : node_id_(node_id),
      config_(config),
      io_(std::move(io)),
      node_(std::make_unique<Sgd7sNode>(node_id, config)) {}

void NodeServer::Cycle(uint32_t us) {
  node_->Process(us, *io_.out);
  node_->SamplePlant(plant.motor_angle_rad, plant.motor_velocity_rad_per_s);
  node_->SendSyncTpdos(*io_.out);
  ++steps_;
}

bool NodeServer::HandleMarker(const StepMarker& m) {
  ++markers_;
  if (m.flags & kStepPowerCycle) {  // the bench's power switch: a new node, as a fresh harness
    node_ = std::make_unique<Sgd7sNode>(node_id_, config_);
    node_->PowerOn();
    ++power_cycles_;
  }
  plant.motor_angle_rad = m.motor_angle_rad;
  plant.motor_velocity_rad_per_s = m.motor_velocity_rad_per_s;
  for (uint32_t i = 0; i < m.count; ++i) {
    Cycle(m.step_us);
    // Long batches: hand the frames over as they come so no queue fills up.
    if ((i & 63) == 63 && !io_.flush()) {
      error_ = "sending the node's frames failed";
      return false;
    }
  }
  io_.out->Send(EncodeStepAck(m));
  if (!io_.flush()) {
    error_ = "sending the step acknowledgement failed";
    return false;
  }
  if (m.flags & kStepExit) exit_ = true;
  return true;
}

bool NodeServer::Poll() {
  if (exit_ || *error_) return false;
  Frame f;
  bool sent = false;
  while (io_.receive(&f)) {
    ++frames_rx_;
    StepMarker m;
    if (!(f.can_id & 0xE0000000u) && f.cob_id() == kStepMarkerCob) {
      if (DecodeStepMarker(f, &m) && m.node_id == node_id_ && !HandleMarker(m)) return false;
      if (exit_) return false;
      sent = false;
      continue;
    }
    if (f.cob_id() == kStepAckCob && !(f.can_id & 0xE0000000u)) continue;
    node_->OnFrame(f, *io_.out);
    sent = true;
  }
  if (sent && !io_.flush()) {  // answers to frames without a marker (e.g. a master's SDO requests)
    error_ = "sending the node's frames failed";
    return false;
  }
  return true;
}

bool NodeServer::WaitAndPoll(int64_t timeout_ns) {
  io_.wait(timeout_ns);
  return Poll();
}

bool NodeServer::RunCycle(uint32_t us) {
  if (!Poll()) return false;
  if (load.enabled) {
    node_->Process(us, *io_.out);
    load.Step(node_->applied_torque_Nm(), us * 1e-6);
    plant.motor_angle_rad = load.angle_rad;
    plant.motor_velocity_rad_per_s = load.velocity_rad_per_s;
    node_->SamplePlant(plant.motor_angle_rad, plant.motor_velocity_rad_per_s);
    node_->SendSyncTpdos(*io_.out);
    ++steps_;
  } else {
    Cycle(us);
  }
  if (!io_.flush()) {
    error_ = "sending the node's frames failed";
    return false;
  }
  return true;
}

}  // namespace rapr::drives
