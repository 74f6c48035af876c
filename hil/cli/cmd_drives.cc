// `rapr eds`: the CiA 306 EDS of the emulated SGD7S drive, from its object dictionary.
// `rapr conform`: the CiA 301/402 conformance suite against an emulated node over the bus
// interface. `rapr bench drives`: cycle cost of the master + nine drives over the in-memory bus.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <new>
#include <thread>
#include <vector>

#include "drives/canopen_drive_system.h"
#include "drives/tools/conformance.h"
#include "drives/tools/eds.h"
#include "drives/tools/marker_link.h"
#include "drives/tools/node_server.h"
#include "drives/tools/wall_link.h"
#include "hil/bus/transport.h"
#include "hil/cli/bus_frame_io.h"
#include "hil/cli/command_registry.h"
#include "plugin/tick/drive_config.h"

// Allocation counter for `rapr bench drives`: a weak replacement of the global operator new, so a
// stronger one elsewhere in `rapr` wins without a link error (the bench then says it cannot count).
namespace {
std::atomic<uint64_t> g_drives_bench_news{0};
}
__attribute__((weak)) void* operator new(std::size_t n) {
  g_drives_bench_news.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
__attribute__((weak)) void* operator new[](std::size_t n) {
  g_drives_bench_news.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
__attribute__((weak)) void operator delete(void* p) noexcept { std::free(p); }
__attribute__((weak)) void operator delete[](void* p) noexcept { std::free(p); }
__attribute__((weak)) void operator delete(void* p, std::size_t) noexcept { std::free(p); }
__attribute__((weak)) void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace rapr::cli {
namespace {

uint32_t ParseHex(const std::string& s, const char* what) {
  char* end = nullptr;
  unsigned long v = std::strtoul(s.c_str(), &end, 0);
  if (s.empty() || *end != 0 || v > 0xFFFFFFFFul)
    throw Exit{kExitBadInput,
               std::string("conform: ") + what + " '" + s + "' is not a 32-bit number"};
  return static_cast<uint32_t>(v);
}

CommandRegistrar reg_drives(70, [](CLI::App& app, int* exit_code) {
  auto* eds = app.add_subcommand("eds", "Write the CiA 306 EDS of the emulated SGD7S drive");
  auto out = std::make_shared<std::string>();
  eds->add_option("-o,--output", *out, "Output file (default: stdout)");
  auto profile = std::make_shared<std::string>("fd");
  eds->add_option("--pdo-profile", *profile,
                  "fd (default, drives/sgd7s-emulated.eds) or classic "
                  "(drives/sgd7s-emulated-classic.eds)")
      ->check(CLI::IsMember({"fd", "classic"}));
  eds->callback([=]() {
    rapr::drives::PdoProfile p = rapr::drives::PdoProfile::kFd;
    rapr::drives::ParsePdoProfile(profile->c_str(), &p);
    std::string text = rapr::drives::Sgd7sEds(p);
    if (out->empty()) {
      std::cout << text;
    } else {
      std::ofstream f(*out, std::ios::binary);
      if (!f) throw Exit{kExitBadInput, "eds: cannot write '" + *out + "'"};
      f << text;
      if (!f.flush()) throw Exit{kExitInternal, "eds: write to '" + *out + "' failed"};
    }
    *exit_code = kExitOk;
  });

  auto* conf = app.add_subcommand(
      "conform", "Run the CiA 301/402 conformance suite against an emulated SGD7S node");
  struct Opts {
    int node = 1;
    std::string vendor, product, revision;
    bool failures_only = false;
    std::string bus;
    int timeout_ms = 3000;
    bool stop_node = false;
    std::string clock = "lockstep";
  };
  auto o = std::make_shared<Opts>();
  conf->add_option("--node", o->node, "Node-ID of the node under test (1..127)")
      ->check(CLI::Range(1, 127));
  conf->add_option("--expect-vendor", o->vendor, "Expected 0x1018:1 (default 0x00000539)");
  conf->add_option("--expect-product", o->product, "Expected 0x1018:2 (default 0x02200301)");
  conf->add_option("--expect-revision", o->revision, "Expected 0x1018:3");
  conf->add_flag("--failures", o->failures_only, "Print only the failed checks");
  conf->add_option(
      "--bus", o->bus,
      "Test the node behind this bus (socketcan:<if>, dds:<bus>; it must answer step "
      "markers, e.g. `rapr node --bus SPEC --node N`); inproc:<name> runs that node in "
      "a second thread. Default: an emulated node in this process");
  conf->add_option("--timeout-ms", o->timeout_ms,
                   "With --bus: wall time the node has to answer one step (default 3000)")
      ->check(CLI::Range(10, 600000));
  conf->add_flag("--stop-node", o->stop_node,
                 "With --bus: ask the node process to exit at the end");
  conf->add_option("--clock", o->clock,
                   "With --bus: lockstep (default; the node answers step markers and carries the "
                   "bench's plant) or wall (any CANopen node, e.g. a real drive: wall-clock steps, "
                   "NMT reset as power cycle; checks needing the bench are reported not run)")
      ->check(CLI::IsMember({"lockstep", "wall"}));
  conf->callback([=]() {
    rapr::drives::ConformanceOptions opt;
    opt.node_id = static_cast<uint8_t>(o->node);
    if (!o->vendor.empty()) opt.expected.vendor_id = ParseHex(o->vendor, "--expect-vendor");
    if (!o->product.empty()) opt.expected.product_code = ParseHex(o->product, "--expect-product");
    if (!o->revision.empty()) opt.expected.revision = ParseHex(o->revision, "--expect-revision");
    std::vector<rapr::drives::ConformanceCheck> checks;
    if (o->bus.empty()) {
      bool ok = rapr::drives::RunConformance(opt, &checks);
      std::cout << rapr::drives::FormatConformanceTable(checks, o->failures_only);
      std::cout << (ok ? "conformance: PASS\n" : "conformance: FAIL\n");
      *exit_code = ok ? kExitOk : kExitFailed;
      return;
    }
    // Over a bus: the tester here, the node behind the transport (lockstep step markers).
    rapr::bus::InProcessHub hub;
    std::unique_ptr<BusEndpoint> tester, node_ep;
    try {
      rapr::bus::ParseBusSpec(o->bus);
    } catch (const rapr::bus::BusError& e) {
      throw Exit{kExitBadInput, std::string("conform: --bus: ") + e.what()};
    }
    try {
      tester = std::make_unique<BusEndpoint>(o->bus, "conform", &hub);
      if (tester->spec().kind == rapr::bus::BusSpec::Kind::kInProcess)
        node_ep = std::make_unique<BusEndpoint>(o->bus, "node", &hub);
    } catch (const rapr::bus::BusError& e) {
      throw Exit{kExitInternal, std::string("conform: ") + e.what()};
    }
    const bool wall = o->clock == "wall";
    std::atomic<bool> stop{false};
    std::thread node_thread;
    if (node_ep) {
      node_thread = std::thread([&] {
        rapr::drives::NodeServer server(opt.node_id, rapr::drives::Sgd7sConfig{}, node_ep->io());
        auto next = std::chrono::steady_clock::now();
        while (!stop.load()) {
          if (wall) {  // frames handled as they come, cycles on the clock
            next += std::chrono::microseconds(500);
            bool up = true;
            for (auto now = std::chrono::steady_clock::now(); up && now < next;
                 now = std::chrono::steady_clock::now())
              up = server.WaitAndPoll(
                  std::chrono::duration_cast<std::chrono::nanoseconds>(next - now).count());
            if (!up || !server.RunCycle(500)) break;
          } else if (!server.WaitAndPoll(20'000'000)) {
            break;
          }
        }
      });
    }
    uint64_t frames = 0, fd_frames = 0;
    bool ok = false;
    std::string desc;
    uint64_t steps = 0;
    if (wall) {
      rapr::drives::WallNodeLink link(tester->io(), opt.node_id);
      opt.link = &link;
      ok = rapr::drives::RunConformance(opt, &checks);
      frames = link.frames_received();
      fd_frames = link.fd_frames_received();
      desc = link.description();
      steps = link.steps();
    } else {
      rapr::drives::MarkerNodeLink::Options lo;
      lo.reply_timeout_ms = o->timeout_ms;
      rapr::drives::MarkerNodeLink link(tester->io(), opt.node_id, lo);
      opt.link = &link;
      ok = rapr::drives::RunConformance(opt, &checks);
      if (o->stop_node && link.error().empty()) link.StopNode();
      frames = link.frames_received();
      fd_frames = link.fd_frames_received();
      desc = link.description();
      steps = link.steps();
    }
    stop = true;
    if (node_thread.joinable()) node_thread.join();
    std::cout << rapr::drives::FormatConformanceTable(checks, o->failures_only);
    const auto& st = tester->transport().stats();
    std::cout << "bus: " << desc << ", node " << int(opt.node_id)
              << (node_ep ? " (in a second thread)" : " (another process)") << ", "
              << (wall ? "wall clock" : "lockstep") << ": " << steps << " steps, " << frames
              << " frames from the node (" << fd_frames << " CAN FD), " << st.tx_frames
              << " frames sent\n";
    std::cout << (ok ? "conformance: PASS\n" : "conformance: FAIL\n");
    *exit_code = ok ? kExitOk : kExitFailed;
  });
});

using Clock = std::chrono::steady_clock;

int BenchDrives(int scale) {
  using namespace rapr::drives;
  const int cycles = 20000 * scale;
  const robot::RobotDescription robot =
      robot::LoadRobotDescription(SourceDir() + "/scenes/robot/rapr9.yaml");
  CanopenDriveSystem sys(tick::CanopenConfigFor(robot, 500));
  if (!sys.booted()) {
    std::fprintf(stderr, "bench drives: boot failed: %s\n", sys.master().error());
    return kExitInternal;
  }
  // Can we count allocations in this binary?
  uint64_t n0 = g_drives_bench_news.load();
  auto* probe = new int(1);
  bool counting = g_drives_bench_news.load() == n0 + 1;
  delete probe;

  JointCommand cmd;
  PlantJointState plant;
  PlantJointTorque out;
  JointFeedback fb;
  auto tick = [&](int i) {
    for (int k = 0; k < kNumJoints; ++k) {
      cmd.torque_Nm[k] = 2.0 * std::sin(1e-3 * i + k);
      plant.position_rad[k] = 0.3 * std::sin(2e-4 * i + k);
      plant.velocity_rad_per_s[k] = 0.06 * std::cos(2e-4 * i + k);
    }
    sys.WriteCommand(cmd);
    sys.ProcessCycle(500, &out);
    sys.SampleFeedback(plant);
    sys.ReadFeedback(&fb);
  };
  for (int i = 0; i < 2000; ++i) tick(i);  // warm-up
  const uint64_t frames0 = sys.bus().frames_sent();
  const uint64_t bytes0 = sys.bus().bytes_sent();
  const uint64_t news0 = g_drives_bench_news.load();
  auto t0 = Clock::now();
  for (int i = 0; i < cycles; ++i) tick(i);
  auto t1 = Clock::now();
  const uint64_t news = g_drives_bench_news.load() - news0;
  const uint64_t frames = sys.bus().frames_sent() - frames0;
  const uint64_t bytes = sys.bus().bytes_sent() - bytes0;
  const double s = std::chrono::duration<double>(t1 - t0).count();
  const double us_per_cycle = 1e6 * s / cycles;
  const bool healthy = sys.master().state() == MasterState::kOperational && fb.all_fresh;

  // Baseline, same run: copy the same number of 72-byte frames (the bus's delivery minimum: one
  // memcpy into one receive queue per frame) with a bare memcpy.
  const int per_cycle = static_cast<int>((frames + cycles - 1) / cycles);
  std::vector<rapr::canopen::Frame> src(static_cast<size_t>(per_cycle)), dst(src.size());
  for (int i = 0; i < per_cycle; ++i) src[i].data[0] = static_cast<uint8_t>(i);
  uint64_t sink = 0;
  auto b0 = Clock::now();
  for (int c = 0; c < cycles; ++c) {
    src[0].data[1] = static_cast<uint8_t>(c);
    std::memcpy(dst.data(), src.data(), sizeof(rapr::canopen::Frame) * src.size());
    asm volatile("" : : "r"(dst.data()) : "memory");
    sink += dst[per_cycle - 1].data[0];
  }
  auto b1 = Clock::now();
  const double base_us = 1e6 * std::chrono::duration<double>(b1 - b0).count() / cycles;

  // Second baseline, same run: the same traffic through the in-memory bus alone (SYNC + 9 RPDOs
  // from the master port, one TPDO from each drive port, every port drained), no protocol work.
  double bus_us = 0;
  {
    rapr::canopen::MemoryBus bus(kNumJoints + 1, 512);
    rapr::canopen::Frame f, rx;
    f.len = 12;
    f.flags = rapr::canopen::kFlagFd;
    uint64_t got = 0;
    auto c0 = Clock::now();
    for (int c = 0; c < cycles; ++c) {
      f.can_id = 0x080;
      bus.port(0).Send(f);
      for (int k = 1; k <= kNumJoints; ++k) {
        f.can_id = 0x200u + k;
        bus.port(0).Send(f);
      }
      for (int k = 1; k <= kNumJoints; ++k) {
        while (bus.port(k).Receive(&rx)) ++got;
        f.can_id = 0x180u + k;
        bus.port(k).Send(f);
      }
      while (bus.port(0).Receive(&rx)) ++got;
    }
    auto c1 = Clock::now();
    bus_us = 1e6 * std::chrono::duration<double>(c1 - c0).count() / cycles;
    sink += got;
  }

  std::printf(
      "# master + 9 emulated SGD7S drives over the in-memory CAN FD bus, %d cycles of 500 us "
      "(lockstep, no pacing); this machine, shared and noisy\n",
      cycles);
  std::printf("  %-44s %10.3f us  (%s)\n", "cycle cost (Write+Process+Sample+Read)", us_per_cycle,
              healthy ? "all 9 drives operation enabled, all TPDOs fresh" : "NOT healthy");
  std::printf("  %-44s %10.2f frames (%.1f payload bytes)\n", "bus frames per cycle",
              static_cast<double>(frames) / cycles, static_cast<double>(bytes) / cycles);
  std::printf("  %-44s %10.0f frames/s\n", "frames/s processed (CPU throughput)", frames / s);
  std::printf("  %-44s %10.0f frames/s\n", "frames/s on the emulated bus at 2 kHz",
              frames / (cycles * 500e-6));
  std::printf("  %-44s %10.3f us  (%d frames x 72 B per cycle)\n",
              "baseline: bare memcpy of the frames", base_us, per_cycle);
  std::printf("  %-44s %10.1fx\n", "cycle cost / memcpy baseline",
              us_per_cycle / std::max(base_us, 1e-9));
  std::printf("  %-44s %10.3f us  (19 frames broadcast to 10 ports, drained)\n",
              "baseline: the same traffic on the bus alone", bus_us);
  std::printf("  %-44s %10.1fx\n", "cycle cost / bus-alone baseline",
              us_per_cycle / std::max(bus_us, 1e-9));
  std::printf("  %-44s %10.2f %%\n", "share of the 500 us period", 100.0 * us_per_cycle / 500.0);
  if (counting)
    std::printf("  %-44s %10.4f  (%llu operator new calls in %d cycles)\n", "allocations per cycle",
                static_cast<double>(news) / cycles, static_cast<unsigned long long>(news), cycles);
  else
    std::printf("  %-44s %10s  (operator new is replaced elsewhere in rapr; see tests/drives)\n",
                "allocations per cycle", "n/a");
  if (sink == 0xFFFFFFFFFFFFull) std::printf(" ");
  return healthy && (!counting || news == 0) ? kExitOk : kExitFailed;
}

BenchRegistrar bench_drives(
    "drives",
    "master + 9 emulated drives over the in-memory bus: us/cycle, frames/s, "
    "allocations/cycle vs a memcpy of the same frames",
    BenchDrives);

}  // namespace
}  // namespace rapr::cli
