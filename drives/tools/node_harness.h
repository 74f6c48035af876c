// A test bench for one emulated drive: the node on an in-memory bus with a tester port, simulated
// time, blocking SDO helpers and a record of every frame the node sent. Used by `rapr conform` and
// the tests. Not for the tick path (it allocates).
#pragma once

#include <cstdint>
#include <vector>

#include "drives/canopen/memory_bus.h"
#include "drives/canopen/sdo_client.h"
#include "drives/sgd7s/sgd7s_node.h"

namespace rapr::drives {

class NodeHarness {
 public:
  explicit NodeHarness(uint8_t node_id = 1, const Sgd7sConfig& config = {});

  Sgd7sNode& node() noexcept { return node_; }
  canopen::MemoryBus& bus() noexcept { return bus_; }
  canopen::FrameSink& tester() noexcept { return bus_.port(0); }

  /// Plant state the node's encoder samples each step (motor side).
  double motor_angle_rad = 0;
  double motor_velocity_rad_per_s = 0;

  /// One cycle: frames to the node, Process(us), encoder sample, TPDOs; the node's frames are
  /// appended to rx() and fed to the SDO client.
  void Step(uint32_t us = 500);
  void Steps(int n, uint32_t us = 500) {
    for (int i = 0; i < n; ++i) Step(us);
  }
  /// Sends from the tester.
  void Send(const canopen::Frame& f) { bus_.port(0).Send(f); }
  void SendSync() { Send(canopen::MakeFrame(0x080, nullptr, 0)); }
  void Nmt(uint8_t cmd, uint8_t node_id);
  /// Power-on and run until the boot-up frame (pre-operational).
  void Boot();
  /// Sends the default RPDO1 (6040, 607A, 60FF, 6071, 6072, 6060) and SYNC, then Step.
  void Cycle(uint16_t controlword, int16_t torque_per_mille, int8_t mode = 10,
             int32_t target_position = 0, int32_t target_velocity = 0, uint16_t max_torque = 3000);

  /// Blocking SDO transfers; return the abort code (0 = success).
  uint32_t Upload(uint16_t index, uint8_t sub, std::vector<uint8_t>* out = nullptr);
  uint32_t UploadU32(uint16_t index, uint8_t sub, uint32_t* v);
  uint32_t Download(uint16_t index, uint8_t sub, const void* data, size_t len,
                    bool segmented = false);
  uint32_t DownloadU32(uint16_t index, uint8_t sub, uint32_t v, size_t len);
  /// Sends a raw 8-byte SDO request; returns the abort code of the answer (0 = a non-abort answer,
  /// 0xFFFFFFFF = no answer within `max_steps`).
  uint32_t RawSdo(const uint8_t d[8], int max_steps = 10);
  /// Runs steps until no SDO answer comes; returns the abort code the server sent, if any.
  uint32_t WaitAbort(int max_steps);

  const std::vector<canopen::Frame>& rx() const noexcept { return rx_; }
  void ClearRx() { rx_.clear(); }
  /// True when an EMCY with this code was received since ClearRx().
  bool SawEmcy(uint16_t code) const;
  /// Number of frames with this COB-ID since ClearRx().
  int Count(uint16_t cob_id) const;
  /// Last frame with this COB-ID (nullptr when none).
  const canopen::Frame* Last(uint16_t cob_id) const;

 private:
  canopen::MemoryBus bus_;
  Sgd7sNode node_;
  canopen::SdoClient sdo_;
  std::vector<canopen::Frame> rx_;
};

}  // namespace rapr::drives
