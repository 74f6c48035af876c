// An in-memory CAN FD bus: every frame one port sends is queued at every other port, in order, as
// on a real bus. Fixed-capacity queues (allocated at construction); Send/Receive allocate nothing.
#pragma once

#include <array>
#include <cstdint>
#include <cstring>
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
    Frame* Front() noexcept { return count_ ? ring_ + head_ : nullptr; }
    /// Drops the oldest queued frame (Front() must have returned one).
    void Pop() noexcept {
      if (++head_ == cap_) head_ = 0;  // no integer division on the cycle path
      // An emptied queue starts again at its first slot: the few frames of a cycle then reuse
      // the same cache lines instead of walking through the whole ring (issue 13).
      if (--count_ == 0) head_ = 0;
    }
    /// Hands every queued frame to `fn(Frame&)` in order, in place (fn may alter it), and drops it:
    /// Front/fn/Pop until empty, with one update of the queue per run of frames instead of one
    /// per frame (issue 13). Frames fn makes this port send go to the other ports only; frames
    /// other ports send meanwhile queue behind and are handed over in the same call.
    template <typename Fn>
    void Drain(Fn&& fn) noexcept {
      while (count_ != 0) {
        // The run up to the ring's end; head_ and count_ stay put meanwhile, so a frame queued
        // during fn lands behind it (Deliver's tail = head_ + count_).
        const size_t run = count_ < cap_ - head_ ? count_ : cap_ - head_;
        Frame* f = ring_ + head_;
        for (size_t i = 0; i < run; ++i) fn(f[i]);
        head_ += run;
        if (head_ == cap_) head_ = 0;
        count_ -= run;
      }
      head_ = 0;  // emptied: back to the first slot (Pop)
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
      bus_->InvalidateRoutes();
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
      bus_->InvalidateRoutes();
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
    std::vector<Frame> storage_;  // the queue's frames (allocated at construction)
    Frame* ring_ = nullptr;       // storage_.data()
    size_t cap_ = 0;              // storage_.size()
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
    InvalidateRoutes();  // the fast path of Broadcast is for buses without a filter
  }
  void Clear() noexcept;

  uint64_t frames_sent() const noexcept { return sent_; }
  uint64_t frames_dropped() const noexcept { return dropped_; }  ///< queue full or filtered
  uint64_t bytes_sent() const noexcept { return bytes_; }
  /// Frame deliveries a port's acceptance filter declined (one per port and frame).
  uint64_t frames_rejected() const noexcept { return rejected_; }

 private:
  /// Inline fast path (issue 13): no bus filter, every filtered port cached, routes valid, a plain
  /// frame; the rest goes through BroadcastGeneral, which does the same with every case.
  // Inline into Port::Send (issue 13: GCC kept it out of line, behind a jump).
#if defined(__GNUC__)
  __attribute__((always_inline))
#endif
  bool Broadcast(int from, const Frame& f) noexcept {
    // Not fast_: fast_epoch_value_ differs from *fast_epoch_ (InvalidateRoutes), one test for both.
    if (*fast_epoch_ != fast_epoch_value_ || (f.can_id & 0xE0000000u) != 0 ||
        !IsValidLength(f.len, f.is_fd()))
      return BroadcastGeneral(from, f);
    Route& r = route_[f.can_id & 0x7FFu];
    // A COB-ID not routed since the routes were (re)built: BroadcastGeneral computes its route
    // and does the same as below (issue 13: without a call here the fast path saves no registers).
    if (!r.known) return BroadcastGeneral(from, f);
    ++sent_;
    bytes_ += f.len;
    // The sender is not a receiver: its own "no" is not a declined delivery. (fast_: from < 32.)
    uint32_t to;
    if (r.sender == from) {  // the usual sender of the COB-ID: its figures were kept
      to = r.to_sender;
      rejected_ += r.rejected_sender;
    } else {
      to = r.to & ~(1u << from);
      rejected_ += r.rejected - ((r.declined >> from) & 1u);
    }
    bool ok = true;
    for (uint32_t m = to; m; m &= m - 1)
      ok = Deliver(*port_ptr_[static_cast<size_t>(__builtin_ctz(m))], f) && ok;
    return ok;
  }
  bool BroadcastGeneral(int from, const Frame& f) noexcept;
  bool Deliver(Port& p, const Frame& f) noexcept {
    if (p.count_ == p.cap_) {
      ++dropped_;
      return false;
    }
    size_t tail = p.head_ + p.count_;
    if (tail >= p.cap_) tail -= p.cap_;
    CopyFrame(p.ring_ + tail, f);
    ++p.count_;
    return true;
  }
  /// The header and the payload a receiver may read (issue 13: a SYNC or an RPDO of 4 bytes was
  /// copied as the whole 72-byte frame): every reader honours len, and the first 8 payload bytes
  /// always come along (the fault injector hashes data[0, 8) whatever the length,
  /// hil/bus/fault_transport.cc). Bytes beyond max(8, len) rounded up to 8 are not copied: the
  /// queue slot keeps an older frame's there.
  static void CopyFrame(Frame* dst, const Frame& f) noexcept {
    auto* d = reinterpret_cast<uint8_t*>(dst);
    const auto* s = reinterpret_cast<const uint8_t*>(&f);
    std::memcpy(d, s, 16);  // header + data[0, 8)
    if (f.len > kClassicMaxLen) {
      if (f.len <= 24)
        std::memcpy(d + 16, s + 16, 16);  // data[8, 24)
      else
        std::memcpy(d + 16, s + 16, sizeof(Frame) - 16);
    }
  }
  // Routes of the cached filters (issue 13): for each 11-bit COB-ID the set of epoch-cached ports
  // that accept it (bit per port), computed on first use and dropped when an epoch moves.
  struct Route {
    uint32_t to = 0;        // receivers: the cached ports that accept the COB-ID + the open ones
    uint32_t declined = 0;  // the cached ports that decline it
    uint8_t known = 0;      // computed
    uint8_t rejected = 0;   // popcount(declined)
    // The same for the port that sent the COB-ID when the route was computed (-1: none): its
    // receivers (to without the sender) and declined deliveries (without its own "no").
    int32_t sender = -1;
    uint32_t to_sender = 0;
    uint32_t rejected_sender = 0;
  };
  void RebuildRouteState() noexcept;
  /// Route state to be rebuilt; the fast path is off until then (its epoch test fails).
  void InvalidateRoutes() noexcept {
    routes_valid_ = fast_ = false;
    fast_epoch_ = &kNoEpoch;
    fast_epoch_value_ = kNoEpoch + 1;
  }
  void ComputeRoute(Route& r, int from, const Frame& f) noexcept;
  bool EpochsMoved() const noexcept {
    for (int e = 0; e < num_epochs_; ++e)
      if (*epochs_[static_cast<size_t>(e)] != epoch_values_[static_cast<size_t>(e)]) return true;
    return false;
  }
  static constexpr int kMaxRoutedPorts = 32;
  std::vector<Port> ports_;
  // &ports_[i] for the routed ports (ports_ never reallocates after construction): the fast path
  // indexes with one load instead of the multiply by sizeof(Port) (issue 13).
  std::array<Port*, kMaxRoutedPorts> port_ptr_{};
  bool routes_valid_ = false;  // route state matches the ports' filters and epochs
  bool fast_ = false;  // routes valid, no bus filter, no uncached filter, <= 32 ports, <= 1 epoch
  // The one epoch of the fast path (a constant 0 when no port has one) and its value; not fast_:
  // kNoEpoch and a value it never has.
  const uint32_t* fast_epoch_ = &kNoEpoch;
  uint32_t fast_epoch_value_ = kNoEpoch + 1;
  static constexpr uint32_t kNoEpoch = 0;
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
