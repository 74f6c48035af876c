// The lockstep step marker between a conformance tester and an emulated node in another process
// (test-only, not CANopen; a real drive ignores these identifiers). The tester sends its frames,
// then one marker; the node handles every frame before the marker, runs `count` cycles of `step_us`
// with the plant state the marker carries, sends its frames and then an acknowledgement. Time is
// therefore carried by the markers: the run is deterministic, as fast as the bus allows, and the same
// inside a QEMU guest under TCG.
//
//   tester -> node  COB-ID 0x7E8, CAN FD, 32 bytes:
//     [0] node-ID  [1] flags (bit 0 power-cycle first, bit 1 the node process exits after the ack)
//     [2..3] count (u16)  [4..7] step_us (u32)  [8..11] sequence (u32)  [12..15] 0
//     [16..23] motor angle, rad (IEEE double)  [24..31] motor velocity, rad/s (IEEE double)
//   node -> tester  COB-ID 0x7E9, classic, 8 bytes:
//     [0] node-ID  [1] flags  [2..3] count  [4..7] sequence
//
// 0x7E8/0x7E9 lie in the range CiA 301 leaves unassigned above LSS (0x7E4/0x7E5); the split
// processes' cycle markers are 0x7F0/0x7F1 (hil/split/lockstep_bus.h).
#pragma once

#include <cstdint>
#include <cstring>

#include "drives/canopen/cob_id.h"
#include "drives/canopen/frame.h"

namespace rapr::drives {

inline constexpr uint16_t kStepMarkerCob = 0x7E8;
inline constexpr uint16_t kStepAckCob = 0x7E9;
inline constexpr uint8_t kStepPowerCycle = 0x01;
inline constexpr uint8_t kStepExit = 0x02;

struct StepMarker {
  uint8_t node_id = 0;
  uint8_t flags = 0;
  uint16_t count = 0;
  uint32_t step_us = 0;
  uint32_t sequence = 0;
  double motor_angle_rad = 0;
  double motor_velocity_rad_per_s = 0;
};

inline canopen::Frame EncodeStepMarker(const StepMarker& m) noexcept {
  uint8_t d[32] = {};
  d[0] = m.node_id;
  d[1] = m.flags;
  canopen::PutU16(d + 2, m.count);
  canopen::PutU32(d + 4, m.step_us);
  canopen::PutU32(d + 8, m.sequence);
  std::memcpy(d + 16, &m.motor_angle_rad, 8);
  std::memcpy(d + 24, &m.motor_velocity_rad_per_s, 8);
  return canopen::MakeFrame(kStepMarkerCob, d, 32, true);
}

/// False when `f` is not a well-formed marker (wrong COB-ID, not 32 bytes FD, flags set).
inline bool DecodeStepMarker(const canopen::Frame& f, StepMarker* m) noexcept {
  if ((f.can_id & 0xE0000000u) || f.cob_id() != kStepMarkerCob || f.len != 32 || !f.is_fd())
    return false;
  m->node_id = f.data[0];
  m->flags = f.data[1];
  m->count = canopen::GetU16(f.data + 2);
  m->step_us = canopen::GetU32(f.data + 4);
  m->sequence = canopen::GetU32(f.data + 8);
  std::memcpy(&m->motor_angle_rad, f.data + 16, 8);
  std::memcpy(&m->motor_velocity_rad_per_s, f.data + 24, 8);
  return true;
}

inline canopen::Frame EncodeStepAck(const StepMarker& m) noexcept {
  uint8_t d[8] = {};
  d[0] = m.node_id;
  d[1] = m.flags;
  canopen::PutU16(d + 2, m.count);
  canopen::PutU32(d + 4, m.sequence);
  return canopen::MakeFrame(kStepAckCob, d, 8);
}

/// True when `f` acknowledges marker `sequence` of node `node_id`.
inline bool IsStepAck(const canopen::Frame& f, uint8_t node_id, uint32_t sequence) noexcept {
  return !(f.can_id & 0xE0000000u) && f.cob_id() == kStepAckCob && f.len == 8 &&
         f.data[0] == node_id && canopen::GetU32(f.data + 4) == sequence;
}

}  // namespace rapr::drives
