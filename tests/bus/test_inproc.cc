// The in-process transport: delivery, filters, error frames, modelled wire delays, bus specs.
#include <catch2/catch.hpp>
#include <chrono>
#include <thread>

#include "hil/bus/bus_spec.h"
#include "hil/bus/inproc_transport.h"
#include "transport_checks.h"

using namespace rapr::bus;
using rapr::test::MakeFrame;

TEST_CASE("inproc: bulk frames arrive in order, complete and unchanged", "[inproc]") {
  InProcessBus bus("leg0");
  InProcessTransport a(bus, "master"), b(bus, "drives");
  a.Open();
  b.Open();
  CHECK(rapr::test::BulkExchange(a, b, 100000, 64, 10000) == "");
  CHECK(a.stats().tx_frames == 100000);
  CHECK(b.stats().rx_frames == 100000);
  CHECK(b.stats().rx_dropped == 0);
  // The sender does not hear itself.
  TimedFrame buf[4];
  CHECK(a.Receive(Span<TimedFrame>(buf, 4)) == 0);
}

TEST_CASE("inproc: every other endpoint receives, a full queue drops and counts", "[inproc]") {
  InProcessBus::Options o;
  o.queue_capacity = 8;
  InProcessBus bus("leg1", o);
  InProcessTransport a(bus, "a"), b(bus, "b"), c(bus, "c");
  a.Open();
  b.Open();
  c.Open();
  TimedFrame f[10];
  for (uint32_t i = 0; i < 10; ++i) f[i] = MakeFrame(0x181, 12, true, i);
  CHECK(a.Send(Span<const TimedFrame>(f, 10)) == 10);
  TimedFrame in[16];
  CHECK(b.Receive(Span<TimedFrame>(in, 16)) == 8);  // capacity 8: two dropped
  CHECK(b.stats().rx_dropped == 2);
  std::string why;
  CHECK(rapr::test::FrameIs(in[7], 0x181, 12, true, 7, &why));
  CHECK(c.Receive(Span<TimedFrame>(in, 3)) == 3);  // partial read keeps the rest
  CHECK(c.Receive(Span<TimedFrame>(in, 16)) == 5);
  // A closed endpoint neither sends nor receives.
  c.Close();
  CHECK(c.Send(Span<const TimedFrame>(f, 1)) == 0);
  CHECK(c.stats().tx_failed == 1);
  CHECK(std::string(c.last_error()).find("inproc:leg1/c") != std::string::npos);
}

TEST_CASE("inproc: per-node filters and error frames", "[inproc]") {
  InProcessBus bus("leg2");
  ReceiveConfig drive3{DriveNodeFilters(3), 0};  // no error frames
  ReceiveConfig master{MasterFilters(), kCanErrMask};
  InProcessTransport m(bus, "master", master), d3(bus, "node3", drive3), spy(bus, "spy");
  m.Open();
  d3.Open();
  spy.Open();
  TimedFrame f[6] = {MakeFrame(0x080, 0, false, 1), MakeFrame(0x203, 4, true, 2),
                     MakeFrame(0x204, 4, true, 3),  MakeFrame(0x603, 8, false, 4),
                     MakeFrame(0x183, 12, true, 5), MakeFrame(kCanErrFlag | 0x40, 8, false, 6)};
  REQUIRE(spy.Send(Span<const TimedFrame>(f, 6)) == 6);
  TimedFrame in[8];
  REQUIRE(d3.Receive(Span<TimedFrame>(in, 8)) == 3);  // SYNC, its RPDO1, its SDO request
  CHECK(in[0].frame.can_id == 0x080);
  CHECK(in[1].frame.can_id == 0x203);
  CHECK(in[2].frame.can_id == 0x603);
  REQUIRE(m.Receive(Span<TimedFrame>(in, 8)) ==
          3);  // SYNC (0x080 function code), TPDO1 of node 3, error
  CHECK(in[1].frame.can_id == 0x183);
  CHECK(in[2].frame.is_error());
  CHECK(m.stats().rx_error_frames == 1);
  CHECK(d3.stats().rx_error_frames == 0);
  REQUIRE_THROWS_WITH(DriveNodeFilters(0), Catch::Contains("node id 0"));
}

TEST_CASE("inproc: invalid lengths are refused, not sent", "[inproc]") {
  InProcessBus bus("legX");
  InProcessTransport a(bus, "a"), b(bus, "b");
  a.Open();
  b.Open();
  TimedFrame f[3] = {MakeFrame(0x181, 8, false, 0), MakeFrame(0x182, 8, false, 1),
                     MakeFrame(0x183, 8, false, 2)};
  f[1].frame.len = 13;  // not a CAN FD length, and > 8 for classic
  CHECK(a.Send(Span<const TimedFrame>(f, 3)) == 1);
  CHECK(a.stats().tx_failed == 2);
  CHECK(std::string(a.last_error()).find("invalid frame length") != std::string::npos);
  TimedFrame in[4];
  CHECK(b.Receive(Span<TimedFrame>(in, 4)) == 1);
}

TEST_CASE("inproc: modelled wire delays serialise frames on the bus clock", "[inproc]") {
  InProcessBus::Options o;
  o.model_wire_delay = true;
  o.rates = BitRates{1'000'000, 8'000'000};
  InProcessBus bus("legD", o);
  InProcessTransport m(bus, "m"), d(bus, "d");
  m.Open();
  d.Open();
  TimedFrame f[4] = {MakeFrame(0x080, 0, false, 0), MakeFrame(0x201, 16, true, 1),
                     MakeFrame(0x202, 16, true, 2), MakeFrame(0x203, 16, true, 3)};
  for (auto& x : f) x.time_ns = 1'000'000;  // all queued at t = 1 ms
  REQUIRE(m.Send(Span<const TimedFrame>(f, 4)) == 4);
  TimedFrame in[8];
  bus.AdvanceTo(1'000'000 + 54'999);
  CHECK(d.Receive(Span<TimedFrame>(in, 8)) == 0);  // SYNC needs 55 us
  bus.AdvanceTo(1'000'000 + 55'000);
  REQUIRE(d.Receive(Span<TimedFrame>(in, 8)) == 1);
  CHECK(in[0].time_ns == 1'055'000);
  bus.AdvanceTo(1'000'000 + 55'000 + 3 * 58'125);
  REQUIRE(d.Receive(Span<TimedFrame>(in, 8)) == 3);
  CHECK(in[0].time_ns == 1'113'125);
  CHECK(in[2].time_ns == 1'229'375);
  CHECK(bus.busy_ns() == 55'000 + 3 * 58'125);
  // A frame sent after the bus went idle starts at its own time.
  TimedFrame late = MakeFrame(0x181, 12, true, 9);
  late.time_ns = 2'000'000;
  REQUIRE(d.Send(Span<const TimedFrame>(&late, 1)) == 1);
  bus.AdvanceTo(2'053'125);
  REQUIRE(m.Receive(Span<TimedFrame>(in, 8)) == 1);
  CHECK(in[0].time_ns == 2'053'125);
}

TEST_CASE("bus specs parse, name the problem, and make transports", "[spec]") {
  BusSpec s = ParseBusSpec("socketcan:vcan1");
  CHECK(s.kind == BusSpec::Kind::kSocketCan);
  CHECK(s.bus == "vcan1");
  s = ParseBusSpec("dds:leg0?domain=7&partition=benchA");
  CHECK(s.kind == BusSpec::Kind::kDds);
  CHECK(s.bus == "leg0");
  CHECK(s.dds.domain_id == 7);
  CHECK(s.dds.partition == "benchA");
  CHECK(ToString(s) == "dds:leg0?domain=7&partition=benchA");
  REQUIRE_THROWS_WITH(ParseBusSpec("vcan0"),
                      Catch::Contains("vcan0") && Catch::Contains("<kind>:<name>"));
  REQUIRE_THROWS_WITH(ParseBusSpec("usb:x"), Catch::Contains("unknown transport 'usb'"));
  REQUIRE_THROWS_WITH(ParseBusSpec("dds:leg0?domain=x"), Catch::Contains("domain 'x'"));
  s = ParseBusSpec("dds:leg1?partition=p&framespersample=1&writebatch=1&recvprio=70");
  CHECK(s.dds.frames_per_sample == 1);
  CHECK(s.dds.write_batch);
  CHECK(s.dds.recv_priority == 70);
  CHECK(ToString(s) == "dds:leg1?domain=0&partition=p&framespersample=1&writebatch=1&recvprio=70");
  CHECK(ParseBusSpec(ToString(s)).dds.frames_per_sample == 1);
  s = ParseBusSpec("dds:leg1");
  CHECK(s.dds.frames_per_sample == 64);
  CHECK_FALSE(s.dds.write_batch);
  CHECK_FALSE(ParseBusSpec("dds:leg1?writebatch=0").dds.write_batch);
  CHECK(s.dds.recv_priority == 0);
  REQUIRE_THROWS_WITH(ParseBusSpec("dds:leg0?framespersample=65"),
                      Catch::Contains("framespersample '65'") && Catch::Contains("1..64"));
  REQUIRE_THROWS_WITH(ParseBusSpec("dds:leg0?writebatch=yes"), Catch::Contains("writebatch 'yes'"));
  REQUIRE_THROWS_WITH(ParseBusSpec("dds:leg0?recvprio=100"), Catch::Contains("recvprio '100'"));
  CHECK(ParseBusSpec("dds:leg0?spinus=300").dds.spin_us == 300);
  CHECK(ToString(ParseBusSpec("dds:leg0?spinus=300")) ==
        "dds:leg0?domain=0&partition=rapr&spinus=300");
  REQUIRE_THROWS_WITH(ParseBusSpec("dds:leg0?spinus=-1"), Catch::Contains("spinus '-1'"));
  REQUIRE_THROWS_WITH(ParseBusSpec("dds:leg0?speed=1"),
                      Catch::Contains("unknown parameter 'speed'"));
  REQUIRE_THROWS_WITH(ParseBusSpec("inproc:"), Catch::Contains("empty"));
  InProcessHub hub;
  auto a = MakeTransport(ParseBusSpec("inproc:leg0"), "a", {}, &hub);
  auto b = MakeTransport(ParseBusSpec("inproc:leg0"), "b", {}, &hub);
  a->Open();
  b->Open();
  TimedFrame f = MakeFrame(0x201, 4, true, 1), g;
  CHECK(a->Send(Span<const TimedFrame>(&f, 1)) == 1);
  CHECK(b->Receive(Span<TimedFrame>(&g, 1)) == 1);
  REQUIRE_THROWS_WITH(MakeTransport(ParseBusSpec("inproc:leg0"), "c", {}, nullptr),
                      Catch::Contains("InProcessHub"));
}

TEST_CASE("inproc: WaitReadable times out when idle and wakes on a frame", "[inproc]") {
  InProcessBus bus("legW");
  InProcessTransport a(bus, "a"), b(bus, "b");
  a.Open();
  b.Open();
  CHECK_FALSE(b.WaitReadable(2'000'000));  // 2 ms, nothing sent
  std::thread t([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    TimedFrame f = MakeFrame(0x201, 4, true, 1);
    a.Send(Span<const TimedFrame>(&f, 1));
  });
  CHECK(b.WaitReadable(5'000'000'000));
  t.join();
  TimedFrame g;
  CHECK(b.Receive(Span<TimedFrame>(&g, 1)) == 1);
}

#include "alloc_counter.h"
#include "hil/bus/transport_port.h"

TEST_CASE("TransportPort: CANopen FrameSink over a transport, batched per flush, allocation-free",
          "[inproc][alloc]") {
  InProcessBus bus("legP");
  InProcessTransport mt(bus, "master"), dt(bus, "drives");
  mt.Open();
  dt.Open();
  TransportPort master(mt, 16, 8), drives(dt);
  rapr::canopen::FrameSink& sink = master;  // what the CANopen objects see
  const uint8_t cw[4] = {0x0F, 0x00, 0x10, 0x00};
  rapr::test::AllocScope scope;
  for (int cycle = 0; cycle < 100; ++cycle) {
    master.SetTime(cycle * 500'000);
    REQUIRE(sink.Send(rapr::canopen::MakeFrame(0x080, nullptr, 0)));
    for (uint16_t n = 1; n <= 9; ++n)
      REQUIRE(sink.Send(rapr::canopen::MakeFrame(0x200 + n, cw, 4, true)));
    CHECK(master.queued() == 10);
    REQUIRE(master.Flush() == 10);
    int got = 0;
    rapr::canopen::Frame f;
    int64_t t = -1;
    while (drives.Receive(&f, &t)) {
      if (got == 0) CHECK(f.can_id == 0x080);
      if (got == 5) CHECK((f.can_id == 0x205 && f.len == 4 && f.is_fd() && f.data[0] == 0x0F));
      CHECK(t == cycle * 500'000);
      ++got;
    }
    CHECK(got == 10);
  }
  CHECK(scope.news() == 0);
  CHECK(scope.mallocs() == 0);
  // A full outbox refuses and counts (16 slots).
  for (int i = 0; i < 17; ++i) sink.Send(rapr::canopen::MakeFrame(0x181, nullptr, 0));
  CHECK(master.dropped() == 1);
  CHECK(master.Flush() == 16);
}
