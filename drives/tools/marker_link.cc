#include "drives/tools/marker_link.h"

#include <chrono>

namespace rapr::drives {

using namespace rapr::canopen;
using Clock = std::chrono::steady_clock;

MarkerNodeLink::MarkerNodeLink(FrameIo io, uint8_t node_id, Options options)
    : io_(std::move(io)), node_id_(node_id), options_(options) {}

bool MarkerNodeLink::Connect() {
  if (connected_) return true;
  if (!error_.empty()) return false;
  const uint32_t first = sequence_ + 1;
  const auto deadline = Clock::now() + std::chrono::milliseconds(options_.handshake_timeout_ms);
  while (Clock::now() < deadline) {
    StepMarker m;
    m.node_id = node_id_;
    m.sequence = ++sequence_;
    io_.out->Send(EncodeStepMarker(m));
    if (!io_.flush()) {
      error_ = io_.description + ": sending the step marker failed";
      return false;
    }
    const auto retry = Clock::now() + std::chrono::milliseconds(50);
    while (Clock::now() < retry) {
      Frame f;
      bool any = false;
      while (io_.receive(&f)) {
        any = true;
        if (!(f.can_id & 0xE0000000u) && f.cob_id() == kStepAckCob && f.len == 8 &&
            f.data[0] == node_id_) {
          uint32_t s = GetU32(f.data + 4);
          if (s >= first && s <= sequence_) connected_ = true;
        }
      }
      if (connected_) return true;
      if (!any) io_.wait(10'000'000);
    }
  }
  error_ = "node " + std::to_string(node_id_) + " did not answer a step marker (COB-ID 0x7E8) on " +
           io_.description + " within " + std::to_string(options_.handshake_timeout_ms) +
           " ms: is `rapr node --bus " + io_.description + " --node " + std::to_string(node_id_) +
           "` running?";
  return false;
}

bool MarkerNodeLink::Exchange(uint8_t flags, uint32_t us, uint16_t count, const PlantSample& plant,
                              std::vector<Frame>* rx) {
  if (!error_.empty()) return false;
  if (!Connect()) return false;
  StepMarker m;
  m.node_id = node_id_;
  m.flags = flags;
  m.count = count;
  m.step_us = us;
  m.sequence = ++sequence_;
  m.motor_angle_rad = plant.motor_angle_rad;
  m.motor_velocity_rad_per_s = plant.motor_velocity_rad_per_s;
  io_.out->Send(EncodeStepMarker(m));
  if (!io_.flush()) {
    error_ = io_.description + ": sending the tester's frames failed (step " +
             std::to_string(steps_) + ")";
    return false;
  }
  // The node may need a while for a long batch (count cycles): the timeout runs from the last frame.
  auto deadline = Clock::now() + std::chrono::milliseconds(options_.reply_timeout_ms);
  for (;;) {
    Frame f;
    bool any = false;
    while (io_.receive(&f)) {
      any = true;
      if (f.can_id & 0xE0000000u) continue;  // error frames, 29-bit: not the node's CANopen frames
      if (f.cob_id() == kStepAckCob) {
        if (IsStepAck(f, node_id_, m.sequence)) {
          steps_ += count;
          return true;
        }
        continue;  // a stale handshake acknowledgement or another node's
      }
      if (f.cob_id() == kStepMarkerCob) continue;  // another tester's marker
      ++frames_rx_;
      fd_rx_ += f.is_fd();
      if (rx) rx->push_back(f);
    }
    if (any) deadline = Clock::now() + std::chrono::milliseconds(options_.reply_timeout_ms);
    if (Clock::now() >= deadline) break;
    io_.wait(20'000'000);
  }
  error_ = "node " + std::to_string(node_id_) + " on " + io_.description +
           " did not acknowledge step marker " + std::to_string(m.sequence) + " (after " +
           std::to_string(steps_) + " steps) within " + std::to_string(options_.reply_timeout_ms) +
           " ms";
  return false;
}

bool MarkerNodeLink::Step(uint32_t us, uint16_t count, const PlantSample& plant,
                          std::vector<Frame>* rx) {
  uint8_t flags = power_cycle_ ? kStepPowerCycle : 0;
  power_cycle_ = false;
  return Exchange(flags, us, count, plant, rx);
}

bool MarkerNodeLink::StopNode() { return Exchange(kStepExit, 0, 0, PlantSample{}, nullptr); }

}  // namespace rapr::drives
