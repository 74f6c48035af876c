// A test bench for one drive: the tester's side of a NodeLink (drives/tools/node_link.h) -- by
// default an emulated node in this process on an in-memory bus, or a node in another process over a
// real bus (MarkerNodeLink) -- with simulated time, blocking SDO helpers and a record of every frame
// the node sent. Used by `rapr conform` and the tests. Not for the tick path (it allocates).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "drives/canopen/memory_bus.h"
#include "drives/canopen/sdo_client.h"
#include "drives/sgd7s/sgd7s_node.h"
#include "drives/tools/node_link.h"

namespace rapr::drives {

class NodeHarness {
 public:
  /// An emulated node in this process (LocalNodeLink).
  explicit NodeHarness(uint8_t node_id = 1, const Sgd7sConfig& config = {});
  /// The node behind `link` (not owned; must outlive the harness), e.g. in another process.
  NodeHarness(NodeLink& link, uint8_t node_id);

  /// The node itself: only with the in-process constructor.
  Sgd7sNode& node() noexcept { return *link_->local_node(); }
  /// The in-memory bus: only with the in-process constructor.
  canopen::MemoryBus& bus() noexcept { return owned_->bus(); }
  canopen::FrameSink& tester() noexcept { return link_->tester(); }
  NodeLink& link() noexcept { return *link_; }

  /// Plant state the node's encoder samples each step (motor side).
  double motor_angle_rad = 0;
  double motor_velocity_rad_per_s = 0;

  /// One cycle: frames to the node, Process(us), encoder sample, TPDOs; the node's frames are
  /// appended to rx() and fed to the SDO client.
  void Step(uint32_t us = 500);
  /// n cycles; while no SDO transfer runs they go to the link as one batch (same result).
  void Steps(int n, uint32_t us = 500);
  /// Sends from the tester.
  void Send(const canopen::Frame& f) { tester().Send(f); }
  void SendSync() { Send(canopen::MakeFrame(0x080, nullptr, 0)); }
  void Nmt(uint8_t cmd, uint8_t node_id);
  /// Power-on (NodeLink::PowerCycle) and one step: the boot-up frame (pre-operational).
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
  void Take(uint32_t us, int count);

  std::unique_ptr<LocalNodeLink> owned_;
  NodeLink* link_;
  uint8_t node_id_;
  canopen::SdoClient sdo_;
  std::vector<canopen::Frame> rx_, step_rx_;
};

}  // namespace rapr::drives
