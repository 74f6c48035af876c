// Adapter from a Transport to the drives' CANopen objects: a canopen::FrameSink (what NMT, SYNC,
// PDO, SDO objects send into) plus a Receive(Frame*) like canopen::MemoryBus::Port's, so a master
// or a set of emulated drives built on MemoryBus ports can run over SocketCAN or DDS unchanged.
#pragma once

#include <cstdint>
#include <vector>

#include "drives/canopen/cob_id.h"
#include "hil/bus/transport.h"

namespace rapr::bus {

/// Buffers sent frames until Flush() (one batched Transport::Send per cycle, e.g. after the SYNC
/// and the RPDOs are queued) and hands received frames out one by one. Fixed capacities (set at
/// construction); Send/Flush/Receive allocate nothing and never throw. Does not own the transport.
class TransportPort final : public canopen::FrameSink {
 public:
  /// `outbox` frames can be queued between flushes; Receive pulls up to `inbox` frames per refill.
  explicit TransportPort(Transport& transport, size_t outbox = 256, size_t inbox = 256);

  /// Queues `frame` with the time set by SetTime(); false (frame lost, counted) when the outbox is
  /// full.
  bool Send(const canopen::Frame& frame) noexcept override;
  /// Hands the queued frames to the transport; returns how many it took. Frames it did not take are
  /// kept for the next Flush when `keep_unsent`, else dropped and counted.
  size_t Flush(bool keep_unsent = false) noexcept;
  /// Next received frame (refilling from the transport when empty); false when nothing is there.
  bool Receive(canopen::Frame* out, int64_t* time_ns = nullptr) noexcept;

  /// Bench time stamped on frames sent from now on (e.g. the SYNC's time in lockstep).
  void SetTime(int64_t time_ns) noexcept { time_ns_ = time_ns; }
  size_t queued() const noexcept { return out_count_; }
  uint64_t dropped() const noexcept { return dropped_; }
  Transport& transport() noexcept { return transport_; }

 private:
  Transport& transport_;
  std::vector<TimedFrame> out_, in_;
  size_t out_count_ = 0, in_head_ = 0, in_count_ = 0;
  int64_t time_ns_ = 0;
  uint64_t dropped_ = 0;
};

}  // namespace rapr::bus
