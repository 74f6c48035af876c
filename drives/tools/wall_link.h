// The tester's side of a link to a node that knows nothing of the bench (a real drive on can0, or
// `rapr node --clock wall`): time is the wall clock -- each step is `us` of CLOCK_MONOTONIC on an
// absolute schedule while the node's frames are collected -- and the power switch is NMT reset node
// (0x81) followed by waiting for the boot-up frame. No simulated plant and no 0x2F00, so the suite
// reports the checks that need them as not run (has_bench() false). Timing checks (heartbeat
// counts, event timer, deadlines) then depend on the host's scheduling.
#pragma once

#include <chrono>

#include "drives/tools/marker_link.h"

namespace rapr::drives {

class WallNodeLink final : public NodeLink {
 public:
  struct Options {
    int boot_timeout_ms = 5000;  ///< wall time a node has to send its boot-up after a reset
  };
  WallNodeLink(FrameIo io, uint8_t node_id, Options options);
  WallNodeLink(FrameIo io, uint8_t node_id) : WallNodeLink(std::move(io), node_id, Options{}) {}

  canopen::FrameSink& tester() noexcept override { return *io_.out; }
  /// NMT reset node, then waits for the boot-up (kept for the next Step's frames).
  void PowerCycle() override;
  bool Step(uint32_t us, uint16_t count, const PlantSample& plant,
            std::vector<canopen::Frame>* rx) override;
  const std::string& error() const noexcept override { return error_; }
  uint64_t steps() const noexcept override { return steps_; }
  bool has_bench() const noexcept override { return false; }
  std::string description() const override { return io_.description; }
  uint64_t frames_received() const noexcept { return frames_rx_; }
  uint64_t fd_frames_received() const noexcept { return fd_rx_; }

 private:
  void Collect(std::vector<canopen::Frame>* rx);

  FrameIo io_;
  uint8_t node_id_;
  Options options_;
  std::vector<canopen::Frame> pending_;
  std::chrono::steady_clock::time_point next_{};
  std::string error_;
  uint64_t steps_ = 0, frames_rx_ = 0, fd_rx_ = 0;
};

}  // namespace rapr::drives
