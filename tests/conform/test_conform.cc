// The conformance suite with the tester and the node on two endpoints of a bus (hil/bus's
// in-process transport, the node served by a NodeServer in a second thread), against the same suite
// in-process; the step markers; a missing node.
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <thread>

#include "drives/tools/conformance.h"
#include "drives/tools/marker_link.h"
#include "drives/tools/node_harness.h"
#include "drives/tools/node_server.h"
#include "drives/tools/step_marker.h"
#include "hil/cli/bus_frame_io.h"

using namespace rapr;
using namespace rapr::drives;

namespace {

// A node (NodeServer) on `bus` in a second thread, until destroyed.
struct NodeThread {
  NodeThread(bus::InProcessHub& hub, const std::string& bus, uint8_t node_id)
      : ep(bus, "node", &hub), server(node_id, Sgd7sConfig{}, ep.io()) {
    thread = std::thread([this] {
      while (!stop.load() && server.WaitAndPoll(5'000'000)) {
      }
    });
  }
  ~NodeThread() {
    stop = true;
    thread.join();
  }
  cli::BusEndpoint ep;
  NodeServer server;
  std::atomic<bool> stop{false};
  std::thread thread;
};

}  // namespace

TEST_CASE("step marker: encode/decode round trip, malformed markers rejected", "[marker]") {
  StepMarker m;
  m.node_id = 5;
  m.flags = kStepPowerCycle;
  m.count = 60000;
  m.step_us = 500;
  m.sequence = 0xDEADBEEF;
  m.motor_velocity_rad_per_s = -63.5;
  m.motor_angle_rad = 1e-9;
  canopen::Frame f = EncodeStepMarker(m);
  CHECK(f.cob_id() == kStepMarkerCob);
  CHECK(f.len == 32);
  CHECK(f.is_fd());
  StepMarker d;
  REQUIRE(DecodeStepMarker(f, &d));
  CHECK(d.node_id == 5);
  CHECK(d.flags == kStepPowerCycle);
  CHECK(d.count == 60000);
  CHECK(d.step_us == 500);
  CHECK(d.sequence == 0xDEADBEEF);
  CHECK(d.motor_velocity_rad_per_s == -63.5);
  CHECK(d.motor_angle_rad == 1e-9);
  canopen::Frame shortf = f;
  shortf.len = 24;
  CHECK_FALSE(DecodeStepMarker(shortf, &d));
  canopen::Frame classic = f;
  classic.flags = 0;
  CHECK_FALSE(DecodeStepMarker(classic, &d));
  canopen::Frame ext = f;
  ext.can_id |= bus::kCanEffFlag;
  CHECK_FALSE(DecodeStepMarker(ext, &d));
  canopen::Frame ack = EncodeStepAck(m);
  CHECK(IsStepAck(ack, 5, 0xDEADBEEF));
  CHECK_FALSE(IsStepAck(ack, 6, 0xDEADBEEF));
  CHECK_FALSE(IsStepAck(ack, 5, 1));
}

TEST_CASE("node server over the in-process transport: SDO, steps, plant, power cycle", "[link]") {
  bus::InProcessHub hub;
  NodeThread node(hub, "inproc:t1", 9);
  cli::BusEndpoint tester("inproc:t1", "tester", &hub);
  MarkerNodeLink link(tester.io(), 9);
  NodeHarness h(link, 9);
  h.Boot();
  const canopen::Frame* b = h.Last(0x700 + 9);
  REQUIRE(b);
  CHECK(b->data[0] == 0);
  uint32_t v = 0;
  CHECK(h.UploadU32(0x1018, 4, &v) == 0);
  CHECK(v == 0x52000000u + 9);
  // The plant's velocity carried by the marker reaches the encoder: 0x606C over SDO.
  h.motor_velocity_rad_per_s = 2.0;
  h.Step();
  CHECK(h.UploadU32(0x606C, 0, &v) == 0);
  CHECK(static_cast<int32_t>(v) == std::lround(2.0 * (1 << 20) / (2 * M_PI)));
  // A batch of 10000 steps with heartbeats every 10 ms: 500 heartbeats, none lost.
  CHECK(h.DownloadU32(0x1017, 0, 10, 2) == 0);
  h.ClearRx();
  h.Steps(10000);
  CHECK(h.Count(0x700 + 9) == 500);
  CHECK(link.error().empty());
  // Power cycle: a new node (0x1017 back to its default 0), boot-up frame.
  h.ClearRx();
  h.Boot();
  CHECK(h.Count(0x700 + 9) == 1);
  CHECK(h.UploadU32(0x1017, 0, &v) == 0);
  CHECK(v == 0);
  CHECK(node.server.power_cycles() == 2);
  CHECK(link.steps() > 10000);
}

TEST_CASE("no node on the bus: the link says so, the suite fails fast, no hang", "[link]") {
  bus::InProcessHub hub;
  cli::BusEndpoint tester("inproc:empty", "tester", &hub);
  MarkerNodeLink::Options o;
  o.handshake_timeout_ms = 200;
  o.reply_timeout_ms = 100;
  MarkerNodeLink link(tester.io(), 5, o);
  ConformanceOptions opt;
  opt.node_id = 5;
  opt.link = &link;
  std::vector<ConformanceCheck> checks;
  auto t0 = std::chrono::steady_clock::now();
  CHECK_FALSE(RunConformance(opt, &checks));
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20));
  REQUIRE(!checks.empty());
  CHECK(checks.back().group == "link");
  CHECK_FALSE(checks.back().pass);
  CHECK(checks.back().detail.find("did not answer a step marker") != std::string::npos);
  CHECK(checks.back().detail.find("rapr node --bus inproc:empty --node 5") != std::string::npos);
}

TEST_CASE("a node that stops answering: the step that was not acknowledged is named", "[link]") {
  bus::InProcessHub hub;
  auto node = std::make_unique<NodeThread>(hub, "inproc:t2", 3);
  cli::BusEndpoint tester("inproc:t2", "tester", &hub);
  MarkerNodeLink::Options o;
  o.reply_timeout_ms = 100;
  MarkerNodeLink link(tester.io(), 3, o);
  NodeHarness h(link, 3);
  h.Boot();
  h.Steps(10);
  CHECK(link.error().empty());
  node.reset();  // the node vanishes
  h.Step();
  CHECK(link.error().find("did not acknowledge step marker") != std::string::npos);
  CHECK(link.error().find("after 11 steps") != std::string::npos);
}

TEST_CASE(
    "conformance suite over the in-process transport, node in a second thread: all pass, "
    "same table as in-process",
    "[conformance]") {
  bus::InProcessHub hub;
  NodeThread node(hub, "inproc:leg0", 5);
  cli::BusEndpoint tester("inproc:leg0", "tester", &hub);
  MarkerNodeLink link(tester.io(), 5);
  ConformanceOptions remote;
  remote.node_id = 5;
  remote.link = &link;
  std::vector<ConformanceCheck> over_bus, local;
  const bool ok = RunConformance(remote, &over_bus);
  INFO(FormatConformanceTable(over_bus, true));
  CHECK(ok);
  ConformanceOptions here;
  here.node_id = 5;
  CHECK(RunConformance(here, &local));
  // Same checks with the same figures, plus the link's own check.
  REQUIRE(over_bus.size() == local.size() + 1);
  for (size_t i = 0; i < local.size(); ++i) {
    INFO(local[i].group + " / " + local[i].name);
    CHECK(over_bus[i].name == local[i].name);
    CHECK(over_bus[i].pass == local[i].pass);
    CHECK(over_bus[i].detail == local[i].detail);
  }
  CHECK(over_bus.back().group == "link");
  CHECK(over_bus.back().pass);
  CHECK(link.fd_frames_received() > 0);
  CHECK(node.server.power_cycles() >= 7);
}

namespace {
// The in-process node seen as a node without the bench (as a real drive would be): the plant the
// tester sets does not reach it and the suite must not rely on it.
class NoBenchLink final : public NodeLink {
 public:
  NoBenchLink(uint8_t node_id, bool claims_bench)
      : local_(node_id, Sgd7sConfig{}), claims_bench_(claims_bench) {}
  canopen::FrameSink& tester() noexcept override { return local_.tester(); }
  void PowerCycle() override { local_.PowerCycle(); }
  bool Step(uint32_t us, uint16_t count, const PlantSample&,
            std::vector<canopen::Frame>* rx) override {
    return local_.Step(us, count, PlantSample{}, rx);  // motor at rest whatever the tester says
  }
  const std::string& error() const noexcept override { return local_.error(); }
  uint64_t steps() const noexcept override { return local_.steps(); }
  bool has_bench() const noexcept override { return claims_bench_; }
  std::string description() const override { return "no-bench"; }

 private:
  LocalNodeLink local_;
  bool claims_bench_;
};
}  // namespace

TEST_CASE("a node without the bench: plant and 0x2F00 checks reported not run, the rest pass",
          "[link]") {
  NoBenchLink link(4, false);
  ConformanceOptions opt;
  opt.node_id = 4;
  opt.link = &link;
  std::vector<ConformanceCheck> checks;
  const bool ok = RunConformance(opt, &checks);
  const std::string table = FormatConformanceTable(checks);
  INFO(table);
  CHECK(ok);
  int not_run = 0, failed = 0;
  for (const auto& c : checks) {
    not_run += c.not_run;
    failed += !c.pass && !c.not_run;
    if (c.not_run) {
      CHECK_FALSE(c.pass);
      CHECK(c.detail.rfind("not run: needs", 0) == 0);
    }
  }
  CHECK(failed == 0);
  CHECK(not_run == 8);  // 402: 13, 14, no-reset, 15 (0x2F00); fault: overspeed x2, I2t x2
  CHECK(table.find("not run (they need the bench") != std::string::npos);
  CHECK(table.find(" n/r ") != std::string::npos);
  // The same node claiming the bench: the checks that need the plant run, and fail.
  NoBenchLink liar(4, true);
  opt.link = &liar;
  CHECK_FALSE(RunConformance(opt, &checks));
  int failed_with_bench = 0;
  bool overspeed_failed = false;
  for (const auto& c : checks) {
    CHECK_FALSE(c.not_run);
    failed_with_bench += !c.pass;
    if (c.name.rfind("overspeed -> EMCY", 0) == 0) overspeed_failed = !c.pass;
  }
  CHECK(overspeed_failed);
  CHECK(failed_with_bench >= 1);
}

TEST_CASE("node load: J w' = tau - b w - c sign(w) against the closed form, stiction",
          "[link][load]") {
  NodeLoad l;
  l.enabled = true;
  l.inertia_kgm2 = 0.006;
  l.coulomb_Nm = 0.04;
  l.viscous_Nms_per_rad = 0.01;
  const double tau = 0.5, dt = 500e-6;
  for (int i = 0; i < 2000; ++i) l.Step(tau, dt);  // 1 s
  // w(t) = (tau - c)/b (1 - exp(-b t / J)); theta = integral.
  const double a = (tau - l.coulomb_Nm) / l.viscous_Nms_per_rad, k = l.viscous_Nms_per_rad / 0.006;
  const double w = a * (1 - std::exp(-k * 1.0)), th = a * (1.0 - (1 - std::exp(-k * 1.0)) / k);
  CHECK(l.velocity_rad_per_s == Approx(w).epsilon(2e-3));
  CHECK(l.angle_rad == Approx(th).epsilon(2e-3));
  // Below the Coulomb torque a resting load stays; a moving one is stopped by friction.
  NodeLoad s = l;
  s.velocity_rad_per_s = 0;
  const double th0 = s.angle_rad;
  for (int i = 0; i < 100; ++i) s.Step(0.03, dt);
  CHECK(s.velocity_rad_per_s == 0);
  CHECK(s.angle_rad == th0);
  for (int i = 0; i < 200000 && l.velocity_rad_per_s != 0; ++i) l.Step(0.0, dt);
  CHECK(l.velocity_rad_per_s == 0);
}

TEST_CASE("rapr node --clock wall --load: CST moves the load, CSV regulates its speed",
          "[link][load]") {
  bus::InProcessHub hub;
  cli::BusEndpoint nep("inproc:load", "node", &hub);
  cli::BusEndpoint tep("inproc:load", "tester", &hub);
  Sgd7sConfig cfg;
  cfg.pdo_profile = PdoProfile::kClassic;
  NodeServer server(5, cfg, nep.io());
  server.load.enabled = true;
  server.load.inertia_kgm2 = 0.0051 + 0.0245 / (2.1176 * 2.1176);  // rotor + joint side / N^2
  server.load.coulomb_Nm = 0.08 / 2.1176;
  server.load.viscous_Nms_per_rad = 0.02 / (2.1176 * 2.1176);
  drives::FrameIo t = tep.io();
  auto send = [&](uint16_t id, std::initializer_list<uint8_t> d) {
    canopen::Frame f;
    f.can_id = id;
    f.len = static_cast<uint8_t>(d.size());
    std::copy(d.begin(), d.end(), f.data);
    t.out->Send(f);
    t.flush();
  };
  auto cycles = [&](int n) {
    for (int i = 0; i < n; ++i) REQUIRE(server.RunCycle(500));
  };
  cycles(1);
  send(0x605, {0x2F, 0x60, 0x60, 0, 10, 0, 0, 0});  // 0x6060 = 10 (CST)
  send(0x000, {0x01, 5});                           // NMT start
  cycles(2);
  for (uint16_t cw : {0x06, 0x07, 0x0F}) {
    send(0x205, {static_cast<uint8_t>(cw), 0, 0, 0});
    send(0x080, {});
    cycles(1);
  }
  REQUIRE(server.node().state() == cia402::State::kOperationEnabled);
  // CST: 200 per mille of 5 N m = 1 N m for 0.2 s accelerates the load.
  send(0x205, {0x0F, 0, 200, 0});
  for (int i = 0; i < 400; ++i) {
    send(0x080, {});
    cycles(1);
  }
  const double J = server.load.inertia_kgm2, c = server.load.coulomb_Nm,
               b = server.load.viscous_Nms_per_rad;
  const double w_cst = server.load.velocity_rad_per_s;
  // w(0.2 s) = (tau - c)/b (1 - exp(-b t / J)); the drive's 250 us torque lag and the RPDO's one
  // cycle cost < 0.5 %.
  CHECK(w_cst == Approx((1.0 - c) / b * (1 - std::exp(-b * 0.2 / J))).epsilon(0.01));
  CHECK(server.load.angle_rad > 0.5 * w_cst * 0.2 * 0.9);
  // CSV at 3 rad/s (motor side): the drive's velocity loop regulates the load to it.
  send(0x605, {0x2F, 0x60, 0x60, 0, 9, 0, 0, 0});
  const int32_t v = static_cast<int32_t>(std::lround(3.0 * (1 << 20) / (2 * M_PI)));
  send(0x405, {0x0F, 0, static_cast<uint8_t>(v), static_cast<uint8_t>(v >> 8),
               static_cast<uint8_t>(v >> 16), static_cast<uint8_t>(v >> 24)});
  for (int i = 0; i < 2000; ++i) {
    send(0x080, {});
    cycles(1);
  }
  CHECK(server.load.velocity_rad_per_s == Approx(3.0).epsilon(0.02));
  // The encoder reports the load: 0x606C in the TPDO-free way, over the plant sample.
  CHECK(server.plant.motor_velocity_rad_per_s == server.load.velocity_rad_per_s);
}
