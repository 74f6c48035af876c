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
  void Process(uint32_t elapsed_us, uint8_t node_id, NmtState state, FrameSink& tx) noexcept {
    if (period_ms == 0 || state == NmtState::kInitialising) return;
    since_us_ += elapsed_us;
    if (since_us_ >= static_cast<uint64_t>(period_ms) * 1000) Send(node_id, state, tx);
  }
  void Reset() noexcept { since_us_ = 0; }

 private:
  void Send(uint8_t node_id, NmtState state, FrameSink& tx) noexcept;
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
  uint8_t Process(uint32_t elapsed_us) noexcept {
    uint8_t lost_node = 0;
    // Only the armed entries: active_mask_ mirrors active_, and a lost entry is not active (so
    // for i in the mask active_[i] && !lost_[i] hold: not tested again).
    for (unsigned m = active_mask_; m; m &= m - 1) {
      const int i = __builtin_ctz(m);
      const uint8_t n = static_cast<uint8_t>(entries[i] >> 16);
      const uint16_t t = static_cast<uint16_t>(entries[i]);
      if (n == 0 || t == 0) continue;
      since_us_[i] += elapsed_us;
      if (since_us_[i] > static_cast<uint64_t>(t) * 1000) {
        lost_[i] = true;
        active_[i] = false;
        active_mask_ &= static_cast<uint8_t>(~(1u << i));
        if (lost_node == 0) lost_node = n;
      }
    }
    return lost_node;
  }
  void Reset() noexcept;
  /// True when an entry monitors `node_id` (what OnHeartbeat acts on).
  bool Monitors(uint8_t node_id) const noexcept {
    for (uint32_t e : entries)
      if (static_cast<uint8_t>(e >> 16) == node_id && node_id != 0 && static_cast<uint16_t>(e) != 0)
        return true;
    return false;
  }
  /// True while some monitored node is in the lost state.
  bool any_lost() const noexcept;

 private:
  std::array<uint64_t, kMax> since_us_{};
  std::array<bool, kMax> active_{};
  std::array<bool, kMax> lost_{};
  uint8_t active_mask_ = 0;  ///< bit i: active_[i]
};

}  // namespace rapr::canopen
