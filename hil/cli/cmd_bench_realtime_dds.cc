// `rapr bench realtime --dds`: the split pair as two processes over Cyclone DDS (loopback), in real
// time: this process runs `rapr controller --realtime` (it paces 2 kHz), a child process runs
// `rapr plant --realtime` (SYNC-driven). Twice: with the machine as it is (its load average
// printed: this machine is shared) and with two busy-looping child processes added (loaded). The
// deadline-miss percentage is the controller's; its baseline is the empty 2 kHz loop of
// `rapr bench realtime` in the same run.
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "hil/cli/cmd_bench_options.h"
#include "hil/cli/command_registry.h"
#include "hil/split/split_run.h"
#include "hil/time/realtime.h"

namespace rapr::cli {
namespace {

std::string LoadAverage() {
  double l[3] = {0, 0, 0};
  if (getloadavg(l, 3) != 3) return "unknown";
  char b[64];
  std::snprintf(b, sizeof b, "%.2f %.2f %.2f", l[0], l[1], l[2]);
  return b;
}

pid_t Spawn(const std::vector<std::string>& args) {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  execv("/proc/self/exe", argv.data());
  _exit(127);
}

// A busy-looping child at normal priority (this process may already be SCHED_FIFO and mlocked:
// the child drops both), killed with its parent.
pid_t Burner() {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  sched_param sp{};
  sched_setscheduler(0, SCHED_OTHER, &sp);
  munlockall();
  for (volatile unsigned long i = 0;; i = i + 1) {
  }
}

}  // namespace

int BenchRealtimeDds(int scale, int64_t inproc_p50_ns) {
  if (!std::getenv("CYCLONEDDS_URI")) {
    const std::string xml = SourceDir() + "/hil/bus/cyclonedds-loopback.xml";
    if (std::filesystem::exists(xml)) setenv("CYCLONEDDS_URI", ("file://" + xml).c_str(), 1);
  }
  std::cout << "\n== split pair as two processes over Cyclone DDS (loopback), real time; "
               "CYCLONEDDS_URI "
            << (std::getenv("CYCLONEDDS_URI") ? std::getenv("CYCLONEDDS_URI") : "(unset)")
            << " ==\n";
  const std::string scenario = SourceDir() + "/scenes/scenarios/canopen_accel_2g.yaml";
  // The transport's levers, same run: "before" is one DDS sample (and one UDP datagram) per CAN
  // frame, as up to this change; "now" is the default, one sample per burst (a Send: a cycle's
  // frames on one bus); the third polls before it blocks (no wake-up on the path, a CPU busy).
  // Each without and with the CPU latency request of 0 us (time::SetCpuLatencyQos: idle vCPUs
  // poll instead of halting into the hypervisor), which `--realtime` makes by default; it is
  // system-wide, so "off" keeps every process here from making it (RAPR_CPU_LATENCY_QOS=0).
  struct Variant {
    const char* name;
    const char* spec_params;
    bool cpu_latency_qos;
  };
  const Variant variants[] = {
      {"before: one sample per frame, no write batching", "&framespersample=1&writebatch=0",
       false},
      {"one sample per burst, cpu latency request off", "", false},
      {"one sample per burst + polling (spinus=300), request off", "&spinus=300", false},
      {"one sample per burst, cpu latency request on (default)", "", true},
      {"one sample per burst + polling (spinus=300), request on", "&spinus=300", true}};
  constexpr int kVariants = static_cast<int>(sizeof variants / sizeof variants[0]);
  struct Row {
    std::string what;
    double miss_pct, p50_us, p99_us;
    bool ok;
  };
  std::vector<Row> rows;
  int worst = 0;
  for (int loaded = 0; loaded < 2; ++loaded)
    for (int rep = 0; rep < scale; ++rep)
      for (int v = 0; v < kVariants; ++v) {
        // The plant child and RunController make the request, or (off) neither does.
        time::SetCpuLatencyQosOfRuns(variants[v].cpu_latency_qos);
        // A partition of our own: other DDS users on this machine do not see our frames.
        const std::string part = "rtbench" + std::to_string(getpid()) + "_" +
                                 std::to_string(loaded) + "_" + std::to_string(rep) + "_" +
                                 std::to_string(v);
        std::vector<std::string> buses;
        for (int b = 0; b < 3; ++b)
          buses.push_back("dds:leg" + std::to_string(b) + "?partition=" + part +
                          variants[v].spec_params);
        const std::string out = "runs/bench-realtime-dds";
        std::vector<std::string> args = {"rapr", "plant"};
        for (const auto& b : buses) args.insert(args.end(), {"--bus", b});
        args.insert(args.end(), {"--realtime", "--quiet", "--out", out, scenario});
        std::vector<pid_t> burners;
        if (loaded)
          for (int k = 0; k < 2; ++k) burners.push_back(Burner());
        const std::string load_before = LoadAverage();
        const pid_t plant = Spawn(args);
        split::SplitOptions o;
        o.buses = buses;
        o.scenario_file = scenario;
        o.source_dir = SourceDir();
        o.out_dir = out;
        o.realtime = true;
        o.quiet = true;
        split::SplitResult r = split::RunController(o);
        int status = 0;
        waitpid(plant, &status, 0);
        for (pid_t b : burners) {
          kill(b, SIGKILL);
          waitpid(b, nullptr, 0);
        }
        const std::string what =
            std::string(loaded ? "loaded (two busy loops added)" : "as the machine is") + ", " +
            variants[v].name;
        std::cout << "\n-- " << what << ", load average before " << load_before << ", "
                  << scenario.substr(SourceDir().size() + 1) << " --\n"
                  << r.rt.Format() << "controller: " << r.message << "\nplant exit "
                  << (WIFEXITED(status) ? WEXITSTATUS(status) : -1) << "\n";
        const double miss =
            r.rt.cycles ? r.rt.miss_percent() : 100.0;  // no cycle at all: every deadline missed
        std::printf(
            "deadline misses over DDS (%s): %.3f %% (target <= 0.1 %% when nothing else "
            "loads the machine)\n",
            what.c_str(), miss);
        rows.push_back({what, miss, r.rt.sync_to_feedback_ns.Percentile(0.5) * 1e-3,
                        r.rt.sync_to_feedback_ns.Percentile(0.99) * 1e-3, r.exit_code == 0});
        if (r.exit_code != 0) worst = 1;
      }
  std::printf(
      "\n== summary: SYNC -> last feedback over DDS vs the in-process split pair (p50 %.1f us, "
      "same run) ==\n",
      inproc_p50_ns * 1e-3);
  for (const Row& w : rows) {
    char ratio[32] = "n/a";
    if (inproc_p50_ns > 0)
      std::snprintf(ratio, sizeof ratio, "%.2fx", w.p50_us / (inproc_p50_ns * 1e-3));
    std::printf("  %-72s p50 %7.1f us (%s in-process)  p99 %7.1f us  misses %7.3f %%%s\n",
                w.what.c_str(), w.p50_us, ratio, w.p99_us, w.miss_pct, w.ok ? "" : "  (FAILED)");
  }
  time::SetCpuLatencyQos(false);
  return worst;
}

}  // namespace rapr::cli
