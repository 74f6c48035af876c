// In-process bus: endpoints in one process exchange frames through preallocated queues (the default
// transport, and the fastest). Optionally models the wire: frames are serialised on the bus and
// become receivable only when their worst-case wire time (can_timing.h) has elapsed on the bus
// clock.
#pragma once

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "hil/bus/can_timing.h"
#include "hil/bus/transport.h"

namespace rapr::bus {

class InProcessTransport;

/// One simulated bus. Endpoints (InProcessTransport) attach to it; it must outlive them.
/// Thread-safe: endpoints may be used from different threads (one thread per endpoint).
class InProcessBus {
 public:
  struct Options {
    /// Frames each endpoint can hold before Receive(); more are dropped (rx_dropped).
    size_t queue_capacity = 1024;
    /// Model wire delays: a frame sent at time t arrives at max(t, bus free) + wire time.
    bool model_wire_delay = false;
    BitRates rates;  ///< used when model_wire_delay
  };
  explicit InProcessBus(std::string name) : InProcessBus(std::move(name), Options{}) {}
  InProcessBus(std::string name, Options options);
  ~InProcessBus();
  InProcessBus(const InProcessBus&) = delete;
  InProcessBus& operator=(const InProcessBus&) = delete;

  const std::string& name() const noexcept { return name_; }
  const Options& options() const noexcept { return options_; }

  /// With wire delays: frames whose arrival time <= now_ns become receivable. The lockstep driver
  /// advances this (e.g. to each SYNC's time plus the cycle period). Monotonic; earlier values are
  /// ignored.
  void AdvanceTo(int64_t now_ns) noexcept;
  int64_t now_ns() const noexcept { return now_ns_.load(std::memory_order_acquire); }
  /// Sum of the modelled wire time of every frame sent so far, ns (bus busy time).
  int64_t busy_ns() const noexcept;

 private:
  friend class InProcessTransport;
  void Attach(InProcessTransport* t);
  void Detach(InProcessTransport* t) noexcept;
  size_t Deliver(InProcessTransport* from, Span<const TimedFrame> frames) noexcept;

  std::string name_;
  Options options_;
  mutable std::mutex mu_;
  std::vector<InProcessTransport*> endpoints_;  // guarded by mu_
  int64_t wire_free_ns_ = 0;                    // guarded by mu_
  int64_t busy_ns_ = 0;                         // guarded by mu_
  std::atomic<int64_t> now_ns_{0};
  std::condition_variable cv_;   // notified when frames are delivered or the clock advances
  std::atomic<int> waiters_{0};  // endpoints in WaitReadable: notify only when someone waits
};

/// One endpoint on an InProcessBus. See Transport for the contract.
class InProcessTransport final : public Transport {
 public:
  InProcessTransport(InProcessBus& bus, std::string node, ReceiveConfig rx = {});
  ~InProcessTransport() override;

  void Open() override;
  void Close() noexcept override;
  bool is_open() const noexcept override { return open_; }
  size_t Send(Span<const TimedFrame> frames) noexcept override;
  size_t Receive(Span<TimedFrame> out) noexcept override;
  bool WaitReadable(int64_t timeout_ns) noexcept override;

 private:
  friend class InProcessBus;
  bool Push(const TimedFrame& f) noexcept;  // called with bus.mu_ held

  InProcessBus& bus_;
  ReceiveConfig rx_;
  bool open_ = false;
  std::vector<TimedFrame> ring_;  // capacity fixed at Open; guarded by bus.mu_
  size_t head_ = 0, count_ = 0;   // guarded by bus.mu_
  uint64_t dropped_ = 0;          // guarded by bus.mu_
};

}  // namespace rapr::bus
