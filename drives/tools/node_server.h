// The node's side of the lockstep link (`rapr node`): one emulated SGD7S on a bus, served frame by
// frame. Every CANopen frame is handed to the node as it arrives; a step marker for this node
// (drives/tools/step_marker.h) runs its cycles with the plant state the marker carries, and is
// acknowledged after the node's frames. Without markers, RunCycle() advances it by wall clock.
#pragma once

#include <cstdint>
#include <memory>

#include "drives/tools/marker_link.h"
#include "drives/tools/node_load.h"

namespace rapr::drives {

class NodeServer {
 public:
  NodeServer(uint8_t node_id, const Sgd7sConfig& config, FrameIo io);

  /// Handles every frame receivable now (no waiting). Returns false once a marker with kStepExit
  /// was acknowledged or the bus failed (error()).
  bool Poll();
  /// One cycle of `us` driven by the caller's clock (no marker): Process, SamplePlant, TPDOs,
  /// flush.
  bool RunCycle(uint32_t us);
  /// Blocks up to `timeout_ns` for frames, then Poll().
  bool WaitAndPoll(int64_t timeout_ns);

  Sgd7sNode& node() noexcept { return *node_; }
  uint64_t markers() const noexcept { return markers_; }
  uint64_t steps() const noexcept { return steps_; }
  uint64_t frames_received() const noexcept { return frames_rx_; }
  uint64_t power_cycles() const noexcept { return power_cycles_; }
  const char* error() const noexcept { return error_; }
  PlantSample plant;  ///< what the encoder samples (set by markers)
  /// RunCycle (wall clock) only: a load the drive's torque moves (plant then follows it).
  NodeLoad load;

 private:
  bool HandleMarker(const StepMarker& m);
  void Cycle(uint32_t us);

  uint8_t node_id_;
  Sgd7sConfig config_;
  FrameIo io_;
  std::unique_ptr<Sgd7sNode> node_;
  uint64_t markers_ = 0, steps_ = 0, frames_rx_ = 0, power_cycles_ = 0;
  const char* error_ = "";
  bool exit_ = false;
};

}  // namespace rapr::drives
