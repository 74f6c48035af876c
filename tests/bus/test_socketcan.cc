// SocketCAN transport. [unit] cases run anywhere (they check the error paths this host's kernel
// takes); [vcan] cases need vcan0..vcan2 with MTU 72 and run inside the QEMU guest
// (hil/vcan-guest/run).
#include <errno.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>

#include <catch2/catch.hpp>

#include "hil/bus/socketcan_transport.h"
#include "transport_checks.h"

using namespace rapr::bus;
using rapr::test::MakeFrame;

namespace {
bool KernelHasCan() {
  const int s = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (s >= 0) ::close(s);
  return s >= 0;
}
}  // namespace

TEST_CASE("socketcan: opening fails with a clear error naming the interface and the remedy",
          "[socketcan]") {
  SocketCanTransport t("rapr_nosuch0");
  if (!KernelHasCan()) {
    // This host: no PF_CAN at all.
    REQUIRE_THROWS_WITH(t.Open(), Catch::Contains("socketcan:rapr_nosuch0") &&
                                      Catch::Contains("no CAN support") &&
                                      Catch::Contains("hil/vcan-guest/run"));
  } else {
    REQUIRE_THROWS_WITH(t.Open(), Catch::Contains("no such network interface 'rapr_nosuch0'") &&
                                      Catch::Contains("ip link add dev rapr_nosuch0 type vcan") &&
                                      Catch::Contains("mtu 72"));
  }
  CHECK_FALSE(t.is_open());
  TimedFrame f = MakeFrame(0x201, 4, true, 0);
  CHECK(t.Send(Span<const TimedFrame>(&f, 1)) == 0);  // closed: refused, counted, no crash
  CHECK(t.stats().tx_failed == 1);
  REQUIRE_THROWS_WITH(SocketCanTransport("").Open(), Catch::Contains("bad interface name"));
  CHECK(VcanCreateHint("vcan0") ==
        "create a virtual CAN FD interface with: sudo modprobe vcan; sudo ip link add dev vcan0 "
        "type vcan; "
        "sudo ip link set vcan0 mtu 72 up");
}

TEST_CASE("vcan: 200000 CAN FD and classic frames in bulk, counted, exact, in order", "[vcan]") {
  SocketCanTransport a("vcan0"), b("vcan0");
  a.Open();
  b.Open();
  CHECK(rapr::test::BulkExchange(a, b, 200000, 64, 60000) == "");
  CHECK(b.stats().rx_frames == 200000);
  CHECK(b.stats().rx_dropped == 0);
  CHECK(b.stats().rx_invalid == 0);
  // Batched: far fewer syscalls than frames.
  CHECK(a.stats().tx_calls < a.stats().tx_frames / 8);
  // Own frames are not echoed back (CAN_RAW_RECV_OWN_MSGS = 0).
  TimedFrame in[4];
  CHECK(a.Receive(Span<TimedFrame>(in, 4)) == 0);
}

TEST_CASE("vcan: buses are separate interfaces", "[vcan]") {
  SocketCanTransport a0("vcan0"), b1("vcan1"), a2("vcan2"), b2("vcan2");
  a0.Open();
  b1.Open();
  a2.Open();
  b2.Open();
  TimedFrame f = MakeFrame(0x201, 16, true, 5);
  REQUIRE(a0.Send(Span<const TimedFrame>(&f, 1)) == 1);
  f = MakeFrame(0x202, 16, true, 6);
  REQUIRE(a2.Send(Span<const TimedFrame>(&f, 1)) == 1);
  TimedFrame in[4];
  usleep(20000);
  CHECK(b1.Receive(Span<TimedFrame>(in, 4)) == 0);
  REQUIRE(b2.Receive(Span<TimedFrame>(in, 4)) == 1);
  std::string why;
  CHECK(rapr::test::FrameIs(in[0], 0x202, 16, true, 6, &why));
}

TEST_CASE("vcan: per-node kernel filters and error frames", "[vcan]") {
  SocketCanTransport spy("vcan1");
  SocketCanTransport d3("vcan1", ReceiveConfig{DriveNodeFilters(3), 0});
  SocketCanTransport m("vcan1", ReceiveConfig{MasterFilters(), kCanErrMask});
  spy.Open();
  d3.Open();
  m.Open();
  TimedFrame f[6] = {
      MakeFrame(0x080, 0, false, 1), MakeFrame(0x203, 4, true, 2),
      MakeFrame(0x204, 4, true, 3),  MakeFrame(0x603, 8, false, 4),
      MakeFrame(0x183, 12, true, 5), MakeFrame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, 8, false, 6)};
  REQUIRE(spy.Send(Span<const TimedFrame>(f, 6)) == 6);
  TimedFrame in[8];
  std::vector<uint32_t> ids3, idsm;
  rapr::test::ReceiveFor(d3, 3, 2000, [&](const TimedFrame& x) { ids3.push_back(x.frame.can_id); });
  rapr::test::ReceiveFor(m, 3, 2000, [&](const TimedFrame& x) { idsm.push_back(x.frame.can_id); });
  usleep(20000);
  CHECK(d3.Receive(Span<TimedFrame>(in, 8)) == 0);  // nothing beyond the filters
  CHECK(m.Receive(Span<TimedFrame>(in, 8)) == 0);
  CHECK(ids3 == std::vector<uint32_t>{0x080, 0x203, 0x603});
  CHECK(idsm == std::vector<uint32_t>{0x080u, 0x183u, uint32_t{CAN_ERR_FLAG | CAN_ERR_BUSOFF}});
  CHECK(m.stats().rx_error_frames == 1);
  CHECK(d3.stats().rx_error_frames == 0);
}

TEST_CASE("vcan: opening errors in a kernel with CAN", "[vcan]") {
  REQUIRE_THROWS_WITH(SocketCanTransport("vcan9").Open(),
                      Catch::Contains("no such network interface 'vcan9'") &&
                          Catch::Contains("ip link add dev vcan9 type vcan"));
  // vcan3 is created by the guest script with the classic MTU 16.
  REQUIRE_THROWS_WITH(SocketCanTransport("vcan3").Open(),
                      Catch::Contains("MTU 16") && Catch::Contains("mtu 72"));
  SocketCanTransport::Options classic;
  classic.fd = false;
  SocketCanTransport c("vcan3", {}, classic), c2("vcan3", {}, classic);
  c.Open();
  c2.Open();
  TimedFrame f[2] = {MakeFrame(0x181, 8, false, 1), MakeFrame(0x182, 12, true, 2)};
  CHECK(c.Send(Span<const TimedFrame>(f, 2)) == 1);  // FD frame refused on a classic socket
  CHECK(c.stats().tx_failed == 1);
  TimedFrame in[2];
  REQUIRE(rapr::test::ReceiveFor(c2, 1, 2000, [&](const TimedFrame& x) { in[0] = x; }) == 1);
  std::string why;
  CHECK(rapr::test::FrameIs(in[0], 0x181, 8, false, 1, &why));
}

TEST_CASE("vcan: nine-drive cycles over SocketCAN", "[vcan]") {
  SocketCanTransport m("vcan0"), d("vcan0");
  m.Open();
  d.Open();
  CHECK_FALSE(d.WaitReadable(1'000'000));  // idle: poll times out
  TimedFrame f = MakeFrame(0x201, 4, true, 1);
  REQUIRE(m.Send(Span<const TimedFrame>(&f, 1)) == 1);
  CHECK(d.WaitReadable(1'000'000'000));
  REQUIRE(d.Receive(Span<TimedFrame>(&f, 1)) == 1);
  for (uint32_t c = 0; c < 2000; ++c) REQUIRE(rapr::test::NineDriveCycle(m, d, c, 2000) == 19);
}

// ---- Interop with can-utils; driven by hil/vcan-guest/vcan_checks.sh, not run on their own. ----

TEST_CASE("interop: frames from cansend and cangen on vcan1 are received and counted",
          "[.interop-rx][guest]") {
  SocketCanTransport rx("vcan1");
  rx.Open();
  {
    FILE* f = std::fopen("/tmp/rx.ready", "w");
    if (f) std::fclose(f);
  }
  size_t n123 = 0, n5a1 = 0, n2a0 = 0, n2a1 = 0, other = 0, bad = 0;
  const size_t want = 2 + 2000 + 2000;
  const size_t got = rapr::test::ReceiveFor(rx, want, 60000, [&](const TimedFrame& t) {
    const Frame& f = t.frame;
    switch (f.can_id) {
      case 0x123:  // cansend vcan1 123#DEADBEEF
        ++n123;
        if (f.is_fd() || f.len != 4 || f.data[0] != 0xDE || f.data[1] != 0xAD ||
            f.data[2] != 0xBE || f.data[3] != 0xEF)
          ++bad;
        break;
      case 0x5A1:  // cansend vcan1 5A1##1 + 16 bytes 11 22 .. FF 00? (see vcan_checks.sh)
        ++n5a1;
        if (!f.is_fd() || !(f.flags & rapr::canopen::kFlagBrs) || f.len != 16 ||
            f.data[0] != 0x11 || f.data[14] != 0xFF || f.data[15] != 0x00)
          ++bad;
        break;
      case 0x2A0:  // cangen -I 2A0 -L 8 -f -b: CAN FD with BRS, 8 bytes
        ++n2a0;
        if (!f.is_fd() || f.len != 8) ++bad;
        break;
      case 0x2A1:  // cangen -I 2A1 -L 4: classic, 4 bytes
        ++n2a1;
        if (f.is_fd() || f.len != 4) ++bad;
        break;
      default:
        ++other;
    }
  });
  std::printf(
      "COUNTED %zu of %zu: 123=%zu 5A1=%zu 2A0=%zu 2A1=%zu other=%zu bad=%zu dropped=%llu\n", got,
      want, n123, n5a1, n2a0, n2a1, other, bad,
      static_cast<unsigned long long>(rx.stats().rx_dropped));
  CHECK(got == want);
  CHECK(n123 == 1);
  CHECK(n5a1 == 1);
  CHECK(n2a0 == 2000);
  CHECK(n2a1 == 2000);
  CHECK(other == 0);
  CHECK(bad == 0);
  CHECK(rx.stats().rx_dropped == 0);
}

TEST_CASE("interop: our transport sends 5 CAN FD frames on vcan2 for candump",
          "[.interop-tx][guest]") {
  SocketCanTransport tx("vcan2");
  tx.Open();
  TimedFrame f[5];
  for (uint32_t i = 0; i < 5; ++i) {
    f[i].frame.can_id = 0x301 + i;
    f[i].frame.len = 12;
    f[i].frame.flags = rapr::canopen::kFlagFd | rapr::canopen::kFlagBrs;
    for (uint8_t k = 0; k < 12; ++k) f[i].frame.data[k] = static_cast<uint8_t>(k + 1 + 16 * i);
  }
  REQUIRE(tx.Send(Span<const TimedFrame>(f, 5)) == 5);
  CHECK(tx.stats().tx_calls == 1);  // one sendmmsg
}
