#include "hil/bus/transport_port.h"

#include <algorithm>

namespace rapr::bus {

TransportPort::TransportPort(Transport& transport, size_t outbox, size_t inbox)
    : transport_(transport), out_(std::max<size_t>(outbox, 1)), in_(std::max<size_t>(inbox, 1)) {}

bool TransportPort::Send(const canopen::Frame& frame) noexcept {
  if (out_count_ == out_.size()) {
    ++dropped_;
    return false;
  }
  out_[out_count_].frame = frame;
  out_[out_count_].time_ns = time_ns_;
  ++out_count_;
  return true;
}

size_t TransportPort::Flush(bool keep_unsent) noexcept {
  if (out_count_ == 0) return 0;
  const size_t n = transport_.Send(Span<const TimedFrame>(out_.data(), out_count_));
  if (n < out_count_ && keep_unsent) {
    std::copy(out_.begin() + static_cast<std::ptrdiff_t>(n),
              out_.begin() + static_cast<std::ptrdiff_t>(out_count_), out_.begin());
    out_count_ -= n;
  } else {
    dropped_ += out_count_ - n;
    out_count_ = 0;
  }
  return n;
}

bool TransportPort::Receive(canopen::Frame* out, int64_t* time_ns) noexcept {
  if (in_count_ == 0) {
    in_head_ = 0;
    in_count_ = transport_.Receive(Span<TimedFrame>(in_.data(), in_.size()));
    if (in_count_ == 0) return false;
  }
  const TimedFrame& f = in_[in_head_++];
  --in_count_;
  *out = f.frame;
  if (time_ns) *time_ns = f.time_ns;
  return true;
}

}  // namespace rapr::bus
