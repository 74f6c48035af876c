#include "hil/bus/inproc_transport.h"

#include <algorithm>

namespace rapr::bus {

InProcessBus::InProcessBus(std::string name, Options options)
    : name_(std::move(name)), options_(options) {
  if (options_.queue_capacity == 0)
    throw BusError("inproc bus '" + name_ + "': queue_capacity must be > 0");
  if (options_.model_wire_delay && options_.rates.nominal_bps == 0)
    throw BusError("inproc bus '" + name_ + "': wire-delay model needs a nominal bit rate > 0");
  endpoints_.reserve(16);
}

InProcessBus::~InProcessBus() = default;

void InProcessBus::AdvanceTo(int64_t now_ns) noexcept {
  int64_t cur = now_ns_.load(std::memory_order_relaxed);
  while (now_ns > cur && !now_ns_.compare_exchange_weak(cur, now_ns, std::memory_order_acq_rel)) {
  }
  if (options_.model_wire_delay && waiters_.load(std::memory_order_acquire) > 0) {
    std::lock_guard<std::mutex> lock(mu_);  // pairs with WaitReadable's predicate check
    cv_.notify_all();
  }
}

int64_t InProcessBus::busy_ns() const noexcept {
  std::lock_guard<std::mutex> lock(mu_);
  return busy_ns_;
}

void InProcessBus::Attach(InProcessTransport* t) {
  std::lock_guard<std::mutex> lock(mu_);
  if (std::find(endpoints_.begin(), endpoints_.end(), t) == endpoints_.end())
    endpoints_.push_back(t);
}

void InProcessBus::Detach(InProcessTransport* t) noexcept {
  std::lock_guard<std::mutex> lock(mu_);
  endpoints_.erase(std::remove(endpoints_.begin(), endpoints_.end(), t), endpoints_.end());
}

size_t InProcessBus::Deliver(InProcessTransport* from, Span<const TimedFrame> frames) noexcept {
  std::lock_guard<std::mutex> lock(mu_);
  size_t n = 0;
  for (const TimedFrame& in : frames) {
    if (!canopen::IsValidLength(in.frame.len, in.frame.is_fd())) break;
    TimedFrame f = in;
    if (options_.model_wire_delay) {
      const int64_t wire = WireTime_ns(f.frame, options_.rates);
      const int64_t start = std::max(f.time_ns, wire_free_ns_);
      f.time_ns = start + wire;
      wire_free_ns_ = f.time_ns;
      busy_ns_ += wire;
    }
    for (InProcessTransport* t : endpoints_) {
      if (t != from && Accepts(t->rx_, f.frame)) t->Push(f);
    }
    ++n;
  }
  if (n && waiters_.load(std::memory_order_relaxed) > 0)
    cv_.notify_all();  // mu_ held: no lost wake-up
  return n;
}

InProcessTransport::InProcessTransport(InProcessBus& bus, std::string node, ReceiveConfig rx)
    : Transport("inproc:" + bus.name() + "/" + node), bus_(bus), rx_(std::move(rx)) {}

InProcessTransport::~InProcessTransport() { Close(); }

void InProcessTransport::Open() {
  if (open_) return;
  {
    std::lock_guard<std::mutex> lock(bus_.mu_);
    ring_.assign(bus_.options_.queue_capacity, TimedFrame{});
    head_ = count_ = 0;
    dropped_ = 0;
  }
  bus_.Attach(this);
  open_ = true;
}

void InProcessTransport::Close() noexcept {
  if (!open_) return;
  bus_.Detach(this);
  open_ = false;
}

bool InProcessTransport::Push(const TimedFrame& f) noexcept {
  if (count_ == ring_.size()) {
    ++dropped_;
    return false;
  }
  ring_[(head_ + count_) % ring_.size()] = f;
  ++count_;
  return true;
}

size_t InProcessTransport::Send(Span<const TimedFrame> frames) noexcept {
  if (!open_) {
    stats_.tx_failed += frames.size();
    SetLastError("Send", EBADF);
    return 0;
  }
  const size_t n = bus_.Deliver(this, frames);
  if (n < frames.size()) {
    stats_.tx_failed += frames.size() - n;
    SetLastError("Send: invalid frame length", EINVAL);
  }
  stats_.tx_frames += n;
  if (n) ++stats_.tx_calls;
  return n;
}

size_t InProcessTransport::Receive(Span<TimedFrame> out) noexcept {
  if (!open_) return 0;
  const bool delayed = bus_.options_.model_wire_delay;
  const int64_t now = bus_.now_ns();
  size_t n = 0;
  {
    std::lock_guard<std::mutex> lock(bus_.mu_);
    while (n < out.size() && count_ > 0) {
      const TimedFrame& f = ring_[head_];
      if (delayed && f.time_ns > now) break;
      out[n++] = f;
      head_ = (head_ + 1) % ring_.size();
      --count_;
    }
    stats_.rx_dropped = dropped_;
  }
  for (size_t i = 0; i < n; ++i) stats_.rx_error_frames += out[i].frame.is_error() ? 1 : 0;
  stats_.rx_frames += n;
  if (n) ++stats_.rx_calls;
  return n;
}

bool InProcessTransport::WaitReadable(int64_t timeout_ns) noexcept {
  if (!open_) return false;
  std::unique_lock<std::mutex> lock(bus_.mu_);
  auto ready = [&] {
    return count_ > 0 && (!bus_.options_.model_wire_delay || ring_[head_].time_ns <= bus_.now_ns());
  };
  bus_.waiters_.fetch_add(1, std::memory_order_acq_rel);
  const bool ok = bus_.cv_.wait_for(lock, std::chrono::nanoseconds(timeout_ns), ready);
  bus_.waiters_.fetch_sub(1, std::memory_order_acq_rel);
  return ok;
}

}  // namespace rapr::bus
