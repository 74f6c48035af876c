// The fault injector and the FaultTransport decorator: frame classes, deterministic per-frame
// decisions (rate, window, bus, node), corruption of exactly one bit, the same frames lost whether
// decided by the injector or through a wrapped transport, no allocation per frame.
#include <catch2/catch.hpp>

#include <bitset>
#include <cstring>

#include "alloc_counter.h"
#include "hil/bus/fault_transport.h"
#include "hil/bus/inproc_transport.h"
#include "transport_checks.h"

using namespace rapr::bus;

namespace {
Frame F(uint16_t cob, uint8_t len = 8, uint8_t fill = 0) {
  Frame f;
  f.can_id = cob;
  f.len = len;
  if (len > 8) f.flags = rapr::canopen::kFlagFd;
  for (int i = 0; i < len; ++i) f.data[i] = static_cast<uint8_t>(fill + i);
  return f;
}
}  // namespace

TEST_CASE("fault injector: frame classes and nodes of the pre-defined connection set", "[fault]") {
  CHECK(Classify(F(0x000, 2)) == FrameClass::kNmt);
  CHECK(Classify(F(0x080, 0)) == FrameClass::kSync);
  CHECK(Classify(F(0x085)) == FrameClass::kEmcy);
  CHECK(Classify(F(0x183)) == FrameClass::kTpdo);
  CHECK(Classify(F(0x283)) == FrameClass::kTpdo);
  CHECK(Classify(F(0x203)) == FrameClass::kRpdo);
  CHECK(Classify(F(0x503)) == FrameClass::kRpdo);
  CHECK(Classify(F(0x583)) == FrameClass::kSdoServer);
  CHECK(Classify(F(0x603)) == FrameClass::kSdoClient);
  CHECK(Classify(F(0x77F, 1)) == FrameClass::kHeartbeat);
  CHECK(Classify(F(0x180)) == FrameClass::kOther);  // node 0
  Frame err = F(0x001);
  err.can_id |= kCanErrFlag;
  CHECK(Classify(err) == FrameClass::kOther);
  CHECK(FrameNode(F(0x183)) == 3);
  CHECK(FrameNode(F(0x77F, 1)) == 0x7F);
  CHECK(FrameNode(F(0x080, 0)) == 0);
}

TEST_CASE("fault injector: rate, window, bus, class and node select the frames", "[fault]") {
  FaultInjector inj(7);
  WireFaultRule r;
  r.rate = 0.25;
  r.bus = 1;
  r.classes = ClassBit(FrameClass::kTpdo);
  r.start_ns = 1000;
  r.end_ns = 2000;
  inj.AddRule(r);
  // Outside the window, on another bus or another class: never.
  int lost = 0;
  for (int i = 0; i < 1000; ++i) {
    Frame f = F(0x181, 8, static_cast<uint8_t>(i));
    inj.SetTime(500 + i);  // 500..1499: half inside
    if (!inj.Apply(0, &f)) ++lost;
    Frame g = F(0x201, 8, static_cast<uint8_t>(i));
    if (!inj.Apply(1, &g)) ++lost;
  }
  CHECK(lost == 0);
  // Inside: about a quarter, and the same frame always gets the same decision.
  int n = 0, same = 0;
  for (int i = 0; i < 20000; ++i) {
    inj.SetTime(1000 + i % 1000);
    Frame f = F(0x181 + i % 9, 12, static_cast<uint8_t>(i / 9));
    Frame f2 = f;
    const bool a = inj.Apply(1, &f), b = inj.Apply(1, &f2);
    n += !a;
    same += a == b;
  }
  CHECK(same == 20000);
  CHECK(n > 20000 * 0.25 * 0.9);
  CHECK(n < 20000 * 0.25 * 1.1);
  CHECK(inj.dropped() == static_cast<uint64_t>(2 * n));
  // A node rule: only that node's frames.
  FaultInjector hb(1);
  WireFaultRule h;
  h.classes = ClassBit(FrameClass::kHeartbeat);
  h.node = 0x7F;
  hb.AddRule(h);
  Frame m = F(0x77F, 1), d = F(0x705, 1);
  CHECK_FALSE(hb.Apply(0, &m));
  CHECK(hb.Apply(0, &d));
  WireFaultRule bad;
  bad.rate = 1.5;
  CHECK_THROWS_AS(hb.AddRule(bad), std::invalid_argument);
}

TEST_CASE("fault injector: corruption flips exactly one payload bit", "[fault]") {
  FaultInjector inj(3);
  WireFaultRule r;
  r.action = WireFaultRule::Action::kCorrupt;
  inj.AddRule(r);
  for (int i = 0; i < 200; ++i) {
    inj.SetTime(i * 500000);
    Frame f = F(0x181, 12, static_cast<uint8_t>(i)), orig = f;
    REQUIRE(inj.Apply(0, &f));
    int bits = 0;
    for (int b = 0; b < 12; ++b) bits += std::bitset<8>(f.data[b] ^ orig.data[b]).count();
    CHECK(bits == 1);
    CHECK(f.can_id == orig.can_id);
    CHECK(f.len == orig.len);
  }
  CHECK(inj.corrupted() == 200);
}

TEST_CASE("fault transport: a wrapped in-process endpoint loses the injector's frames", "[fault]") {
  InProcessBus bus("leg0");
  InProcessTransport a(bus, "master"), b(bus, "drives");
  FaultInjector inj(11), ref(11);
  WireFaultRule r;
  r.rate = 0.3;
  inj.AddRule(r);
  ref.AddRule(r);
  FaultTransport fa(a, inj, 0, 16);  // smaller than a batch: chunks
  fa.Open();
  b.Open();
  CHECK(fa.name() == "fault+" + a.name());
  TimedFrame out[40], in[64];
  uint64_t expected = 0, received = 0, back = 0, expected_back = 0;
  rapr::test::AllocScope alloc;
  for (int cyc = 0; cyc < 200; ++cyc) {
    inj.SetTime(cyc * 500000);
    ref.SetTime(cyc * 500000);
    for (int i = 0; i < 40; ++i) {
      out[i].frame = F(static_cast<uint16_t>(0x201 + i % 9), 4, static_cast<uint8_t>(cyc + i));
      Frame c = out[i].frame;
      expected += ref.Apply(0, &c);
    }
    CHECK(fa.Send(Span<const TimedFrame>(out, 40)) == 40);  // lost frames count as sent
    received += b.Receive(Span<TimedFrame>(in, 64));
    // The other direction: frames the wrapped endpoint receives go through the injector too.
    for (int i = 0; i < 10; ++i) {
      out[i].frame = F(static_cast<uint16_t>(0x181 + i % 9), 12, static_cast<uint8_t>(cyc * 3 + i));
      Frame c = out[i].frame;
      expected_back += ref.Apply(0, &c);
    }
    REQUIRE(b.Send(Span<const TimedFrame>(out, 10)) == 10);
    back += fa.Receive(Span<TimedFrame>(in, 64));
  }
  CHECK(alloc.news() == 0);
  CHECK(alloc.mallocs() == 0);
  CHECK(received == expected);
  CHECK(back == expected_back);
  CHECK(expected < 8000 * 0.75);
  CHECK(expected > 8000 * 0.65);
  CHECK(fa.stats().tx_frames == received);
}

TEST_CASE("fault transport: one direction only, and exempt COB-IDs pass a bus-off", "[fault]") {
  InProcessBus bus("leg0");
  InProcessTransport a(bus, "controller"), b(bus, "plant");
  FaultInjector inj(3);
  inj.AddRule(WireFaultRule{});  // bus-off: every frame lost, always
  inj.SetTime(0);
  FaultTransport send_only(a, inj, 0, 8, FaultTransport::Direction::kSend);
  send_only.SetExempt(0x7F0, 0x7F1);
  send_only.Open();
  b.Open();
  TimedFrame out[3], in[8];
  out[0].frame = F(0x080, 0);  // SYNC: lost
  out[1].frame = F(0x7F0);     // exempt (a lockstep cycle marker): passes
  out[2].frame = F(0x204, 4);  // RPDO: lost
  rapr::test::AllocScope alloc;
  CHECK(send_only.Send(Span<const TimedFrame>(out, 3)) == 3);
  REQUIRE(b.Receive(Span<TimedFrame>(in, 8)) == 1);
  CHECK(in[0].frame.cob_id() == 0x7F0);
  // The other direction is not filtered by a send-only decorator.
  out[0].frame = F(0x184);
  out[1].frame = F(0x7F1);
  REQUIRE(b.Send(Span<const TimedFrame>(out, 2)) == 2);
  CHECK(send_only.Receive(Span<TimedFrame>(in, 8)) == 2);
  CHECK(alloc.news() == 0);
  CHECK(inj.dropped() == 2);

  // Receive only: what it sends passes, what it receives (but exempt ones) is lost.
  InProcessBus bus2("leg1");
  InProcessTransport c(bus2, "controller"), d(bus2, "plant");
  FaultTransport recv_only(c, inj, 0, 8, FaultTransport::Direction::kReceive);
  recv_only.SetExempt(0x7F1);
  recv_only.Open();
  d.Open();
  out[0].frame = F(0x080, 0);
  REQUIRE(recv_only.Send(Span<const TimedFrame>(out, 1)) == 1);
  CHECK(d.Receive(Span<TimedFrame>(in, 8)) == 1);
  out[0].frame = F(0x184);
  out[1].frame = F(0x7F1);
  REQUIRE(d.Send(Span<const TimedFrame>(out, 2)) == 2);
  REQUIRE(recv_only.Receive(Span<TimedFrame>(in, 8)) == 1);
  CHECK(in[0].frame.cob_id() == 0x7F1);
  // An extended (29-bit) frame with the exempt identifier's low bits is not exempt.
  out[0].frame = F(0x7F1);
  out[0].frame.can_id |= kCanEffFlag;
  REQUIRE(d.Send(Span<const TimedFrame>(out, 1)) == 1);
  CHECK(recv_only.Receive(Span<TimedFrame>(in, 8)) == 0);
}
