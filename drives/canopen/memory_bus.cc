#include "drives/canopen/memory_bus.h"

namespace rapr::canopen {

MemoryBus::MemoryBus(int ports, size_t cap) : ports_(static_cast<size_t>(ports)) {
  for (int i = 0; i < ports; ++i) {
    ports_[i].bus_ = this;
    ports_[i].index_ = i;
    ports_[i].ring_.resize(cap);
  }
}

bool MemoryBus::Port::Receive(Frame* out) noexcept {
  if (count_ == 0) return false;
  *out = ring_[head_];
  head_ = (head_ + 1) % ring_.size();
  --count_;
  return true;
}

bool MemoryBus::Broadcast(int from, const Frame& f) noexcept {
  if (filter_ && !filter_(filter_ctx_, from, f)) {
    ++dropped_;
    return true;  // lost on the wire: the sender does not know
  }
  ++sent_;
  bytes_ += f.len;
  bool ok = true;
  for (auto& p : ports_) {
    if (p.index_ == from) continue;
    if (p.count_ == p.ring_.size()) {
      ++dropped_;
      ok = false;
      continue;
    }
    p.ring_[(p.head_ + p.count_) % p.ring_.size()] = f;
    ++p.count_;
  }
  return ok;
}

void MemoryBus::Clear() noexcept {
  for (auto& p : ports_) p.head_ = p.count_ = 0;
}

}  // namespace rapr::canopen
