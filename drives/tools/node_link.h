// How a tester reaches one node under test: a frame sink for the tester's frames, a step that
// delivers them and advances the node's time, and the frames the node sent back. The conformance
// suite and NodeHarness are written against this interface, so the same checks run against an
// emulated node in this process (LocalNodeLink) or against a node in another process over a real
// bus (MarkerNodeLink, drives/tools/marker_link.h). Not for the tick path (it allocates).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "drives/canopen/memory_bus.h"
#include "drives/sgd7s/sgd7s_node.h"

namespace rapr::drives {

/// What the node's encoder samples after each cycle (the simulated plant, motor side).
struct PlantSample {
  double motor_angle_rad = 0;
  double motor_velocity_rad_per_s = 0;
};

class NodeLink {
 public:
  virtual ~NodeLink() = default;

  /// Where the tester's frames go; they reach the node, in order, at the next Step().
  virtual canopen::FrameSink& tester() noexcept = 0;
  /// Power-cycles the node before the next Step(): a new node (power on, boot-up frame). On a bus
  /// this is the bench's power switch, carried by the step marker (test-only, not CANopen).
  virtual void PowerCycle() = 0;
  /// Delivers the frames sent since the last step, then runs `count` node cycles of `us` each
  /// (Process, SamplePlant(`plant`), SendSyncTpdos), and appends every frame the node sent, in the
  /// order sent, to `*rx`. `count` = 0 only delivers. Returns false when the node could not be
  /// reached (error() says why); the link then stays broken and later steps return false at once.
  virtual bool Step(uint32_t us, uint16_t count, const PlantSample& plant,
                    std::vector<canopen::Frame>* rx) = 0;
  /// Why the link broke, or "".
  virtual const std::string& error() const noexcept = 0;
  /// Steps run so far (sum of `count`).
  virtual uint64_t steps() const noexcept = 0;
  /// True when the node comes with the bench: the simulated plant (PlantSample reaches its
  /// encoder), the power switch and the emulator-only 0x2F00. False for a real drive.
  virtual bool has_bench() const noexcept { return true; }
  /// True when the node lives in this process (its state can be inspected directly).
  virtual Sgd7sNode* local_node() noexcept { return nullptr; }
  /// "in-process", "socketcan:vcan0", ...
  virtual std::string description() const = 0;
};

/// The node in this process on a two-port MemoryBus (port 0 tester, port 1 node).
class LocalNodeLink final : public NodeLink {
 public:
  LocalNodeLink(uint8_t node_id, const Sgd7sConfig& config);

  canopen::FrameSink& tester() noexcept override { return bus_.port(0); }
  void PowerCycle() override;
  bool Step(uint32_t us, uint16_t count, const PlantSample& plant,
            std::vector<canopen::Frame>* rx) override;
  const std::string& error() const noexcept override { return error_; }
  uint64_t steps() const noexcept override { return steps_; }
  Sgd7sNode* local_node() noexcept override { return node_.get(); }
  std::string description() const override { return "in-process"; }
  canopen::MemoryBus& bus() noexcept { return bus_; }

 private:
  uint8_t node_id_;
  Sgd7sConfig config_;
  canopen::MemoryBus bus_;
  std::unique_ptr<Sgd7sNode> node_;
  bool power_cycle_ = false;
  std::string error_;
  uint64_t steps_ = 0;
};

}  // namespace rapr::drives
