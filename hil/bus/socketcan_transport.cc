#include "hil/bus/socketcan_transport.h"

#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <time.h>
#include <unistd.h>

#include <cstring>

namespace rapr::bus {

static_assert(sizeof(Frame) == sizeof(struct canfd_frame), "Frame must be a canfd_frame");
static_assert(CANFD_MTU == 72 && CAN_MTU == 16, "unexpected kernel MTUs");

#ifndef SO_RXQ_OVFL
#define SO_RXQ_OVFL 40
#endif

std::string VcanCreateHint(const std::string& ifname) {
  return "create a virtual CAN FD interface with: sudo modprobe vcan; sudo ip link add dev " +
         ifname + " type vcan; sudo ip link set " + ifname + " mtu 72 up";
}

SocketCanTransport::SocketCanTransport(std::string ifname, ReceiveConfig rx, Options options)
    : Transport("socketcan:" + ifname),
      ifname_(std::move(ifname)),
      rx_(std::move(rx)),
      options_(options) {
  if (options_.batch == 0) options_.batch = 1;
}

SocketCanTransport::~SocketCanTransport() { Close(); }

void SocketCanTransport::Open() {
  if (fd_ >= 0) return;
  if (ifname_.empty() || ifname_.size() >= IFNAMSIZ)
    throw BusError("socketcan: bad interface name '" + ifname_ + "' (1.." +
                   std::to_string(IFNAMSIZ - 1) + " characters)");
  int s = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (s < 0) {
    const int err = errno;
    if (err == EAFNOSUPPORT)
      throw BusError(
          "socketcan:" + ifname_ +
          ": socket(PF_CAN, SOCK_RAW, CAN_RAW) failed: " + std::strerror(err) +
          " -- this kernel has no CAN support (CONFIG_CAN unset). On a normal Linux: sudo modprobe "
          "can-raw vcan. Here: run the SocketCAN tests in the QEMU guest (hil/vcan-guest/run -- "
          "COMMAND...)");
    throw BusError("socketcan:" + ifname_ + ": socket(PF_CAN) failed: " + std::strerror(err));
  }
  auto fail = [&](const std::string& msg) {
    ::close(s);
    throw BusError("socketcan:" + ifname_ + ": " + msg);
  };
  const unsigned ifindex = ::if_nametoindex(ifname_.c_str());
  if (ifindex == 0)
    fail("no such network interface '" + ifname_ + "' (" + std::strerror(errno) + "); " +
         VcanCreateHint(ifname_));
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, ifname_.c_str(), IFNAMSIZ - 1);
  if (::ioctl(s, SIOCGIFFLAGS, &ifr) == 0 && !(ifr.ifr_flags & IFF_UP))
    fail("interface '" + ifname_ + "' is down; bring it up with: sudo ip link set " + ifname_ +
         " up");
  if (options_.fd) {
    if (::ioctl(s, SIOCGIFMTU, &ifr) == 0 && ifr.ifr_mtu != CANFD_MTU)
      fail("interface '" + ifname_ + "' has MTU " + std::to_string(ifr.ifr_mtu) +
           ", CAN FD needs 72: sudo ip link set " + ifname_ + " down; sudo ip link set " + ifname_ +
           " mtu 72 up");
    const int on = 1;
    if (::setsockopt(s, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) != 0)
      fail(std::string("setsockopt(CAN_RAW_FD_FRAMES): ") + std::strerror(errno));
  }
  {
    const int own = options_.recv_own ? 1 : 0;
    if (::setsockopt(s, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own) != 0)
      fail(std::string("setsockopt(CAN_RAW_RECV_OWN_MSGS): ") + std::strerror(errno));
  }
  if (!rx_.filters.empty()) {
    std::vector<can_filter> kf;
    kf.reserve(rx_.filters.size());
    for (const Filter& f : rx_.filters) kf.push_back({f.can_id, f.can_mask});
    if (::setsockopt(s, SOL_CAN_RAW, CAN_RAW_FILTER, kf.data(),
                     static_cast<socklen_t>(kf.size() * sizeof(can_filter))) != 0)
      fail(std::string("setsockopt(CAN_RAW_FILTER): ") + std::strerror(errno));
  }
  {
    const can_err_mask_t em = rx_.error_mask & CAN_ERR_MASK;
    if (::setsockopt(s, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &em, sizeof em) != 0)
      fail(std::string("setsockopt(CAN_RAW_ERR_FILTER): ") + std::strerror(errno));
  }
  {
    const int on = 1;
    ::setsockopt(s, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on);  // best effort: drop counter
    const int rcv = options_.rcvbuf_bytes;
    // SO_RCVBUFFORCE (CAP_NET_ADMIN) passes rmem_max; else SO_RCVBUF, capped by the kernel.
    if (rcv > 0 && ::setsockopt(s, SOL_SOCKET, SO_RCVBUFFORCE, &rcv, sizeof rcv) != 0)
      ::setsockopt(s, SOL_SOCKET, SO_RCVBUF, &rcv, sizeof rcv);
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(ifindex);
  if (::bind(s, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0)
    fail(std::string("bind: ") + std::strerror(errno));

  const size_t b = options_.batch;
  tx_msgs_.assign(b, mmsghdr{});
  tx_iov_.assign(b, iovec{});
  rx_msgs_.assign(b, mmsghdr{});
  rx_iov_.assign(b, iovec{});
  rx_buf_.assign(b, Frame{});
  cmsg_stride_ = CMSG_SPACE(sizeof(uint32_t));
  rx_cmsg_.assign(b * cmsg_stride_, 0);
  for (size_t i = 0; i < b; ++i) {
    tx_msgs_[i].msg_hdr.msg_iov = &tx_iov_[i];
    tx_msgs_[i].msg_hdr.msg_iovlen = 1;
    rx_iov_[i].iov_base = &rx_buf_[i];
    rx_iov_[i].iov_len = sizeof(Frame);
    rx_msgs_[i].msg_hdr.msg_iov = &rx_iov_[i];
    rx_msgs_[i].msg_hdr.msg_iovlen = 1;
  }
  fd_ = s;
}

void SocketCanTransport::Close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

size_t SocketCanTransport::Send(Span<const TimedFrame> frames) noexcept {
  if (fd_ < 0) {
    stats_.tx_failed += frames.size();
    SetLastError("Send on a closed socket", EBADF);
    return 0;
  }
  size_t sent = 0;
  while (sent < frames.size()) {
    size_t n = 0;
    bool invalid = false;
    const size_t chunk = std::min(options_.batch, frames.size() - sent);
    for (; n < chunk; ++n) {
      const Frame& f = frames[sent + n].frame;
      const bool fd = f.is_fd();
      if (!canopen::IsValidLength(f.len, fd) || (fd && !options_.fd)) {
        invalid = true;
        break;
      }
      tx_iov_[n].iov_base = const_cast<Frame*>(&f);
      tx_iov_[n].iov_len = fd ? CANFD_MTU : CAN_MTU;
    }
    int done = 0;
    if (n > 0) {
      do {
        done = ::sendmmsg(fd_, tx_msgs_.data(), static_cast<unsigned>(n), MSG_DONTWAIT);
      } while (done < 0 && errno == EINTR);
      if (done < 0) {
        SetLastError("sendmmsg", errno);
        break;
      }
      sent += static_cast<size_t>(done);
      stats_.tx_frames += static_cast<uint64_t>(done);
      if (done > 0) ++stats_.tx_calls;
    }
    if (invalid && static_cast<size_t>(done) == n) {
      SetLastError("Send: invalid frame length or FD frame on a classic socket", EINVAL);
      break;
    }
    if (static_cast<size_t>(done) < n) break;  // queue full
  }
  stats_.tx_failed += frames.size() - sent;
  return sent;
}

size_t SocketCanTransport::Receive(Span<TimedFrame> out) noexcept {
  if (fd_ < 0) return 0;
  size_t got = 0;
  while (got < out.size()) {
    const size_t want = std::min(options_.batch, out.size() - got);
    for (size_t i = 0; i < want; ++i) {
      msghdr& h = rx_msgs_[i].msg_hdr;
      h.msg_control = rx_cmsg_.data() + i * cmsg_stride_;
      h.msg_controllen = cmsg_stride_;
      h.msg_flags = 0;
    }
    int n;
    do {
      n = ::recvmmsg(fd_, rx_msgs_.data(), static_cast<unsigned>(want), MSG_DONTWAIT, nullptr);
    } while (n < 0 && errno == EINTR);
    if (n < 0) {
      if (errno != EAGAIN && errno != EWOULDBLOCK) SetLastError("recvmmsg", errno);
      break;
    }
    if (n == 0) break;
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    const int64_t now = int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
    for (int i = 0; i < n; ++i) {
      const msghdr& h = rx_msgs_[i].msg_hdr;
      for (cmsghdr* c = CMSG_FIRSTHDR(const_cast<msghdr*>(&h)); c;
           c = CMSG_NXTHDR(const_cast<msghdr*>(&h), c)) {
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
          uint32_t drops;
          std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
          stats_.rx_dropped = drops;  // the socket's cumulative drop count
        }
      }
      Frame& f = rx_buf_[i];
      const unsigned len = rx_msgs_[i].msg_len;
      if (len == CANFD_MTU) {
        f.flags |= canopen::kFlagFd;
      } else if (len == CAN_MTU) {
        f.flags = 0;  // classic: byte 5 is padding, byte 7 len8_dlc
        f.res0 = f.res1 = 0;
      } else {
        ++stats_.rx_invalid;
        continue;
      }
      TimedFrame& o = out[got++];
      if (len == CAN_MTU) {
        std::memcpy(static_cast<void*>(&o.frame), &f, CAN_MTU);
        std::memset(o.frame.data + 8, 0, sizeof o.frame.data - 8);
      } else {
        o.frame = f;
      }
      o.time_ns = now;
      if (f.can_id & CAN_ERR_FLAG) ++stats_.rx_error_frames;
    }
    if (static_cast<size_t>(n) < want) break;
  }
  stats_.rx_frames += got;
  if (got) ++stats_.rx_calls;
  return got;
}

bool SocketCanTransport::WaitReadable(int64_t timeout_ns) noexcept {
  if (fd_ < 0) return false;
  pollfd p{fd_, POLLIN, 0};
  const timespec ts{static_cast<time_t>(timeout_ns / 1'000'000'000),
                    static_cast<long>(timeout_ns % 1'000'000'000)};
  int rc;
  do {
    rc = ::ppoll(&p, 1, &ts, nullptr);
  } while (rc < 0 && errno == EINTR);
  return rc > 0;
}

}  // namespace rapr::bus
