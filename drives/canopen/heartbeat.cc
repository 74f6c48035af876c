#include "drives/canopen/heartbeat.h"

namespace rapr::canopen {

void HeartbeatProducer::Send(uint8_t node_id, NmtState state, FrameSink& tx) noexcept {
  since_us_ = 0;
  uint8_t d = static_cast<uint8_t>(state);
  tx.Send(MakeFrame(CobId(FunctionCode::kHeartbeat, node_id), &d, 1));
}

bool DecodeHeartbeat(const Frame& f, uint8_t* node_id, NmtState* state) noexcept {
  uint16_t id = f.cob_id();
  if (id <= 0x700 || id > 0x77F || f.len != 1 || f.is_rtr()) return false;
  uint8_t s = f.data[0] & 0x7F;
  if (s != 0x00 && s != 0x04 && s != 0x05 && s != 0x7F) return false;
  *node_id = static_cast<uint8_t>(id - 0x700);
  *state = static_cast<NmtState>(s);
  return true;
}

void HeartbeatConsumer::OnHeartbeat(uint8_t node_id, NmtState state) noexcept {
  for (int i = 0; i < kMax; ++i) {
    uint8_t n = static_cast<uint8_t>(entries[i] >> 16);
    uint16_t t = static_cast<uint16_t>(entries[i]);
    if (n == 0 || t == 0 || n != node_id) continue;
    since_us_[i] = 0;
    // A boot-up (state initialising) does not arm the monitor (CiA 301).
    active_[i] = state != NmtState::kInitialising;
    if (active_[i])
      active_mask_ |= static_cast<uint8_t>(1u << i);
    else
      active_mask_ &= static_cast<uint8_t>(~(1u << i));
    lost_[i] = false;
  }
}

void HeartbeatConsumer::Reset() noexcept {
  since_us_.fill(0);
  active_.fill(false);
  active_mask_ = 0;
  lost_.fill(false);
}

bool HeartbeatConsumer::any_lost() const noexcept {
  for (bool l : lost_)
    if (l) return true;
  return false;
}

}  // namespace rapr::canopen
