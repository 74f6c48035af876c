#include "drives/canopen/sync.h"

namespace rapr::canopen {

void SyncProducer::Send(FrameSink& tx) noexcept {
  if (counter_overflow >= 2) {
    counter_ = counter_ >= counter_overflow ? 1 : static_cast<uint8_t>(counter_ + 1);
    tx.Send(MakeFrame(cob_id, &counter_, 1));
  } else {
    tx.Send(MakeFrame(cob_id, nullptr, 0));
  }
}

}  // namespace rapr::canopen
