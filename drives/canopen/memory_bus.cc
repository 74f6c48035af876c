#include "drives/canopen/memory_bus.h"

#include <algorithm>

namespace rapr::canopen {

MemoryBus::MemoryBus(int ports, size_t cap) : ports_(static_cast<size_t>(ports)), route_(2048) {
  uncached_.reserve(static_cast<size_t>(ports));
  for (int i = 0; i < ports; ++i) {
    ports_[i].bus_ = this;
    ports_[i].index_ = i;
    ports_[i].storage_.resize(cap);
    ports_[i].ring_ = ports_[i].storage_.data();
    ports_[i].cap_ = cap;
    if (i < kMaxRoutedPorts) port_ptr_[static_cast<size_t>(i)] = &ports_[static_cast<size_t>(i)];
  }
}

void MemoryBus::RebuildRouteState() noexcept {
  cached_mask_ = open_mask_ = 0;
  num_epochs_ = 0;
  uncached_.clear();  // capacity reserved at construction: no allocation
  for (auto& p : ports_) {
    const uint32_t bit = p.index_ < kMaxRoutedPorts ? 1u << p.index_ : 0u;
    if (!p.accept_) {
      if (bit)
        open_mask_ |= bit;
      else
        uncached_.push_back(p.index_);
    } else if (p.epoch_ && bit) {
      cached_mask_ |= bit;
      int e = 0;
      while (e < num_epochs_ && epochs_[static_cast<size_t>(e)] != p.epoch_) ++e;
      if (e == num_epochs_) {
        epochs_[static_cast<size_t>(e)] = p.epoch_;
        epoch_values_[static_cast<size_t>(e)] = *p.epoch_;
        ++num_epochs_;
      }
    } else {
      uncached_.push_back(p.index_);
    }
  }
  for (Route& r : route_) r.known = 0;
  routes_valid_ = true;
  fast_ = filter_ == nullptr && uncached_.empty() && ports_.size() <= kMaxRoutedPorts &&
          num_epochs_ <= 1;
  fast_epoch_ = fast_ && num_epochs_ == 1 ? epochs_[0] : &kNoEpoch;
  fast_epoch_value_ = fast_ ? *fast_epoch_ : kNoEpoch + 1;
}

void MemoryBus::ComputeRoute(Route& r, int from, const Frame& f) noexcept {
  uint32_t mask = 0;
  for (uint32_t m = cached_mask_; m; m &= m - 1) {
    Port& p = ports_[static_cast<size_t>(__builtin_ctz(m))];
    if (p.accept_(p.accept_ctx_, from, f)) mask |= 1u << p.index_;
  }
  r.to = mask | open_mask_;
  r.declined = cached_mask_ & ~mask;
  r.rejected = static_cast<uint8_t>(__builtin_popcount(r.declined));
  if (from >= 0 && from < kMaxRoutedPorts) {
    r.sender = from;
    r.to_sender = r.to & ~(1u << from);
    r.rejected_sender = r.rejected - ((r.declined >> from) & 1u);
  } else {
    r.sender = -1;
  }
  r.known = 1;
}

bool MemoryBus::BroadcastGeneral(int from, const Frame& f) noexcept {
  if (filter_ && !filter_(filter_ctx_, from, f)) {
    ++dropped_;
    return true;  // lost on the wire: the sender does not know
  }
  ++sent_;
  bytes_ += f.len;
  bool ok = true;
  // An epoch moved (a node's COB-IDs may have changed): the cached routes go.
  if (!routes_valid_ || EpochsMoved()) RebuildRouteState();
  // The frames a cached filter answers by COB-ID alone; others ask every filter.
  const bool plain = (f.can_id & 0xE0000000u) == 0 && IsValidLength(f.len, f.is_fd());
  const uint32_t self = from >= 0 && from < kMaxRoutedPorts ? 1u << from : 0u;
  uint32_t to = open_mask_;
  if (plain) {
    Route& r = route_[f.can_id & 0x7FFu];
    if (!r.known) ComputeRoute(r, from, f);
    to = r.to;
    // The sender is not a receiver: its own "no" is not a declined delivery.
    rejected_ += r.rejected - ((r.declined & self) ? 1u : 0u);
  } else if (cached_mask_) {
    uint32_t accepted = 0;
    for (uint32_t m = cached_mask_ & ~self; m; m &= m - 1) {
      Port& p = ports_[static_cast<size_t>(__builtin_ctz(m))];
      if (p.accept_(p.accept_ctx_, from, f)) accepted |= 1u << p.index_;
    }
    rejected_ += static_cast<uint64_t>(__builtin_popcount(cached_mask_ & ~accepted & ~self));
    to |= accepted;
  }
  for (int i : uncached_) {
    if (i == from) continue;
    Port& p = ports_[static_cast<size_t>(i)];
    if (p.accept_ && !p.accept_(p.accept_ctx_, from, f)) {
      ++rejected_;
      continue;
    }
    ok = Deliver(p, f) && ok;
  }
  for (uint32_t m = to & ~self; m; m &= m - 1)
    ok = Deliver(ports_[static_cast<size_t>(__builtin_ctz(m))], f) && ok;
  return ok;
}

void MemoryBus::Clear() noexcept {
  for (auto& p : ports_) p.head_ = p.count_ = 0;
}

}  // namespace rapr::canopen
