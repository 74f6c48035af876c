// Cyclone DDS transport on loopback (CYCLONEDDS_URI set by ctest to the loopback config). Each
// endpoint is its own DDS participant; the partition is unique per test process so parallel runs
// never cross.
#include <unistd.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <thread>

#include "hil/bus/dds_transport.h"
#include "transport_checks.h"

using namespace rapr::bus;
using rapr::test::MakeFrame;

namespace {
DdsOptions Opts(const char* tag) {
  DdsOptions o;
  o.partition = std::string("rapr-test-") + tag + "-" + std::to_string(::getpid());
  return o;
}
}  // namespace

TEST_CASE("dds: two participants exchange 20000 frames, counted and exact", "[dds]") {
  DdsTransport a("leg0", "master", {}, Opts("bulk")), b("leg0", "drives", {}, Opts("bulk"));
  a.Open();
  b.Open();
  CHECK(a.topic() == "rt/rapr/leg0/can_frames");
  REQUIRE(a.WaitForPeers(1, 10000));
  REQUIRE(b.WaitForPeers(1, 10000));
  CHECK_FALSE(b.WaitReadable(1'000'000));  // idle
  TimedFrame one = MakeFrame(0x201, 4, true, 1);
  REQUIRE(a.Send(Span<const TimedFrame>(&one, 1)) == 1);
  CHECK(b.WaitReadable(5'000'000'000));
  REQUIRE(b.Receive(Span<TimedFrame>(&one, 1)) == 1);
  CHECK(rapr::test::BulkExchange(a, b, 20000, 64, 60000) == "");
  CHECK(b.stats().rx_frames == 20001);
  TimedFrame in[4];
  CHECK(a.Receive(Span<TimedFrame>(in, 4)) == 0);  // no echo of own frames
}

TEST_CASE("dds: a burst is one sample, taken a frame at a time, in order, any sample size",
          "[dds]") {
  // 150 frames in one Send: three samples of 64, 64 and 22 frames; the reader takes them into
  // one-frame spans (the rest of a sample waits in the endpoint). A sender writing one sample per
  // frame (framespersample=1, no write batching) interoperates: the wire type is the same; that
  // receiver polls 200 us before it blocks (spinus).
  for (uint32_t fps : {64u, 1u}) {
    DdsOptions o = Opts(fps == 64 ? "burst64" : "burst1");
    o.frames_per_sample = fps;
    o.write_batch = fps == 64;
    DdsOptions ob = Opts(fps == 64 ? "burst64" : "burst1");
    ob.spin_us = fps == 64 ? 0 : 200;  // the receiver polls before it blocks
    DdsTransport a("leg2", "master", {}, o), b("leg2", "drives", {}, ob);
    a.Open();
    b.Open();
    REQUIRE(a.WaitForPeers(1, 10000));
    REQUIRE(b.WaitForPeers(1, 10000));
    std::vector<TimedFrame> out(150);
    for (uint32_t i = 0; i < 150; ++i) out[i] = MakeFrame(0x180 + i % 64, 12, true, i);
    REQUIRE(a.Send(Span<const TimedFrame>(out.data(), out.size())) == 150);
    CHECK(a.stats().tx_frames == 150);
    uint32_t got = 0;
    std::string why;
    for (int tries = 0; got < 150 && tries < 5000; ++tries) {
      TimedFrame f;
      if (b.Receive(Span<TimedFrame>(&f, 1)) == 1) {
        if (!rapr::test::FrameIs(f, 0x180 + got % 64, 12, true, got, &why)) break;
        ++got;
      } else {
        b.WaitReadable(1'000'000);
      }
    }
    INFO(why);
    CHECK(got == 150);
    CHECK(b.stats().rx_frames == 150);
    TimedFrame f;
    CHECK(b.Receive(Span<TimedFrame>(&f, 1)) == 0);
  }
  DdsOptions bad;
  bad.frames_per_sample = 65;
  REQUIRE_THROWS_WITH(DdsTransport("leg2", "x", {}, bad), Catch::Contains("frames per sample 65"));
}

TEST_CASE("dds: ping-pong between two threads, 2000 nine-drive cycles", "[dds]") {
  DdsTransport m("leg1", "master", ReceiveConfig{MasterFilters(), kCanErrMask}, Opts("cycle"));
  DdsTransport d("leg1", "drives", {}, Opts("cycle"));
  m.Open();
  d.Open();
  REQUIRE(m.WaitForPeers(1, 10000));
  REQUIRE(d.WaitForPeers(1, 10000));
  std::atomic<bool> stop{false};
  std::atomic<uint64_t> echoed{0};
  std::thread drives([&] {
    TimedFrame in[32];
    while (!stop.load()) {
      const size_t n = d.Receive(Span<TimedFrame>(in, 32));
      for (size_t i = 0; i < n; ++i) {
        if (in[i].frame.cob_id() >= 0x201 && in[i].frame.cob_id() <= 0x209) {
          TimedFrame r = MakeFrame(in[i].frame.cob_id() - 0x200 + 0x180, 12, true, in[i].time_ns);
          while (d.Send(Span<const TimedFrame>(&r, 1)) != 1) std::this_thread::yield();
          echoed.fetch_add(1);
        }
      }
      if (n == 0) std::this_thread::yield();
    }
  });
  uint64_t replies = 0;
  std::string failure;
  for (uint32_t c = 0; c < 2000 && failure.empty(); ++c) {
    TimedFrame out[10];
    out[0] = MakeFrame(0x080, 0, false, c);
    for (uint32_t n = 1; n <= 9; ++n) out[n] = MakeFrame(0x200 + n, 16, true, c * 16 + n);
    REQUIRE(m.Send(Span<const TimedFrame>(out, 10)) == 10);
    size_t got = rapr::test::ReceiveFor(m, 9, 5000, [&](const TimedFrame& f) {
      const uint32_t node = f.frame.cob_id() - 0x180;
      std::string why;
      if (!rapr::test::FrameIs(f, 0x180 + node, 12, true, c * 16 + node, &why) && failure.empty())
        failure = why;
    });
    replies += got;
    if (got != 9)
      failure = "cycle " + std::to_string(c) + ": " + std::to_string(got) + " of 9 replies";
  }
  stop = true;
  drives.join();
  CHECK(failure == "");
  CHECK(replies == 2000 * 9);
  CHECK(echoed.load() == 2000 * 9);
}

TEST_CASE("dds: different partitions and domains do not cross", "[dds]") {
  DdsOptions p1 = Opts("iso1"), p2 = Opts("iso2");
  DdsTransport a("leg0", "a", {}, p1), b("leg0", "b", {}, p2), c("leg0", "c", {}, p1);
  a.Open();
  b.Open();
  c.Open();
  REQUIRE(a.WaitForPeers(1, 10000));  // c only
  TimedFrame f = MakeFrame(0x201, 8, true, 1);
  REQUIRE(a.Send(Span<const TimedFrame>(&f, 1)) == 1);
  TimedFrame in[4];
  REQUIRE(rapr::test::ReceiveFor(c, 1, 5000, [](const TimedFrame&) {}) == 1);
  usleep(100000);
  CHECK(b.Receive(Span<TimedFrame>(in, 4)) == 0);
  DdsOptions other = p1;
  other.domain_id = 1;
  DdsTransport e("leg0", "e", {}, other);
  e.Open();
  REQUIRE(a.Send(Span<const TimedFrame>(&f, 1)) == 1);
  REQUIRE(rapr::test::ReceiveFor(c, 1, 5000, [](const TimedFrame&) {}) == 1);
  usleep(200000);
  CHECK(e.Receive(Span<TimedFrame>(in, 4)) == 0);
}

TEST_CASE("dds: software filters and error frames as on SocketCAN", "[dds]") {
  DdsTransport spy("leg2", "spy", {}, Opts("flt"));
  DdsTransport d3("leg2", "node3", ReceiveConfig{DriveNodeFilters(3), 0}, Opts("flt"));
  DdsTransport m("leg2", "master", ReceiveConfig{MasterFilters(), kCanErrMask}, Opts("flt"));
  spy.Open();
  d3.Open();
  m.Open();
  REQUIRE(spy.WaitForPeers(2, 10000));
  REQUIRE(d3.WaitForPeers(1, 10000));
  REQUIRE(m.WaitForPeers(1, 10000));
  TimedFrame f[6] = {MakeFrame(0x080, 0, false, 1), MakeFrame(0x203, 4, true, 2),
                     MakeFrame(0x204, 4, true, 3),  MakeFrame(0x603, 8, false, 4),
                     MakeFrame(0x183, 12, true, 5), MakeFrame(kCanErrFlag | 0x40, 8, false, 6)};
  REQUIRE(spy.Send(Span<const TimedFrame>(f, 6)) == 6);
  std::vector<uint32_t> ids3, idsm;
  rapr::test::ReceiveFor(d3, 3, 5000, [&](const TimedFrame& x) { ids3.push_back(x.frame.can_id); });
  rapr::test::ReceiveFor(m, 3, 5000, [&](const TimedFrame& x) { idsm.push_back(x.frame.can_id); });
  CHECK(ids3 == std::vector<uint32_t>{0x080, 0x203, 0x603});
  CHECK(idsm == std::vector<uint32_t>{0x080, 0x183, kCanErrFlag | 0x40});
  CHECK(m.stats().rx_error_frames == 1);
}

TEST_CASE("dds: observer topics carry typed drive commands and states", "[dds]") {
  DdsObserver pub("leg0", Opts("obs")), sub("leg0", Opts("obs"), true);
  pub.Open();
  sub.Open();
  REQUIRE(pub.WaitForReaders(10000));
  usleep(100000);  // reader side of discovery
  DriveCommandSample c;
  c.node_id = 2;
  c.controlword = 0x000F;
  c.mode_of_operation = 10;
  c.target_torque = -123;
  c.time_ns = 42;
  DriveStateSample s;
  s.node_id = 2;
  s.statusword = 0x0627;
  s.position_actual = 100000;
  s.velocity_actual = -5;
  s.torque_actual = 77;
  std::vector<DriveCommandSample> cs(8);
  std::vector<DriveStateSample> ss(8);
  size_t nc = 0, ns = 0;
  for (int i = 0; i < 200 && (nc == 0 || ns == 0); ++i) {  // best effort: publish until seen
    REQUIRE(pub.Publish(c));
    REQUIRE(pub.Publish(s));
    usleep(10000);
    nc += sub.Take(Span<DriveCommandSample>(cs.data() + (nc ? 1 : 0), nc ? 7 : 8));
    ns += sub.Take(Span<DriveStateSample>(ss.data() + (ns ? 1 : 0), ns ? 7 : 8));
  }
  REQUIRE(nc > 0);
  REQUIRE(ns > 0);
  CHECK(cs[0].node_id == 2);
  CHECK(cs[0].controlword == 0x000F);
  CHECK(cs[0].mode_of_operation == 10);
  CHECK(cs[0].target_torque == -123);
  CHECK(cs[0].time_ns == 42);
  CHECK(ss[0].statusword == 0x0627);
  CHECK(ss[0].position_actual == 100000);
  CHECK(ss[0].velocity_actual == -5);
  CHECK(ss[0].torque_actual == 77);
}

TEST_CASE("dds: a bad configuration is a clear error", "[dds]") {
  DdsOptions o = Opts("bad");
  o.domain_id = 100000;  // outside the valid DDS domain range
  DdsTransport t("leg0", "x", {}, o);
  REQUIRE_THROWS_WITH(t.Open(), Catch::Contains("dds:") && Catch::Contains("domain 100000"));
  REQUIRE_THROWS_WITH(DdsTransport("", "x"), Catch::Contains("empty bus name"));
}

namespace {
struct Echo {
  DdsTransport* d = nullptr;
  std::atomic<uint64_t> seen{0};
  std::atomic<uint64_t> bad{0};
};
void EchoFrames(void* ctx, const TimedFrame* in, size_t n) {
  auto* e = static_cast<Echo*>(ctx);
  for (size_t i = 0; i < n; ++i) {
    if (in[i].frame.cob_id() != 0x7E0) {
      ++e->bad;  // the filter below lets only 0x7E0 through
      continue;
    }
    TimedFrame f = in[i];
    f.frame.can_id = 0x7E1;
    while (e->d->Send(Span<const TimedFrame>(&f, 1)) != 1) std::this_thread::yield();
    ++e->seen;
  }
}
}  // namespace

TEST_CASE("dds: the receive callback answers from Cyclone's thread, filters applied, in order",
          "[dds]") {
  Echo echo;
  ReceiveConfig only_ping;
  only_ping.filters = {{0x7E0, 0x7FF}};
  DdsTransport m("leg2", "master", {}, Opts("cb")), d("leg2", "drives", only_ping, Opts("cb"));
  echo.d = &d;
  d.SetReceiveCallback(&EchoFrames, &echo);
  m.Open();
  d.Open();
  REQUIRE(m.WaitForPeers(1, 10000));
  REQUIRE(d.WaitForPeers(1, 10000));
  constexpr int kRounds = 2000;
  int in_order = 0;
  for (int i = 0; i < kRounds; ++i) {
    TimedFrame ping = MakeFrame(0x7E0, 8, false, i), other = MakeFrame(0x123, 2, false, i);
    REQUIRE(m.Send(Span<const TimedFrame>(&other, 1)) == 1);  // filtered out on the drives side
    REQUIRE(m.Send(Span<const TimedFrame>(&ping, 1)) == 1);
    TimedFrame back;
    size_t got = 0;
    for (int w = 0; w < 1000 && got == 0; ++w) {
      got = m.Receive(Span<TimedFrame>(&back, 1));
      if (!got) m.WaitReadable(10'000'000);
    }
    REQUIRE(got == 1);
    in_order += back.frame.cob_id() == 0x7E1 && back.time_ns == ping.time_ns;
  }
  CHECK(in_order == kRounds);
  CHECK(echo.seen == static_cast<uint64_t>(kRounds));
  CHECK(echo.bad == 0);
  // With the callback set, Receive on that endpoint returns nothing.
  TimedFrame x;
  CHECK(d.Receive(Span<TimedFrame>(&x, 1)) == 0);
  d.Close();
}
