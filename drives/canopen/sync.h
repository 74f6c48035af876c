// SYNC consumer and producer (CiA 301 §7.2.5): COB-ID 0x1005, communication cycle period 0x1006
// (µs), synchronous counter overflow 0x1019.
#pragma once

#include <cstdint>

#include "drives/canopen/cob_id.h"

namespace rapr::canopen {

/// What the consumer saw in one call.
enum class SyncEvent : uint8_t { kNone, kSync, kBadLength, kTimeout };

class SyncConsumer {
 public:
  uint32_t cob_id = 0x80;        ///< 0x1005 (bit 30 = this node produces; ignored here)
  uint32_t period_us = 0;        ///< 0x1006, 0 = not monitored
  uint8_t counter_overflow = 0;  ///< 0x1019, 0 = SYNC without counter
  /// SYNCs that may be missed in a row before kTimeout (a device setting, not in the OD): the
  /// window is (1.5 + missing_tolerated) periods. 0: 1.5 periods.
  uint8_t missing_tolerated = 0;

  bool Matches(const Frame& f) const noexcept { return f.cob_id() == (cob_id & 0x7FF); }
  /// A SYNC frame: kSync (counter() updated) or kBadLength (EMCY 0x8240, frame ignored).
  SyncEvent OnFrame(const Frame& f) noexcept {
    const uint8_t want = counter_overflow >= 2 ? 1 : 0;
    if (f.len != want) return SyncEvent::kBadLength;
    counter_ = want ? f.data[0] : 0;
    since_us_ = 0;
    seen_ = true;
    timed_out_ = false;
    return SyncEvent::kSync;
  }
  /// Advances the timeout monitor; kTimeout once when no SYNC came for 1.5 (+ missing_tolerated)
  /// periods after the first.
  SyncEvent Process(uint32_t elapsed_us, bool monitor) noexcept {
    since_us_ += elapsed_us;
    if (!monitor || period_us == 0 || !seen_ || timed_out_) return SyncEvent::kNone;
    if (since_us_ * 2 > static_cast<uint64_t>(period_us) * (3 + 2 * uint64_t{missing_tolerated})) {
      timed_out_ = true;
      return SyncEvent::kTimeout;
    }
    return SyncEvent::kNone;
  }
  void Reset() noexcept {
    since_us_ = 0;
    seen_ = false;
    timed_out_ = false;
    counter_ = 0;
  }
  uint8_t counter() const noexcept { return counter_; }
  bool timed_out() const noexcept { return timed_out_; }

 private:
  uint64_t since_us_ = 0;
  bool seen_ = false;
  bool timed_out_ = false;
  uint8_t counter_ = 0;
};

class SyncProducer {
 public:
  uint16_t cob_id = 0x80;
  uint8_t counter_overflow = 0;  ///< 0 = no counter byte
  /// Sends one SYNC frame.
  void Send(FrameSink& tx) noexcept;
  void Reset() noexcept { counter_ = 0; }

 private:
  uint8_t counter_ = 0;
};

}  // namespace rapr::canopen
