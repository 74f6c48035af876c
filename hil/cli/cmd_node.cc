// `rapr node --bus SPEC --node N`: one emulated SGD7S drive (drives/sgd7s) on a real transport, for
// `rapr conform --bus` in another process (or any CANopen master). Clocks:
//   lockstep (default): time advances only by the step markers of a tester (drives/tools/
//     step_marker.h, COB-ID 0x7E8): deterministic, also under QEMU TCG; the marker also carries the
//     simulated plant (motor angle/velocity) and the bench's power switch -- test-only, not
//     CANopen.
//   wall: Process(cycle_us) every cycle_us on absolute CLOCK_MONOTONIC deadlines; plant at rest, or
//     with --load ROBOT_FILE a motor shaft carrying joint --joint's inertia and friction from the
//     robot file (drives/tools/node_load.h): CST accelerates it, CSV/CSP regulate it.
// Ends on SIGINT/SIGTERM or a marker with the exit flag (exit 0), or a bus error (exit 3).
#include <signal.h>
#include <time.h>

#include <atomic>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "drives/tools/node_server.h"
#include "hil/bus/transport.h"
#include "hil/cli/bus_frame_io.h"
#include "hil/cli/command_registry.h"
#include "plugin/robot/robot_description.h"
#include "plugin/tick/drive_config.h"

namespace rapr::cli {
namespace {

volatile sig_atomic_t g_node_stop = 0;
void OnNodeSignal(int) { g_node_stop = 1; }

struct NodeArgs {
  std::string bus;
  int node = 1;
  int cycle_us = 500;
  std::string clock = "lockstep";
  std::string load;  ///< robot file ("" = no load)
  int joint = 0;     ///< 1..9 (0: the node-ID when <= 9, else 1)
  std::string pdo_profile = "fd";
};

int RunNode(const NodeArgs& a) {
  const std::string& spec = a.bus;
  const int node_id = a.node, cycle_us = a.cycle_us;
  const std::string& clock = a.clock;
  drives::Sgd7sConfig config;
  drives::ParsePdoProfile(a.pdo_profile.c_str(), &config.pdo_profile);
  drives::NodeLoad load;
  std::string load_desc;
  if (!a.load.empty()) {
    if (clock != "wall")
      throw Exit{kExitBadInput,
                 "node: --load needs --clock wall (lockstep markers carry the tester's plant)"};
    robot::RobotDescription d;
    try {
      d = robot::LoadRobotDescription(a.load);
    } catch (const std::exception& e) {
      throw Exit{kExitBadInput, std::string("node: --load: ") + e.what()};
    }
    const int j = (a.joint > 0 ? a.joint : (node_id <= 9 ? node_id : 1)) - 1;
    const int leg = j / 3, k = j % 3;
    const double N = d.actuation.belt_ratio;
    const robot::FrictionDescription fr = robot::JointFriction(d, leg, k);
    const double J_joint =
        d.actuation.joint_side_inertia_kgm2 + d.links.crank_inertia_about_axis_kgm2[k];
    load.enabled = true;
    load.inertia_kgm2 = J_joint / (N * N);
    load.coulomb_Nm = fr.coulomb_Nm / N;
    load.viscous_Nms_per_rad = fr.viscous_Nms_per_rad / (N * N);
    config = tick::CanopenConfigFor(d, static_cast<uint32_t>(cycle_us)).drive;
    drives::ParsePdoProfile(a.pdo_profile.c_str(), &config.pdo_profile);
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  ", load: joint %d of %s (motor side J %.5g kg m^2, Coulomb %.4g N m, viscous "
                  "%.4g N m s/rad)",
                  j + 1, a.load.c_str(), load.inertia_kgm2, load.coulomb_Nm,
                  load.viscous_Nms_per_rad);
    load_desc = buf;
  }
  bus::BusSpec parsed;
  try {
    parsed = bus::ParseBusSpec(spec);
  } catch (const bus::BusError& e) {
    throw Exit{kExitBadInput, std::string("node: --bus: ") + e.what()};
  }
  if (parsed.kind == bus::BusSpec::Kind::kInProcess)
    throw Exit{kExitBadInput, "node: --bus '" + spec +
                                  "': an in-process bus exists only inside one process; use "
                                  "socketcan:<if> or dds:<bus> (or `rapr conform --bus inproc:x`, "
                                  "which runs the node in a thread)"};
  std::unique_ptr<BusEndpoint> ep;
  try {
    ep = std::make_unique<BusEndpoint>(spec, "node" + std::to_string(node_id), nullptr);
  } catch (const bus::BusError& e) {
    throw Exit{kExitInternal, std::string("node: ") + e.what()};
  }
  const std::string desc = bus::ToString(ep->spec());
  drives::NodeServer server(static_cast<uint8_t>(node_id), config, ep->io());
  server.load = load;
  struct sigaction sa = {};
  sa.sa_handler = OnNodeSignal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::fprintf(stderr, "rapr node: SGD7S node %d on %s, %s clock%s, PDO profile %s%s, ready\n",
               node_id, desc.c_str(), clock.c_str(),
               clock == "lockstep" ? " (steps from tester markers, COB-ID 0x7E8)" : "",
               drives::PdoProfileName(config.pdo_profile), load_desc.c_str());
  bool ok = true;
  if (clock == "lockstep") {
    while (!g_node_stop && (ok = server.WaitAndPoll(100'000'000))) {
    }
  } else {
    timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
    while (!g_node_stop) {
      next.tv_nsec += static_cast<long>(cycle_us) * 1000;
      while (next.tv_nsec >= 1'000'000'000) {
        next.tv_nsec -= 1'000'000'000;
        ++next.tv_sec;
      }
      // Frames are handled as they come (a drive answers within microseconds), cycles on the clock.
      for (;;) {
        timespec now;
        clock_gettime(CLOCK_MONOTONIC, &now);
        const int64_t left_ns =
            (next.tv_sec - now.tv_sec) * 1'000'000'000LL + (next.tv_nsec - now.tv_nsec);
        if (left_ns <= 0 || g_node_stop) break;
        if (!(ok = server.WaitAndPoll(left_ns))) break;
      }
      if (!ok || !(ok = server.RunCycle(static_cast<uint32_t>(cycle_us)))) break;
    }
  }
  const bool failed = *server.error() != '\0';
  std::fprintf(stderr,
               "rapr node: node %d stopped: %llu frames received, %llu markers, %llu cycles, %llu "
               "power cycles%s%s\n",
               node_id, static_cast<unsigned long long>(server.frames_received()),
               static_cast<unsigned long long>(server.markers()),
               static_cast<unsigned long long>(server.steps()),
               static_cast<unsigned long long>(server.power_cycles()), failed ? "; error: " : "",
               failed ? server.error() : "");
  if (failed) throw Exit{kExitInternal, std::string("node: ") + desc + ": " + server.error()};
  return kExitOk;
}

CommandRegistrar reg_node(71, [](CLI::App& app, int* exit_code) {
  auto* cmd = app.add_subcommand(
      "node", "Run one emulated SGD7S CANopen node on a bus (for `rapr conform --bus`)");
  auto o = std::make_shared<NodeArgs>();
  cmd->add_option("--bus", o->bus, "Bus: socketcan:<if> or dds:<bus>[?domain=..]")->required();
  cmd->add_option("--node", o->node, "Node-ID (1..127)")->check(CLI::Range(1, 127));
  cmd->add_option("--cycle-us", o->cycle_us, "Cycle of the wall clock, us (10..100000)")
      ->check(CLI::Range(10, 100000));
  cmd->add_option("--clock", o->clock,
                  "lockstep: time from the tester's step markers (default); wall: cycle-us by "
                  "the monotonic clock")
      ->check(CLI::IsMember({"lockstep", "wall"}));
  cmd->add_option("--load", o->load,
                  "Wall clock: a load on the motor shaft, the inertia and friction of joint "
                  "--joint from this robot file (e.g. scenes/robot/rapr9.yaml)");
  cmd->add_option("--joint", o->joint, "Joint 1..9 of --load (default: the node-ID)")
      ->check(CLI::Range(1, 9));
  cmd->add_option("--pdo-profile", o->pdo_profile,
                  "Default PDO maps: fd (CAN FD, default) or classic (every PDO <= 8 bytes)")
      ->check(CLI::IsMember({"fd", "classic"}));
  cmd->callback([=]() { *exit_code = RunNode(*o); });
});

}  // namespace
}  // namespace rapr::cli
