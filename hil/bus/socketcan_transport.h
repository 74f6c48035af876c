// SocketCAN transport: one CAN_RAW socket per interface (vcan0, can0, ...), CAN FD enabled
// (CAN_RAW_FD_FRAMES), non-blocking, batched with sendmmsg/recvmmsg, per-node receive filters
// (CAN_RAW_FILTER) and error frames surfaced (CAN_RAW_ERR_FILTER).
#pragma once

#include <sys/socket.h>
#include <sys/uio.h>

#include <string>
#include <vector>

#include "hil/bus/transport.h"

namespace rapr::bus {

/// The text of the remedy for a missing virtual interface, e.g. for "vcan0":
/// "ip link add dev vcan0 type vcan; ip link set vcan0 mtu 72 up" (after `modprobe vcan`).
std::string VcanCreateHint(const std::string& ifname);

class SocketCanTransport final : public Transport {
 public:
  struct Options {
    bool fd = true;         ///< CAN_RAW_FD_FRAMES; the interface must have MTU 72 (CANFD_MTU)
    bool recv_own = false;  ///< CAN_RAW_RECV_OWN_MSGS
    size_t batch = 64;      ///< frames per sendmmsg/recvmmsg call (buffers preallocated at Open)
    int rcvbuf_bytes = 1 << 20;  ///< SO_RCVBUF request (the kernel may cap it)
  };
  SocketCanTransport(std::string ifname, ReceiveConfig rx, Options options);
  explicit SocketCanTransport(std::string ifname, ReceiveConfig rx = {})
      : SocketCanTransport(std::move(ifname), std::move(rx), Options{}) {}
  ~SocketCanTransport() override;

  /// Opens and binds the socket.
  /// @throws BusError: PF_CAN unsupported by this kernel (EAFNOSUPPORT: no CONFIG_CAN), the
  /// interface does
  ///   not exist (with VcanCreateHint), is down, or has a classic MTU while fd is requested.
  void Open() override;
  void Close() noexcept override;
  bool is_open() const noexcept override { return fd_ >= 0; }
  /// Sends with sendmmsg in chunks of `batch`; stops at the first frame with an invalid length or
  /// when the kernel queue is full (EAGAIN/ENOBUFS: counted in tx_failed, last_error set).
  size_t Send(Span<const TimedFrame> frames) noexcept override;
  /// Reads with recvmmsg (MSG_DONTWAIT) until `out` is full or the socket is empty. Kernel drops
  /// are read from SO_RXQ_OVFL into stats().rx_dropped.
  size_t Receive(Span<TimedFrame> out) noexcept override;
  bool WaitReadable(int64_t timeout_ns) noexcept override;

  const std::string& ifname() const noexcept { return ifname_; }
  int fd() const noexcept { return fd_; }

 private:
  std::string ifname_;
  ReceiveConfig rx_;
  Options options_;
  int fd_ = -1;
  // Preallocated at Open for the per-cycle path.
  std::vector<mmsghdr> tx_msgs_, rx_msgs_;
  std::vector<iovec> tx_iov_, rx_iov_;
  std::vector<Frame> rx_buf_;
  std::vector<char> rx_cmsg_;  // batch * cmsg space for SO_RXQ_OVFL
  size_t cmsg_stride_ = 0;
};

}  // namespace rapr::bus
