#include "transport_checks.h"

#include <time.h>

#include <cstdio>
#include <thread>

namespace rapr::test {

namespace {
int64_t NowNs() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}
constexpr uint8_t kFdLens[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
}  // namespace

TimedFrame MakeFrame(uint32_t cob, uint8_t len, bool fd, uint32_t seq) {
  TimedFrame t;
  t.frame.can_id = cob;
  t.frame.len = len;
  t.frame.flags = fd ? (canopen::kFlagFd | canopen::kFlagBrs) : 0;
  for (uint8_t i = 0; i < len; ++i)
    t.frame.data[i] = static_cast<uint8_t>(seq * 131u + i * 7u + (seq >> 8));
  if (len >= 4) {
    t.frame.data[0] = static_cast<uint8_t>(seq);
    t.frame.data[1] = static_cast<uint8_t>(seq >> 8);
    t.frame.data[2] = static_cast<uint8_t>(seq >> 16);
    t.frame.data[3] = static_cast<uint8_t>(seq >> 24);
  }
  t.time_ns = seq;
  return t;
}

bool FrameIs(const TimedFrame& f, uint32_t cob, uint8_t len, bool fd, uint32_t seq,
             std::string* why) {
  const TimedFrame e = MakeFrame(cob, len, fd, seq);
  char buf[200];
  if (f.frame.can_id != e.frame.can_id || f.frame.len != e.frame.len || f.frame.is_fd() != fd) {
    std::snprintf(buf, sizeof buf, "seq %u: got id 0x%X len %u fd %d, want id 0x%X len %u fd %d",
                  seq, f.frame.can_id, f.frame.len, f.frame.is_fd(), e.frame.can_id, e.frame.len,
                  fd);
    *why = buf;
    return false;
  }
  if (fd && (f.frame.flags & canopen::kFlagBrs) == 0) {
    std::snprintf(buf, sizeof buf, "seq %u: BRS flag lost (flags 0x%X)", seq, f.frame.flags);
    *why = buf;
    return false;
  }
  for (uint8_t i = 0; i < len; ++i) {
    if (f.frame.data[i] != e.frame.data[i]) {
      std::snprintf(buf, sizeof buf, "seq %u: data[%u] = 0x%02X, want 0x%02X", seq, i,
                    f.frame.data[i], e.frame.data[i]);
      *why = buf;
      return false;
    }
  }
  return true;
}

size_t ReceiveFor(Transport& rx, size_t want, int timeout_ms,
                  const std::function<void(const TimedFrame&)>& sink) {
  TimedFrame buf[128];
  size_t got = 0;
  const int64_t deadline = NowNs() + int64_t{timeout_ms} * 1'000'000;
  while (got < want) {
    const size_t n = rx.Receive(Span<TimedFrame>(buf, 128));
    for (size_t i = 0; i < n; ++i) sink(buf[i]);
    got += n;
    if (n == 0) {
      if (NowNs() > deadline) break;
      std::this_thread::yield();
    }
  }
  return got;
}

namespace {
void Expected(uint32_t seq, uint32_t* cob, uint8_t* len, bool* fd) {
  *fd = (seq % 5) != 4;  // every fifth frame classic
  *len = *fd ? kFdLens[seq % 16] : static_cast<uint8_t>(seq % 9);
  *cob = 0x100u + (seq % 0x500u);
}
}  // namespace

std::string BulkExchange(Transport& tx, Transport& rx, uint32_t count, size_t burst,
                         int timeout_ms) {
  std::vector<TimedFrame> out(burst);
  uint32_t next_send = 0, next_recv = 0;
  std::string failure;
  auto sink = [&](const TimedFrame& f) {
    if (!failure.empty()) return;
    uint32_t cob;
    uint8_t len;
    bool fd;
    Expected(next_recv, &cob, &len, &fd);
    std::string why;
    if (!FrameIs(f, cob, len, fd, next_recv, &why)) failure = why;
    ++next_recv;
  };
  const int64_t deadline = NowNs() + int64_t{timeout_ms} * 1'000'000;
  TimedFrame in[128];
  while (next_recv < count && failure.empty()) {
    if (next_send < count) {
      const size_t n = std::min<size_t>(burst, count - next_send);
      for (size_t i = 0; i < n; ++i) {
        uint32_t cob;
        uint8_t len;
        bool fd;
        Expected(next_send + static_cast<uint32_t>(i), &cob, &len, &fd);
        out[i] = MakeFrame(cob, len, fd, next_send + static_cast<uint32_t>(i));
      }
      next_send += static_cast<uint32_t>(tx.Send(Span<const TimedFrame>(out.data(), n)));
    }
    // Drain what is there; the sender must not run ahead more than the receive queue can hold.
    for (;;) {
      const size_t got = rx.Receive(Span<TimedFrame>(in, 128));
      for (size_t i = 0; i < got; ++i) sink(in[i]);
      if (got < 128) break;
    }
    if (NowNs() > deadline) break;
    if (next_send - next_recv > 4 * burst) std::this_thread::yield();
  }
  if (!failure.empty()) return failure;
  if (next_recv != count)
    return "received " + std::to_string(next_recv) + " of " + std::to_string(count) +
           " frames (sent " + std::to_string(next_send) + ", tx_failed " +
           std::to_string(tx.stats().tx_failed) + ", rx_dropped " +
           std::to_string(rx.stats().rx_dropped) + ", last tx error '" + tx.last_error() + "')";
  return "";
}

size_t NineDriveCycle(Transport& master, Transport& drives, uint32_t cycle, int timeout_ms) {
  TimedFrame out[10];
  out[0] = MakeFrame(0x080, 0, false, cycle);  // SYNC
  for (uint32_t n = 1; n <= 9; ++n) out[n] = MakeFrame(0x200 + n, 16, true, cycle * 16 + n);
  size_t moved = 0;
  size_t sent = 0;
  const int64_t deadline = NowNs() + int64_t{timeout_ms} * 1'000'000;
  while (sent < 10 && NowNs() < deadline)
    sent += master.Send(Span<const TimedFrame>(out + sent, 10 - sent));
  moved += sent;
  TimedFrame in[32];
  size_t drive_rx = 0;
  while (drive_rx < 10 && NowNs() < deadline) drive_rx += drives.Receive(Span<TimedFrame>(in, 32));
  TimedFrame reply[9];
  for (uint32_t n = 1; n <= 9; ++n) reply[n - 1] = MakeFrame(0x180 + n, 12, true, cycle * 16 + n);
  sent = 0;
  while (sent < 9 && NowNs() < deadline)
    sent += drives.Send(Span<const TimedFrame>(reply + sent, 9 - sent));
  moved += sent;
  size_t master_rx = 0;
  while (master_rx < 9 && NowNs() < deadline) master_rx += master.Receive(Span<TimedFrame>(in, 32));
  return (drive_rx == 10 && master_rx == 9) ? moved : 0;
}

}  // namespace rapr::test
