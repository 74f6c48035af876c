// `rapr plant`, `rapr controller`: the HIL loop split into two processes over real buses;
// `rapr split pair` (both in one process over in-process buses), `rapr split compare` (logs vs the
// in-process run) and `rapr bench realtime` (hil/split).
// Exit codes: 0 ok, 1 failed, 2 bad input, 3 environment (bus, peer never appeared), 4 peer lost
// (safe stop done and logged).
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <thread>

#include "hil/bus/bus_config.h"
#include "hil/cli/cmd_bench_options.h"
#include "hil/cli/command_registry.h"
#include "hil/split/external_plant.h"
#include "hil/split/log_compare.h"
#include "hil/split/reference_run.h"
#include "hil/split/split_run.h"
#include "hil/time/realtime.h"

namespace rapr::cli {
namespace {

struct SplitArgs {
  std::vector<std::string> buses;
  std::string bus_config;
  std::string scenario, out;
  int peer_timeout_ms = 1000, start_timeout_ms = 30000, loss_cycles = 20;
  long long die_at_tick = -1;
  bool realtime = false, quiet = false;
  // `rapr plant` for an external master.
  std::string clock = "lockstep", physics_start = "all-enabled", pdo_profile = "fd";
};

void AddSplitOptions(CLI::App* sub, SplitArgs* a) {
  sub->add_option("scenario", a->scenario, "Scenario file (scenes/scenarios/*.yaml)")->required();
  sub->add_option(
         "--bus", a->buses,
         "Bus spec, repeatable: one per bus, nodes split evenly (default: dds:leg0 dds:leg1 "
         "dds:leg2); socketcan:vcan0, dds:leg0?domain=3&partition=X, inproc:leg0")
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  sub->add_option("--buses", a->bus_config,
                  "Bus configuration file (scenes/buses/*.yaml) instead of --bus specs; its nodes "
                  "must be 1..9 split evenly in order over the buses");
  sub->add_option("--out", a->out, "Output folder (default runs/split-<scenario name>)");
  sub->add_option("--peer-timeout-ms", a->peer_timeout_ms,
                  "Lockstep: wall-clock wait for the peer's cycle before it is declared lost; "
                  "--clock sync: no SYNC for this long after the physics started = master lost")
      ->capture_default_str();
  sub->add_option("--start-timeout-ms", a->start_timeout_ms,
                  "Wait for the peer to appear (--clock sync|wall: for the physics to start)")
      ->capture_default_str();
  sub->add_option("--loss-cycles", a->loss_cycles,
                  "Cycles run (and logged) after a peer loss; real time: cycles without feedback "
                  "that make a loss")
      ->capture_default_str();
  sub->add_option("--die-at-tick", a->die_at_tick, "Test hook: SIGKILL this process at that tick");
  sub->add_flag("--realtime", a->realtime,
                "2 kHz absolute deadlines (controller paces, plant follows SYNC), SCHED_FIFO and "
                "mlockall when permitted; prints jitter and latency figures");
  sub->add_flag("--quiet", a->quiet, "No progress lines");
}

split::SplitOptions ToOptions(const SplitArgs& a) {
  split::SplitOptions o;
  o.buses =
      a.buses.empty() ? std::vector<std::string>{"dds:leg0", "dds:leg1", "dds:leg2"} : a.buses;
  if (!a.bus_config.empty()) {
    if (!a.buses.empty()) throw Exit{kExitBadInput, "give --bus specs or --buses FILE, not both"};
    bus::BusConfig c;
    try {
      c = bus::LoadBusConfig(a.bus_config);
    } catch (const bus::BusConfigError& e) {
      throw Exit{kExitBadInput, e.what()};
    }
    size_t total = 0;
    for (const auto& b : c.buses) total += b.topology.nodes.size();
    if (total != 9 || !c.EvenlySplitInOrder())
      throw Exit{kExitBadInput, a.bus_config +
                                    ": the split processes need nodes 1..9 split evenly in order "
                                    "over 1, 3 or 9 buses"};
    o.buses.clear();
    for (const auto& b : c.buses) o.buses.push_back(b.Spec());
  }
  o.scenario_file = a.scenario;
  o.source_dir = SourceDir();
  o.out_dir = a.out.empty() ? "runs/split" : a.out;
  o.peer_timeout_ms = a.peer_timeout_ms;
  o.start_timeout_ms = a.start_timeout_ms;
  o.loss_cycles = a.loss_cycles;
  o.die_at_tick = a.die_at_tick;
  o.realtime = a.realtime;
  o.quiet = a.quiet;
  return o;
}

int Report(const split::SplitResult& r) {
  if (r.rt.used) std::cout << r.rt.Format();
  (r.exit_code == 0 ? std::cout : std::cerr) << r.message << "\n";
  if (!r.log_path.empty()) std::cout << "log: " << r.log_path << "\n";
  return r.exit_code;
}

CommandRegistrar reg(60, [](CLI::App& app, int* exit_code) {
  auto pa = std::make_shared<SplitArgs>();
  auto* plant = app.add_subcommand(
      "plant",
      "Split HIL: MuJoCo + nine emulated drives on the buses; waits for our controller "
      "(--clock lockstep) or serves any CANopen master (--clock sync|wall)");
  AddSplitOptions(plant, pa.get());
  plant
      ->add_option("--clock", pa->clock,
                   "lockstep: our `rapr controller` (cycle markers 0x7F0/0x7F1, default); sync: "
                   "any CANopen master, the physics steps once per SYNC (deterministic); wall: any "
                   "master, 2 kHz real time, the drives' own SYNC-loss and RPDO timeouts")
      ->check(CLI::IsMember({"lockstep", "sync", "wall"}))
      ->capture_default_str();
  plant
      ->add_option("--physics-start", pa->physics_start,
                   "sync/wall: when the physics starts (until then frozen, the encoders read the "
                   "initial pose): all-enabled (every drive in Operation enabled), any-enabled, "
                   "immediate")
      ->check(CLI::IsMember({"all-enabled", "any-enabled", "immediate"}))
      ->capture_default_str();
  plant
      ->add_option("--pdo-profile", pa->pdo_profile,
                   "sync/wall: the drives' default PDO maps: fd (CAN FD, 16/12-byte PDOs) or "
                   "classic (every PDO <= 8 bytes)")
      ->check(CLI::IsMember({"fd", "classic"}))
      ->capture_default_str();
  plant->callback([=]() {
    if (pa->clock == "lockstep") {
      if (pa->pdo_profile != "fd" || pa->physics_start != "all-enabled")
        throw Exit{kExitBadInput,
                   "plant: --pdo-profile and --physics-start are for --clock sync|wall (an "
                   "external master); the lockstep plant serves `rapr controller`"};
      *exit_code = Report(split::RunPlant(ToOptions(*pa)));
      return;
    }
    if (pa->realtime)
      throw Exit{kExitBadInput, "plant: --realtime is for --clock lockstep; use --clock wall"};
    split::ExternalPlantOptions eo;
    eo.split = ToOptions(*pa);
    eo.clock = pa->clock == "sync" ? split::ExternalClock::kSync : split::ExternalClock::kWall;
    eo.start = pa->physics_start == "immediate"     ? split::PhysicsStart::kImmediate
               : pa->physics_start == "any-enabled" ? split::PhysicsStart::kAnyEnabled
                                                    : split::PhysicsStart::kAllEnabled;
    drives::ParsePdoProfile(pa->pdo_profile.c_str(), &eo.pdo_profile);
    split::ExternalPlantResult r = split::RunExternalPlant(eo);
    if (!r.commands_path.empty()) std::cout << "commands: " << r.commands_path << "\n";
    *exit_code = Report(r.split);
  });

  auto ca = std::make_shared<SplitArgs>();
  auto* ctl = app.add_subcommand(
      "controller",
      "Split HIL: CANopen master + controller on the buses; boots the drives, runs the scenario");
  AddSplitOptions(ctl, ca.get());
  ctl->callback([=]() { *exit_code = Report(split::RunController(ToOptions(*ca))); });

  auto* sp = app.add_subcommand("split", "Split-HIL helpers");
  sp->require_subcommand(1);
  auto ia = std::make_shared<SplitArgs>();
  auto* pair =
      sp->add_subcommand("pair", "Plant and controller as two threads over in-process buses");
  AddSplitOptions(pair, ia.get());
  pair->callback([=]() {
    SplitArgs a = *ia;
    if (a.buses.empty()) a.buses = {"inproc:leg0", "inproc:leg1", "inproc:leg2"};
    *exit_code = Report(split::RunInProcessPair(ToOptions(a)));
  });
  auto rs = std::make_shared<std::string>();
  auto ro = std::make_shared<std::string>("runs/split-reference");
  auto* refc =
      sp->add_subcommand("reference",
                         "The in-process run of the scenario (rapr run's loop) logged with every "
                         "column at exact precision: what the split logs are compared with");
  refc->add_option("scenario", *rs, "Scenario file")->required();
  refc->add_option("--out", *ro, "Output folder")->capture_default_str();
  refc->callback([=]() {
    std::string err = split::RunInProcessReference(*rs, SourceDir(), *ro);
    if (!err.empty()) throw Exit{kExitBadInput, "split reference: " + err};
    std::cout << "reference: " << *ro << "/log.csv (every column, exact)\n";
    *exit_code = kExitOk;
  });
  struct ReplayArgs {
    std::string scenario, commands, out = "runs/split-replay", profile = "fd";
  };
  auto ra = std::make_shared<ReplayArgs>();
  auto* rep = sp->add_subcommand(
      "replay",
      "Replay the commands.csv of an external-master `rapr plant --clock sync` run through the "
      "in-process path (our master, MemoryBus, the same drives and plant): OUT/plant.csv");
  rep->add_option("scenario", ra->scenario, "Scenario file of the run")->required();
  rep->add_option("commands", ra->commands, "commands.csv of the run")->required();
  rep->add_option("--out", ra->out, "Output folder")->capture_default_str();
  rep->add_option("--pdo-profile", ra->profile, "The drives' default PDO maps (fd, classic)")
      ->check(CLI::IsMember({"fd", "classic"}))
      ->capture_default_str();
  rep->callback([=]() {
    drives::PdoProfile p = drives::PdoProfile::kFd;
    drives::ParsePdoProfile(ra->profile.c_str(), &p);
    uint64_t ticks = 0;
    const std::string err =
        split::RunCommandReplay(ra->scenario, SourceDir(), ra->commands, ra->out, p, &ticks);
    if (!err.empty()) throw Exit{kExitBadInput, "split replay: " + err};
    std::cout << "replay: " << ticks << " ticks, " << ra->out << "/plant.csv (exact)\n";
    *exit_code = kExitOk;
  });
  auto ref = std::make_shared<std::string>();
  auto cand = std::make_shared<std::vector<std::string>>();
  auto tol = std::make_shared<double>(1e-9);
  auto prefix = std::make_shared<bool>(false);
  auto* cmp =
      sp->add_subcommand("compare", "Compare split logs with an in-process log, column by column");
  cmp->add_option("reference", *ref,
                  "Reference log (rapr run's log.csv[.zst] or its run folder, the reference run's)")
      ->required();
  cmp->add_option("candidates", *cand, "plant.csv / controller.csv (or any log)")->required();
  cmp->add_option("--tolerance", *tol,
                  "Largest |difference| accepted (0: bitwise; compact logs are rounded to 4-9 "
                  "digits, exact ones round-trip)")
      ->capture_default_str();
  cmp->add_flag("--prefix", *prefix, "The candidate may stop early (a vanished peer)");
  cmp->callback([=]() {
    int rc = kExitOk;
    for (const auto& c : *cand) {
      split::LogComparison r = split::CompareLogs(*ref, c, *tol, !*prefix);
      std::printf("%s: %zu rows x %zu shared columns, max |diff| %.3g%s%s  %s\n", c.c_str(), r.rows,
                  r.columns, r.max_abs_diff, r.worst.empty() ? "" : "; worst ", r.worst.c_str(),
                  r.ok ? "OK" : "DIFFERENT");
      if (!r.error.empty()) std::fprintf(stderr, "compare: %s\n", r.error.c_str());
      if (!r.ok) rc = r.error.empty() ? kExitFailed : kExitBadInput;
    }
    *exit_code = rc;
  });
});

// `rapr bench realtime`: the pacing loop alone (baseline), then the split pair in real time over
// in-process buses (the plant in a second thread, SYNC-driven); each without and with the CPU
// latency request of 0 us that --realtime makes (time::SetCpuLatencyQos), same run.
BenchRegistrar bench(
    "realtime",
    "2 kHz absolute-deadline pacing: jitter, misses, SYNC -> last feedback (this machine)",
    [](int scale) {
      const int cycles = 4000 * (scale > 0 ? scale : 1);
      // The runs below without and with the request (time::SetCpuLatencyQosOfRuns); the
      // environment variable it sets is restored afterwards.
      const char* env = std::getenv("RAPR_CPU_LATENCY_QOS");
      const std::string env_before = env ? env : "";
      auto empty_loop = [&](bool on) {
        time::SetCpuLatencyQosOfRuns(on);
        time::RtReport base;
        time::EnterRealtime(&base);
        base.wake_late_ns.Reserve(cycles);
        base.period_ns.Reserve(cycles);
        time::Pacer p(500'000);
        int64_t last = 0;
        for (int i = 0; i < cycles; ++i) {
          int64_t late = p.WaitNext();
          int64_t now = time::MonotonicNs();
          base.wake_late_ns.Add(late < 0 ? 0 : late);
          if (last) base.period_ns.Add(now - last);
          if (late > 500'000) ++base.deadline_misses;
          last = now;
          ++base.cycles;
        }
        std::cout << "== baseline: empty 2 kHz loop, " << cycles << " cycles, cpu latency request "
                  << (on ? "on" : "off") << " ==\n"
                  << base.Format();
        return base;
      };
      auto pair = [&](bool on) {
        time::SetCpuLatencyQosOfRuns(on);
        split::SplitOptions o;
        o.scenario_file = SourceDir() + "/tests/split/split_short.yaml";
        o.source_dir = SourceDir();
        o.out_dir = "runs/bench-realtime";
        o.realtime = true;
        o.quiet = true;
        split::SplitResult r = split::RunInProcessPair(o);
        std::cout << "\n== split pair over in-process buses (plant thread SYNC-driven), "
                  << o.scenario_file << ", cpu latency request " << (on ? "on" : "off") << " ==\n"
                  << r.rt.Format() << r.message << "\n";
        return r;
      };
      const time::RtReport base_off = empty_loop(false), base_on = empty_loop(true);
      const split::SplitResult r_off = pair(false), r = pair(true);
      std::printf("\n== summary (deadline miss = wake-up later than one period) ==\n");
      std::printf("  %-44s %10s %10s %10s\n", "", "misses", "wake p99", "SYNC->fb p50");
      auto line = [&](const char* what, const time::RtReport& R) {
        std::printf("  %-44s %8.3f %% %7.1f us %9.1f us\n", what, R.miss_percent(),
                    R.wake_late_ns.Percentile(0.99) * 1e-3,
                    R.sync_to_feedback_ns.size() ? R.sync_to_feedback_ns.Percentile(0.5) * 1e-3
                                                 : 0.0);
      };
      line("empty loop, cpu latency request off", base_off);
      line("empty loop, cpu latency request on", base_on);
      line("in-process split pair, request off", r_off.rt);
      line("in-process split pair, request on", r.rt);
      const double b99 = static_cast<double>(base_on.wake_late_ns.Percentile(0.99));
      if (b99 > 0)
        std::printf("wake-up lateness p99, HIL loop / empty loop (request on): %.2fx\n",
                    static_cast<double>(r.rt.wake_late_ns.Percentile(0.99)) / b99);
      int rc = r.exit_code == 0 && r_off.exit_code == 0 ? 0 : 1;
      if (GetBenchOptions().dds)  // two processes, DDS
        rc = std::max(rc, BenchRealtimeDds(scale, r.rt.sync_to_feedback_ns.Percentile(0.5)));
      if (env)
        setenv("RAPR_CPU_LATENCY_QOS", env_before.c_str(), 1);
      else
        unsetenv("RAPR_CPU_LATENCY_QOS");
      return rc;
    });

}  // namespace
}  // namespace rapr::cli
