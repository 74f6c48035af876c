// The fault matrix split: scenarios of scenes/faults/ run as `rapr plant` + `rapr controller` (two
// threads over in-process buses; two processes over Cyclone DDS on loopback; over vcan0..2 in the
// QEMU guest) and compared with the in-process run: the lockstep split injects each fault at the
// same point of the same cycle, so its logs are bitwise equal to the in-process run's (sync_seen
// aside: the in-process run logs 1 on every tick) and its fault metrics (hil/split/split_faults.h)
// equal the in-process FaultMetrics exactly.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "hil/sim/runner.h"
#include "hil/split/log_compare.h"
#include "hil/split/split_faults.h"
#include "hil/split/split_run.h"
#include "tests/common/alloc_counter.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
const std::string kSrc = RAPR_SOURCE_DIR_STR;

std::string Scene(const std::string& name) { return kSrc + "/scenes/faults/" + name + ".yaml"; }

std::string FaultDir(const std::string& name) {
  fs::path p =
      fs::temp_directory_path() / ("rapr-splitfaults-" + std::to_string(::getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

struct InProcess {
  std::map<std::string, double> metrics;
  std::string reaction, dir;
};

// The in-process run of the scenario (exact log), asserting it passes as `rapr faults` requires.
InProcess RunInProcess(const std::string& name) {
  InProcess r;
  r.dir = FaultDir(name + "-inprocess");
  const rapr::sim::Scenario sc = rapr::sim::LoadScenario(Scene(name), kSrc);
  rapr::sim::RunOptions o;
  o.out_dir = r.dir;
  o.progress = false;
  o.log_precision = rapr::sim::LogPrecision::kExact;
  const rapr::sim::RunResult res = rapr::sim::RunScenario(sc, o);
  INFO(name << ": " << res.error);
  REQUIRE(res.error.empty());
  CHECK(res.assertions_hold);
  r.metrics = res.metrics;
  r.reaction = res.fault_reaction;
  return r;
}

const char* const kFaultMetrics[] = {"fault_detected",
                                     "fault_detect_cycles",
                                     "fault_safe",
                                     "fault_safe_cycles",
                                     "fault_zero_torque_cycles",
                                     "fault_travel_m",
                                     "fault_travel_100ms_m",
                                     "fault_peak_speed_mps",
                                     "fault_master_safe_stop",
                                     "fault_drives_faulted",
                                     "fault_peak_torque_after_Nm",
                                     "fault_degraded",
                                     "fault_degraded_cycles",
                                     "fault_dropped_actuators",
                                     "fault_dropped_sensors",
                                     "fault_encoder_named_joint",
                                     "fault_parity_peak_ratio"};

// The split run in `dir` equals the in-process run: every fault metric, the reaction, every
// shared log column.
void RequireSplitEqual(const std::string& name, const std::string& dir, const InProcess& ref) {
  std::map<std::string, double> S;
  std::string reaction;
  const std::string err = rapr::split::MergeSplitFaultMetrics(dir, &S, &reaction);
  INFO(name << ": " << err);
  REQUIRE(err.empty());
  for (const char* k : kFaultMetrics) {
    INFO(name << ": " << k);
    REQUIRE(S.count(k) == 1);
    REQUIRE(ref.metrics.count(k) == 1);
    CHECK(S.at(k) == ref.metrics.at(k));
  }
  CHECK(reaction == ref.reaction);
  for (const char* f : {"plant.csv", "controller.csv"}) {
    const rapr::split::LogComparison c =
        rapr::split::CompareLogs(ref.dir + "/log.csv", dir + "/" + f, 0.0, true, {"sync_seen"});
    INFO(name << " " << f << ": " << c.error << " worst " << c.worst);
    CHECK(c.ok);
    CHECK(c.rows == 2000);
    CHECK(c.columns >= 38);
  }
}

// What the in-process run shows for the scenario, so that a split run without the fault would
// not pass RequireSplitEqual: the fault reacts (or the platform moves as it does only with it).
void RequireFaultSeen(const std::string& name, const InProcess& ref) {
  INFO(name);
  if (name == "overrun_long" || name == "payload_change") {
    CHECK(ref.metrics.at("fault_detected") == 0);  // ridden through
  } else {
    CHECK(ref.metrics.at("fault_detected") == 1);
    CHECK(ref.metrics.at("fault_safe") == 1);
  }
}

// Counts the side's thread's heap allocations from its 10th tick to its last.
struct TickAllocations final : rapr::sim::SessionObserver {
  void OnTick(rapr::sim::Session&, const rapr::sim::TickRow& r) noexcept override {
    if (r.tick == 10) at10 = rapr::test::ThreadAllocationCount();
    if (r.tick >= 10) last = rapr::test::ThreadAllocationCount();
    ticks = r.tick;
  }
  uint64_t at10 = 0, last = 0, ticks = 0;
};

pid_t Spawn(std::vector<std::string> args) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (::posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
  return pid;
}

int Wait(pid_t pid, int timeout_s) {
  int status = 0;
  for (int i = 0; i < timeout_s * 100; ++i) {
    if (::waitpid(pid, &status, WNOHANG) == pid)
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    ::usleep(10000);
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  return -1;
}

// Plant and controller as two `rapr` processes over `kind` (dds | socketcan).
void RunTwoProcesses(const std::string& kind, const std::string& name, const std::string& dir) {
  std::vector<std::string> buses;
  const std::string part = "rapr-splitfaults-" + std::to_string(::getpid()) + "-" + name;
  for (int i = 0; i < 3; ++i)
    buses.push_back(kind == "dds" ? "dds:leg" + std::to_string(i) + "?partition=" + part
                                  : "socketcan:vcan" + std::to_string(i));
  auto args = [&](const char* cmd) {
    std::vector<std::string> a = {RAPR_EXE, cmd, Scene(name), "--out", dir, "--quiet"};
    for (const auto& b : buses) a.insert(a.end(), {"--bus", b});
    return a;
  };
  const pid_t plant = Spawn(args("plant"));
  REQUIRE(plant > 0);
  const pid_t ctl = Spawn(args("controller"));
  REQUIRE(ctl > 0);
  const int crc = Wait(ctl, 600);
  const int prc = Wait(plant, 60);
  INFO(name << " over " << kind);
  CHECK(crc == 0);
  CHECK(prc == 0);
}

void MatrixOverProcesses(const std::string& kind, const std::vector<std::string>& names) {
  for (const std::string& name : names) {
    const InProcess ref = RunInProcess(name);
    RequireFaultSeen(name, ref);
    const std::string dir = FaultDir(name + "-" + kind);
    RunTwoProcesses(kind, name, dir);
    RequireSplitEqual(name, dir, ref);
  }
}

}  // namespace

TEST_CASE("split faults: the pair (in-process buses) injects each side's faults as in-process",
          "[split]") {
  // A wire fault (both sides' send paths), an encoder fault (plant) with the controller's
  // reaction, an overrun (controller), a payload (plant physics), and the two degraded modes: a
  // drive fault (the master isolates the drive) and a frozen encoder (the monitor drops it).
  for (const std::string name : {"frame_loss_burst", "encoder_spike", "overrun_long",
                                 "payload_change", "drive_overcurrent", "encoder_freeze"}) {
    const InProcess ref = RunInProcess(name);
    RequireFaultSeen(name, ref);
    rapr::split::SplitOptions o;
    o.scenario_file = Scene(name);
    o.source_dir = kSrc;
    o.out_dir = FaultDir(name + "-pair");
    o.quiet = true;
    TickAllocations plant_allocs, controller_allocs;
    o.plant_observers = {&plant_allocs};
    o.controller_observers = {&controller_allocs};
    const rapr::split::SplitResult r = rapr::split::RunInProcessPair(o);
    INFO(name << ": " << r.message);
    REQUIRE(r.exit_code == 0);
    RequireSplitEqual(name, o.out_dir, ref);
    // Each side's tick, with its faults injected, allocates nothing.
    CHECK(plant_allocs.ticks == 2000);
    CHECK(controller_allocs.ticks == 2000);
    CHECK(plant_allocs.last - plant_allocs.at10 == 0);
    CHECK(controller_allocs.last - controller_allocs.at10 == 0);
  }
}

TEST_CASE("split faults: a wire fault needs three buses, and no --realtime (exit 2, key named)",
          "[split]") {
  rapr::split::SplitOptions o;
  o.scenario_file = Scene("bus_off_leg");
  o.source_dir = kSrc;
  o.out_dir = FaultDir("bad-faults");
  o.quiet = true;
  o.buses = {"inproc:all"};
  rapr::split::SplitResult r = rapr::split::RunInProcessPair(o);
  CHECK(r.exit_code == 2);
  CHECK(r.message.find("bus_off_leg.yaml: key 'faults[0]': a wire fault in a split run needs "
                       "three buses") != std::string::npos);
  o.buses.clear();
  o.realtime = true;
  r = rapr::split::RunPlant(o);
  CHECK(r.exit_code == 2);
  CHECK(r.message.find("lockstep only") != std::string::npos);
  // The merge names a missing half.
  std::map<std::string, double> M;
  std::string reaction;
  const std::string e = rapr::split::MergeSplitFaultMetrics(o.out_dir, &M, &reaction);
  CHECK(e.find("fault_metrics_plant.json: missing") != std::string::npos);
}

#ifdef RAPR_BUS_HAVE_DDS
TEST_CASE("dds: fault scenarios split over two processes equal the in-process run", "[dds]") {
  // Drive-side (plant), encoder NaN (plant, the controller's reaction), a burst and SYNC loss
  // (wire: the controller's and the plant's send paths), the master's heartbeat (wire, the
  // drives' consumer), an overrun (controller), corruption (wire, both directions).
  MatrixOverProcesses("dds", {"drive_overcurrent", "nan_encoder", "frame_loss_burst", "sync_loss",
                              "heartbeat_loss_master", "overrun_long", "frame_corruption"});
}
#endif

TEST_CASE("vcan: fault scenarios split over vcan0..2 equal the in-process run", "[vcan]") {
  MatrixOverProcesses("socketcan", {"drive_overcurrent", "frame_loss_burst"});
}
