// The tester's side of a lockstep link to a node in another process (`rapr node`, NodeServer): the
// tester's frames, then a step marker (drives/tools/step_marker.h), then every frame the node sent up
// to its acknowledgement. Transport-neutral: it sees the bus only through a FrameIo, so rapr::drives
// does not depend on rapr::bus (hil/cli builds the FrameIo from a bus::TransportPort).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "drives/tools/node_link.h"
#include "drives/tools/step_marker.h"

namespace rapr::drives {

/// One endpoint's view of a bus.
struct FrameIo {
  canopen::FrameSink* out = nullptr;             ///< queues a frame for the next flush
  std::function<bool()> flush;                   ///< hands queued frames to the bus; false = error
  std::function<bool(canopen::Frame*)> receive;  ///< next received frame; false = none now
  /// Blocks until a frame may be receivable or `timeout_ns` passed (may return early).
  std::function<void(int64_t timeout_ns)> wait;
  std::string description;  ///< "socketcan:vcan0", ... (for messages)
};

class MarkerNodeLink final : public NodeLink {
 public:
  struct Options {
    int reply_timeout_ms = 3000;      ///< wall time the node has to acknowledge a marker
    int handshake_timeout_ms = 10000;  ///< wall time to wait for the node at the first step
  };
  MarkerNodeLink(FrameIo io, uint8_t node_id, Options options);
  MarkerNodeLink(FrameIo io, uint8_t node_id) : MarkerNodeLink(std::move(io), node_id, Options{}) {}

  canopen::FrameSink& tester() noexcept override { return *io_.out; }
  void PowerCycle() override { power_cycle_ = true; }
  bool Step(uint32_t us, uint16_t count, const PlantSample& plant,
            std::vector<canopen::Frame>* rx) override;
  const std::string& error() const noexcept override { return error_; }
  uint64_t steps() const noexcept override { return steps_; }
  std::string description() const override { return io_.description; }

  /// Waits for the node (count-0 markers every 50 ms until one is acknowledged). Called by the first
  /// Step(); false (error() set) after handshake_timeout_ms.
  bool Connect();
  /// Asks the node process to exit (flag kStepExit) and waits for its acknowledgement.
  bool StopNode();
  uint64_t frames_received() const noexcept { return frames_rx_; }
  uint64_t fd_frames_received() const noexcept { return fd_rx_; }

 private:
  bool Exchange(uint8_t flags, uint32_t us, uint16_t count, const PlantSample& plant,
                std::vector<canopen::Frame>* rx);

  FrameIo io_;
  uint8_t node_id_;
  Options options_;
  bool connected_ = false, power_cycle_ = false;
  uint32_t sequence_ = 0;
  std::string error_;
  uint64_t steps_ = 0, frames_rx_ = 0, fd_rx_ = 0;
};

}  // namespace rapr::drives
