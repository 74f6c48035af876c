// The one interface every bus transport (in-process, SocketCAN, Cyclone DDS) implements.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "drives/canopen/frame.h"
#include "hil/bus/span.h"

namespace rapr::bus {

using canopen::Frame;
using canopen::TimedFrame;

/// Kernel flag bits in Frame::can_id (`<linux/can.h>`).
inline constexpr uint32_t kCanEffFlag = 0x80000000u;  ///< CAN_EFF_FLAG: 29-bit identifier
inline constexpr uint32_t kCanRtrFlag = 0x40000000u;  ///< CAN_RTR_FLAG: remote frame
inline constexpr uint32_t kCanErrFlag =
    0x20000000u;  ///< CAN_ERR_FLAG: error frame (class in bits 0..28)
inline constexpr uint32_t kCanErrMask = 0x1FFFFFFFu;  ///< CAN_ERR_MASK: all error classes

/// An error opening or configuring a transport. The message names the transport, the interface or
/// domain, and what to do about it. Never thrown by Send/Receive.
class BusError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A receive filter with the kernel's `struct can_filter` semantics: a frame with identifier `rx`
/// passes when `(rx & can_mask) == (can_id & can_mask)`. Flag bits take part when in the mask.
struct Filter {
  uint32_t can_id = 0;
  uint32_t can_mask = 0;
};

/// True when `can_id` passes `f`.
constexpr bool Matches(const Filter& f, uint32_t can_id) noexcept {
  return (can_id & f.can_mask) == (f.can_id & f.can_mask);
}

/// What an endpoint receives. Set before Open(); the per-cycle path never changes it.
struct ReceiveConfig {
  /// Data/remote frames pass when they match any filter; empty = receive every frame.
  std::vector<Filter> filters;
  /// Error-frame classes delivered (the kernel's CAN_RAW_ERR_FILTER mask); 0 = none.
  uint32_t error_mask = kCanErrMask;
};

/// True when `f` is delivered to an endpoint with configuration `rc` (the kernel's rule: error
/// frames by error class mask, others by the filter list). Allocation-free.
bool Accepts(const ReceiveConfig& rc, const Frame& f) noexcept;

/// Filters for the usual CANopen roles (11-bit COB-IDs, CiA 301 predefined connection set).
/// A drive (node 1..127) receives NMT (0x000), SYNC (0x080), its RPDO1..4 (0x200/0x300/0x400/0x500
/// + node) and its SDO requests (0x600 + node).
std::vector<Filter> DriveNodeFilters(uint8_t node_id);
/// A master receives EMCY (0x080 + node, node 1..127), TPDO1..4 (0x180/0x280/0x380/0x480 + node),
/// SDO responses (0x580 + node) and heartbeats (0x700 + node): i.e. everything but NMT, SYNC, RPDOs
/// and SDO requests. Expressed as one filter per function code.
std::vector<Filter> MasterFilters();

/// Counters kept by every transport; updated only by the thread that calls Send/Receive.
struct TransportStats {
  uint64_t tx_frames = 0;  ///< frames handed to the bus
  uint64_t tx_calls = 0;   ///< Send() calls that moved at least one frame
  uint64_t tx_failed = 0;  ///< frames Send() could not hand over (queue full, EAGAIN, ENOBUFS, ...)
  uint64_t rx_frames = 0;  ///< frames returned by Receive(), error frames included
  uint64_t rx_calls = 0;   ///< Receive() calls that returned at least one frame
  uint64_t rx_error_frames = 0;  ///< of rx_frames, error frames (can_id has kCanErrFlag)
  uint64_t rx_dropped = 0;  ///< frames lost before Receive() (queue overflow, kernel drop count)
  uint64_t rx_invalid = 0;  ///< frames discarded as malformed (bad length)
};

/// One endpoint (node) on one bus. A frame sent by an endpoint is received by every *other*
/// endpoint on the same bus whose ReceiveConfig accepts it, in the order sent (as on a CAN bus with
/// the kernel's default CAN_RAW_LOOPBACK=1, CAN_RAW_RECV_OWN_MSGS=0).
///
/// Contract of the per-cycle path (Send, Receive, stats): no heap allocation, no exception, no
/// blocking (non-blocking sockets; a full queue makes Send return fewer frames and counts
/// tx_failed). One thread at a time per endpoint. Open/Close may allocate and Open throws.
class Transport {
 public:
  virtual ~Transport() = default;
  Transport(const Transport&) = delete;
  Transport& operator=(const Transport&) = delete;

  /// "inproc:leg0/master", "socketcan:vcan0", "dds:leg0" and the like.
  const std::string& name() const noexcept { return name_; }

  /// Opens the endpoint; idempotent. @throws BusError naming the interface and the remedy.
  virtual void Open() = 0;
  /// Closes the endpoint; idempotent; never throws.
  virtual void Close() noexcept = 0;
  virtual bool is_open() const noexcept = 0;

  /// Hands `frames` to the bus in order; returns how many were taken (a prefix of `frames`). Frames
  /// with an invalid length are not sent (counted in tx_failed, sending stops there). `time_ns` is
  /// the sender's bench time; transports that carry it (in-process, DDS) pass it on.
  virtual size_t Send(Span<const TimedFrame> frames) noexcept = 0;
  /// Moves up to `out.size()` received frames into `out`, oldest first; returns how many. Never
  /// waits. `time_ns` on return: in-process = sender's time (or modelled arrival time with wire
  /// delays); SocketCAN = CLOCK_MONOTONIC when read from the socket; DDS = sender's time.
  virtual size_t Receive(Span<TimedFrame> out) noexcept = 0;
  /// Blocks until a frame may be receivable or `timeout_ns` passed; returns false on timeout (or
  /// when the transport cannot wait: then it returns true at once and the caller polls). For
  /// split-process runs, where spinning would starve the peer and the middleware's threads on a
  /// small machine. SocketCAN: poll(); DDS: a waitset on a read condition; in-process: a condition
  /// variable.
  virtual bool WaitReadable(int64_t timeout_ns) noexcept { return true; }

  const TransportStats& stats() const noexcept { return stats_; }
  /// The last per-cycle error (errno text and the call), or "" — fixed storage, no allocation.
  const char* last_error() const noexcept { return last_error_; }

 protected:
  explicit Transport(std::string name) : name_(std::move(name)) { last_error_[0] = '\0'; }
  /// Records `what` and strerror(err) in last_error_ without allocating.
  void SetLastError(const char* what, int err) noexcept;

  std::string name_;
  TransportStats stats_;
  char last_error_[160];
};

}  // namespace rapr::bus
