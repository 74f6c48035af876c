#include "drives/canopen/sync.h"

namespace rapr::canopen {

SyncEvent SyncConsumer::OnFrame(const Frame& f) noexcept {
  uint8_t want = counter_overflow >= 2 ? 1 : 0;
  if (f.len != want) return SyncEvent::kBadLength;
  counter_ = want ? f.data[0] : 0;
  since_us_ = 0;
  seen_ = true;
  timed_out_ = false;
  return SyncEvent::kSync;
}

void SyncProducer::Send(FrameSink& tx) noexcept {
  if (counter_overflow >= 2) {
    counter_ = counter_ >= counter_overflow ? 1 : static_cast<uint8_t>(counter_ + 1);
    tx.Send(MakeFrame(cob_id, &counter_, 1));
  } else {
    tx.Send(MakeFrame(cob_id, nullptr, 0));
  }
}

}  // namespace rapr::canopen
