// An in-memory CAN FD bus: every frame one port sends is queued at every other port, in order, as
// on a real bus. Fixed-capacity queues (allocated at construction); Send/Receive allocate nothing.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "drives/canopen/cob_id.h"

namespace rapr::canopen {

class MemoryBus {
 public:
  /// Frames may be dropped by a filter (fault injection in tests): return false to drop.
  using Filter = bool (*)(void* ctx, int from_port, const Frame& f);

  class Port final : public FrameSink {
   public:
    bool Send(const Frame& f) noexcept override { return bus_->Broadcast(index_, f); }
    /// Next queued frame; false when empty.
    bool Receive(Frame* out) noexcept {
      const Frame* f = Front();
      if (f == nullptr) return false;
      *out = *f;
      Pop();
      return true;
    }
    /// The oldest queued frame without copying it (nullptr when empty); it stays valid, and may be
    /// altered, until Pop(). Frames this port sends meanwhile do not touch its own queue.
    Frame* Front() noexcept { return count_ ? &ring_[head_] : nullptr; }
    /// Drops the oldest queued frame (Front() must have returned one).
    void Pop() noexcept {
      if (++head_ == ring_.size()) head_ = 0;  // no integer division on the cycle path
      --count_;
    }
    size_t pending() const noexcept { return count_; }
    int index() const noexcept { return index_; }
    /// Acceptance filter, as a CAN controller's: frames it rejects are not queued at this port
    /// (not counted as dropped: the node never sees them). nullptr (default) accepts every frame.
    /// A node whose reaction to a frame it rejects is "nothing to do" behaves exactly as without
    /// the filter, minus the queueing and the dispatch.
    void SetAcceptance(Filter accept, void* ctx) noexcept {
      accept_ = accept;
      accept_ctx_ = ctx;
      epoch_ = nullptr;
      bus_->routes_valid_ = false;
    }
    /// The same filter with its answers cached by COB-ID (issue 13: the filter was ~30 % of a
    /// nine-drive cycle). Contract: for a frame without flag bits (29-bit, RTR, error) and with a
    /// valid length, `accept`'s answer depends only on the frame's COB-ID, for as long as `*epoch`
    /// is unchanged; the filter's owner increments `*epoch` whenever its answer may change (the
    /// cache is then rebuilt on demand). Other frames always go through `accept`. Ports may share
    /// one epoch (e.g. every drive of a DriveBank): the bus then checks it once per frame.
    void SetAcceptance(Filter accept, void* ctx, const uint32_t* epoch) noexcept {
      accept_ = accept;
      accept_ctx_ = ctx;
      epoch_ = epoch;
      bus_->routes_valid_ = false;
    }

   private:
    friend class MemoryBus;
    MemoryBus* bus_ = nullptr;
    Filter accept_ = nullptr;
    void* accept_ctx_ = nullptr;
    // SetAcceptance with an epoch: the answers are cached in the bus's routes (valid while
    // *epoch_ keeps the value the routes were computed at).
    const uint32_t* epoch_ = nullptr;
    int index_ = 0;
    std::vector<Frame> ring_;
    size_t head_ = 0, count_ = 0;
  };

  /// `ports` endpoints, each with a receive queue of `queue_capacity` frames.
  explicit MemoryBus(int ports, size_t queue_capacity = 1024);
  MemoryBus(const MemoryBus&) = delete;
  MemoryBus& operator=(const MemoryBus&) = delete;

  Port& port(int i) noexcept { return ports_[static_cast<size_t>(i)]; }
  int num_ports() const noexcept { return static_cast<int>(ports_.size()); }
  void SetFilter(Filter f, void* ctx) noexcept {
    filter_ = f;
    filter_ctx_ = ctx;
  }
  void Clear() noexcept;

  uint64_t frames_sent() const noexcept { return sent_; }
  uint64_t frames_dropped() const noexcept { return dropped_; }  ///< queue full or filtered
  uint64_t bytes_sent() const noexcept { return bytes_; }
  /// Frame deliveries a port's acceptance filter declined (one per port and frame).
  uint64_t frames_rejected() const noexcept { return rejected_; }

 private:
  bool Broadcast(int from, const Frame& f) noexcept;
  bool Deliver(Port& p, const Frame& f) noexcept;
  // Routes of the cached filters (issue 13): for each 11-bit COB-ID the set of epoch-cached ports
  // that accept it (bit per port), computed on first use and dropped when an epoch moves.
  struct Route {
    uint32_t accepted = 0;  // cached ports that accept the COB-ID
    uint8_t known = 0;      // computed
    uint8_t rejected = 0;   // cached ports that decline it (popcount of cached & ~accepted)
  };
  void RebuildRouteState() noexcept;
  void ComputeRoute(Route& r, int from, const Frame& f) noexcept;
  bool EpochsMoved() const noexcept {
    for (int e = 0; e < num_epochs_; ++e)
      if (*epochs_[static_cast<size_t>(e)] != epoch_values_[static_cast<size_t>(e)]) return true;
    return false;
  }
  static constexpr int kMaxRoutedPorts = 32;
  std::vector<Port> ports_;
  bool routes_valid_ = false;  // route state matches the ports' filters and epochs
  uint32_t cached_mask_ = 0;   // ports with an epoch-cached filter
  uint32_t open_mask_ = 0;     // ports without a filter (accept everything)
  // The distinct epochs of the cached ports and their values when the routes were computed.
  std::array<const uint32_t*, kMaxRoutedPorts> epochs_{};
  std::array<uint32_t, kMaxRoutedPorts> epoch_values_{};
  int num_epochs_ = 0;
  std::vector<int> uncached_;  // ports with a filter and no epoch (asked for every frame)
  std::vector<Route> route_;   // per COB-ID
  Filter filter_ = nullptr;
  void* filter_ctx_ = nullptr;
  uint64_t sent_ = 0, dropped_ = 0, bytes_ = 0, rejected_ = 0;
};

}  // namespace rapr::canopen
