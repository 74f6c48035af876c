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
  if (++head_ == ring_.size()) head_ = 0;  // no integer division on the cycle path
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
    if (p.accept_ && !p.accept_(p.accept_ctx_, from, f)) {
      ++rejected_;
      continue;
    }
    if (p.count_ == p.ring_.size()) {
      ++dropped_;
      ok = false;
      continue;
    }
    size_t tail = p.head_ + p.count_;
    if (tail >= p.ring_.size()) tail -= p.ring_.size();
    p.ring_[tail] = f;
    ++p.count_;
  }
  return ok;
}

void MemoryBus::Clear() noexcept {
  for (auto& p : ports_) p.head_ = p.count_ = 0;
}

}  // namespace rapr::canopen
