// Heartbeat producer (0x1017, ms) and consumer (0x1016: node-ID << 16 | time ms) (CiA 301
// §7.2.8.3.2).
#pragma once

#include <array>
#include <cstdint>

#include "drives/canopen/nmt.h"

namespace rapr::canopen {

class HeartbeatProducer {
 public:
  uint16_t period_ms = 0;  ///< 0x1017, 0 = off
  void Process(uint32_t elapsed_us, uint8_t node_id, NmtState state, FrameSink& tx) noexcept;
  void Reset() noexcept { since_us_ = 0; }

 private:
  uint64_t since_us_ = 0;
};

/// Decodes a heartbeat/boot-up frame (0x701..0x77F, 1 byte); false otherwise.
bool DecodeHeartbeat(const Frame& f, uint8_t* node_id, NmtState* state) noexcept;

class HeartbeatConsumer {
 public:
  static constexpr int kMax = 4;
  std::array<uint32_t, kMax> entries{};  ///< 0x1016 sub 1..4

  /// A heartbeat frame; re-arms the monitor of that node.
  void OnHeartbeat(uint8_t node_id, NmtState state) noexcept;
  /// Advances timers; returns the node-ID whose heartbeat was just lost (once), else 0.
  uint8_t Process(uint32_t elapsed_us) noexcept;
  void Reset() noexcept;
  /// True while some monitored node is in the lost state.
  bool any_lost() const noexcept;

 private:
  std::array<uint64_t, kMax> since_us_{};
  std::array<bool, kMax> active_{};
  std::array<bool, kMax> lost_{};
};

}  // namespace rapr::canopen
