// The per-cycle path of every transport allocates nothing: global operator new is replaced in this
// binary (alloc_counter.cc) and counted per thread.
#include <unistd.h>

#include <catch2/catch.hpp>

#include "alloc_counter.h"
#include "hil/bus/can_timing.h"
#include "hil/bus/inproc_transport.h"
#include "hil/bus/socketcan_transport.h"
#include "transport_checks.h"
#ifdef RAPR_BUS_HAVE_DDS
#include "hil/bus/dds_transport.h"
#endif

using namespace rapr::bus;

TEST_CASE("the allocation counter counts", "[alloc]") {
  rapr::test::AllocScope scope;
  auto* p = new int(3);
  void* volatile q = std::malloc(10);
  CHECK(scope.news() == 1);
  CHECK(scope.mallocs() == 1);
  std::free(q);
  delete p;
}

TEST_CASE("inproc: cycles allocate nothing (operator new and malloc)", "[alloc][inproc]") {
  InProcessBus::Options o;
  o.model_wire_delay = true;
  InProcessBus bus("leg0", o);
  InProcessTransport m(bus, "m", ReceiveConfig{MasterFilters(), kCanErrMask});
  InProcessTransport d(bus, "d");
  m.Open();
  d.Open();
  bus.AdvanceTo(INT64_MAX / 2);
  REQUIRE(rapr::test::NineDriveCycle(m, d, 0, 1000) == 19);  // warm-up
  rapr::test::AllocScope scope;
  size_t moved = 0;
  for (uint32_t c = 1; c <= 1000; ++c) moved += rapr::test::NineDriveCycle(m, d, c, 1000);
  CHECK(moved == 19000);
  CHECK(scope.news() == 0);
  CHECK(scope.mallocs() == 0);
  // Timing helpers are allocation-free too.
  rapr::canopen::Frame f;
  f.len = 16;
  f.flags = rapr::canopen::kFlagFd | rapr::canopen::kFlagBrs;
  CHECK(WireTime_ns(f, BitRates{}) == 58125);
  CHECK(scope.news() == 0);
}

TEST_CASE("socketcan: Send/Receive on a closed endpoint allocate nothing", "[alloc][socketcan]") {
  SocketCanTransport t("rapr_nosuch0");
  TimedFrame f = rapr::test::MakeFrame(0x201, 4, true, 0);
  rapr::test::AllocScope scope;
  CHECK(t.Send(Span<const TimedFrame>(&f, 1)) == 0);
  CHECK(t.Receive(Span<TimedFrame>(&f, 1)) == 0);
  CHECK(scope.news() == 0);
  CHECK(scope.mallocs() == 0);
}

TEST_CASE("vcan: SocketCAN cycles allocate nothing", "[alloc][vcan]") {
  SocketCanTransport m("vcan2", ReceiveConfig{MasterFilters(), kCanErrMask}), d("vcan2");
  m.Open();
  d.Open();
  REQUIRE(rapr::test::NineDriveCycle(m, d, 0, 2000) == 19);
  rapr::test::AllocScope scope;
  size_t moved = 0;
  for (uint32_t c = 1; c <= 500; ++c) moved += rapr::test::NineDriveCycle(m, d, c, 2000);
  CHECK(moved == 500 * 19);
  CHECK(scope.news() == 0);
  CHECK(scope.mallocs() == 0);
}

#ifdef RAPR_BUS_HAVE_DDS
TEST_CASE("dds: cycles make no operator new call (Cyclone's C core mallocs)", "[alloc][dds]") {
  DdsOptions o;
  o.partition = "rapr-test-alloc-" + std::to_string(::getpid());
  DdsTransport m("leg0", "m", ReceiveConfig{MasterFilters(), kCanErrMask}, o),
      d("leg0", "d", {}, o);
  m.Open();
  d.Open();
  REQUIRE(m.WaitForPeers(1, 10000));
  REQUIRE(d.WaitForPeers(1, 10000));
  REQUIRE(rapr::test::NineDriveCycle(m, d, 0, 5000) == 19);
  rapr::test::AllocScope scope;
  size_t moved = 0;
  for (uint32_t c = 1; c <= 200; ++c) moved += rapr::test::NineDriveCycle(m, d, c, 5000);
  CHECK(moved == 200 * 19);
  CHECK(scope.news() == 0);
  // Not asserted: Cyclone DDS's own malloc calls on this thread (serialised samples).
  WARN("Cyclone DDS malloc calls on the cycle thread: " << scope.mallocs() << " for " << moved
                                                        << " frames");
}
#endif
