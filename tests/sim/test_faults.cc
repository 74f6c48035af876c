// Fault injection (hil/sim/faults.h, fault_metrics.h): the `faults:` list's errors name the file,
// the key and the line; every fault scenario of scenes/faults runs with no allocation on the tick
// path; the reactions measured (a drive fault quick-stops every drive, one lost frame does not).
#include <unistd.h>
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>

#include "hil/sim/controller_half.h"
#include "hil/sim/runner.h"
#include "hil/sim/scenario.h"
#include "hil/sim/session.h"
#include "plugin/tick/controller_side.h"
#include "tests/common/alloc_counter.h"
#include "tests/sim/allocation_probe.h"

namespace {

namespace fs = std::filesystem;
using namespace rapr::sim;
const std::string kSrc = RAPR_SOURCE_DIR;

std::string Tmp(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("rapr-sim-faults-" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

const char* kHead =
    "name: f\ndrives: canopen\nphases:\n  - name: hold\n    mode: task\n    duration_s: 0.2\n";

// The message of loading `head + faults` (empty when it loads).
std::string LoadError(const std::string& faults, const std::string& head = kHead) {
  const std::string file = Tmp("parse") + "/bad.yaml";
  std::ofstream(file) << head << faults;
  try {
    LoadScenario(file, kSrc);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

using rapr::sim::test::AllocationProbe;

}  // namespace

TEST_CASE("faults: a fault list loads with its ticks, targets and parameters", "[faults]") {
  const std::string file = Tmp("good") + "/good.yaml";
  std::ofstream(file) << kHead
                      << "faults:\n"
                         "  - {at_s: 0.05, duration_s: 0.01, kind: frame_loss, rate: 0.5, "
                         "frames: tpdo, target: leg:1}\n"
                         "  - {at_tick: 7, kind: drive_fault, cause: i2t, target: q21}\n"
                         "  - {at_s: 0.1, kind: heartbeat_loss, target: master}\n";
  const Scenario s = LoadScenario(file, kSrc);
  REQUIRE(s.faults.size() == 3);
  CHECK(s.faults[0].start_tick == 101);
  CHECK(s.faults[0].duration_ticks == 20);
  CHECK(s.faults[0].leg == 1);
  CHECK(s.faults[0].rate == 0.5);
  CHECK(s.faults[1].start_tick == 7);
  CHECK(s.faults[1].joint == 3);
  CHECK(s.faults[1].code == 0x2310);
  CHECK(s.faults[2].master);
}

TEST_CASE("faults: a bad fault entry names the file, the key and the line", "[faults]") {
  struct Case {
    const char* yaml;
    const char* expect;
  } cases[] = {
      {"faults:\n  - {at_s: 0.1, kind: meteor}\n", "faults[0].kind': unknown fault kind"},
      {"faults:\n  - {kind: bus_off, target: leg:0}\n", "give at_s or at_tick"},
      {"faults:\n  - {at_s: 0.1, at_tick: 3, kind: bus_off, target: leg:0}\n",
       "give at_s or at_tick"},
      {"faults:\n  - {at_s: 5, kind: sync_loss}\n", "after the end of the run"},
      {"faults:\n  - {at_s: 0.1, kind: bus_off}\n", "bus_off needs target: leg:L"},
      {"faults:\n  - {at_s: 0.1, kind: bus_off, target: leg:3}\n", "faults[0].target'"},
      {"faults:\n  - {at_s: 0.1, kind: frame_loss, rate: 1.5}\n",
       "faults[0].rate': expected a probability"},
      {"faults:\n  - {at_s: 0.1, kind: frame_loss, rate: .nan}\n",
       "faults[0].rate': not a finite number"},
      {"faults:\n  - {at_s: 0.1, kind: frame_loss, frames: rpdos}\n", "faults[0].frames'"},
      {"faults:\n  - {at_s: 0.1, kind: encoder_spike, counts: 5}\n", "needs target: joint:K"},
      {"faults:\n  - {at_s: 0.1, kind: encoder_freeze, target: joint:1, sigma_counts: 3}\n",
       "faults[0].sigma_counts': unknown key for kind encoder_freeze"},
      {"faults:\n  - {at_s: 0.1, kind: drive_fault, target: all}\n", "give cause or code"},
      {"faults:\n  - {at_s: 0.1, kind: sync_jitter, jitter_us: 600}\n", "must be below the period"},
      {"faults:\n  - {at_s: 0.1, kind: nan, into: encoder}\n", "needs target: joint:K"},
      {"faults: 3\n", "'faults': expected a list"},
  };
  for (const Case& c : cases) {
    INFO(c.yaml);
    const std::string e = LoadError(c.yaml);
    CHECK(e.find("bad.yaml:") != std::string::npos);  // file and line
    CHECK(e.find(c.expect) != std::string::npos);
  }
  // Bus and drive faults need the CANopen drives.
  const std::string ideal =
      "name: f\nphases:\n  - name: hold\n    mode: task\n    duration_s: 0.2\n";
  const std::string e = LoadError("faults:\n  - {at_s: 0.1, kind: sync_loss}\n", ideal);
  CHECK(e.find("needs `drives: canopen`") != std::string::npos);
  CHECK(e.find("bad.yaml:7") != std::string::npos);
}

TEST_CASE("faults: every fault scenario's tick allocates nothing", "[faults][alloc]") {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(kSrc + "/scenes/faults"))
    if (e.path().extension() == ".yaml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  REQUIRE(files.size() >= 15);
  size_t kinds_seen = 0;
  std::set<int> kinds;
  for (const fs::path& f : files) {
    INFO(f.string());
    const Scenario sc = LoadScenario(f.string(), kSrc);
    for (const FaultSpec& fs : sc.faults) kinds.insert(static_cast<int>(fs.kind));
    AllocationProbe probe;
    RunOptions o;
    o.out_dir = Tmp("alloc");
    o.progress = false;
    o.observers = {{&probe, 1}};
    const RunResult r = RunScenario(sc, o);
    REQUIRE(r.completed);
    const uint64_t worst = probe.worst;
    CHECK(worst == 0);
    CHECK(probe.intervals + sc.phases.size() == r.ticks);
    CHECK(r.assertions_hold);
  }
  kinds_seen = kinds.size();
  CHECK(kinds_seen == 17);  // every FaultSpec::Kind
}

TEST_CASE(
    "faults: a drive fault degrades (8 drives hold), quick_stop stops all, one lost TPDO does not",
    "[faults][degraded]") {
  RunOptions o;
  o.progress = false;
  o.write_log = false;
  const Scenario deg_sc = LoadScenario(kSrc + "/scenes/faults/drive_overcurrent.yaml", kSrc);
  REQUIRE(deg_sc.controller.degraded.on_drive_fault == rapr::control::DriveFaultPolicy::kDegraded);
  const RunResult deg = RunScenario(deg_sc, o);
  REQUIRE(deg.completed);
  CHECK(deg.metrics.at("fault_detected") == 1);
  CHECK(deg.metrics.at("fault_master_safe_stop") == 0);
  CHECK(deg.metrics.at("fault_degraded") == 1);
  CHECK(deg.metrics.at("fault_safe_cycles") >= 0);
  CHECK(deg.metrics.at("fault_safe_cycles") <= 3);
  CHECK(deg.metrics.at("fault_dropped_actuators") == 1);
  CHECK(deg.metrics.at("fault_peak_torque_ratio") <= 1);
  CHECK(deg.fault_reaction.find("0x2300") != std::string::npos);
  // The same fault with on_drive_fault: quick_stop, today's reaction: every drive stops and the
  // platform, without brakes, sinks.
  Scenario qs_sc = deg_sc;
  qs_sc.controller.degraded.on_drive_fault = rapr::control::DriveFaultPolicy::kQuickStop;
  const RunResult stop = RunScenario(qs_sc, o);
  REQUIRE(stop.completed);
  CHECK(stop.metrics.at("fault_master_safe_stop") == 1);
  CHECK(stop.metrics.at("fault_degraded") == 0);
  CHECK(stop.metrics.at("fault_safe_cycles") <= 3);
  INFO("travel degraded " << deg.metrics.at("fault_travel_m") << " m, quick stop "
                          << stop.metrics.at("fault_travel_m") << " m");
  CHECK(deg.metrics.at("fault_travel_m") * 10 < stop.metrics.at("fault_travel_m"));
  CHECK(deg.metrics.at("fault_peak_speed_mps") * 3 < stop.metrics.at("fault_peak_speed_mps"));
  const RunResult ride =
      RunScenario(LoadScenario(kSrc + "/scenes/faults/frame_lost_one.yaml", kSrc), o);
  REQUIRE(ride.completed);
  CHECK(ride.metrics.at("fault_detected") == 0);
  CHECK(ride.metrics.at("fault_safe") == 0);
  CHECK(ride.fault_reaction.empty());
  // Without the fault list the same run has no fault metrics.
  Scenario clean = LoadScenario(kSrc + "/scenes/faults/frame_lost_one.yaml", kSrc);
  clean.faults.clear();
  const RunResult none = RunScenario(clean, o);
  CHECK(none.metrics.count("fault_detected") == 0);
  CHECK(none.metrics.at("tracking_error_max_m") ==
        Approx(ride.metrics.at("tracking_error_max_m")).margin(1e-4));
}

TEST_CASE("faults: the encoder monitor names a frozen joint and the 8 others hold the pose",
          "[faults][degraded]") {
  RunOptions o;
  o.progress = false;
  o.write_log = false;
  const Scenario sc = LoadScenario(kSrc + "/scenes/faults/encoder_freeze.yaml", kSrc);
  const RunResult on = RunScenario(sc, o);
  REQUIRE(on.completed);
  CHECK(on.metrics.at("fault_encoder_named_joint") == 4);
  CHECK(on.metrics.at("fault_degraded") == 1);
  CHECK(on.metrics.at("fk_error_max_m") < 0.001);
  CHECK(on.fault_reaction.find("joint 4") != std::string::npos);
  // Unmonitored, the controller chases the pose the frozen reading gives.
  Scenario off_sc = sc;
  off_sc.controller.degraded.encoder_monitor = false;
  const RunResult off = RunScenario(off_sc, o);
  REQUIRE(off.completed);
  CHECK(off.metrics.at("fault_detected") == 0);
  INFO("travel monitored " << on.metrics.at("fault_travel_m") << " m, unmonitored "
                           << off.metrics.at("fault_travel_m") << " m");
  CHECK(off.metrics.at("fk_error_max_m") > 0.01);
  CHECK(on.metrics.at("fault_travel_m") * 5 < off.metrics.at("fault_travel_m"));
  // The stop policy: the controller side stops instead.
  Scenario stop_sc = sc;
  stop_sc.controller.degraded.on_encoder_fault = rapr::control::EncoderFaultPolicy::kStop;
  const RunResult stop = RunScenario(stop_sc, o);
  REQUIRE(stop.completed);
  CHECK(stop.metrics.at("fault_encoder_named_joint") == 4);
  CHECK(stop.metrics.at("fault_degraded") == 0);
  CHECK(stop.metrics.at("fault_safe") == 1);
}

namespace {
// The encoder monitor's largest residual / threshold over a run (< 1: it never tripped).
struct MonitorProbe final : SessionObserver {
  double peak = 0;
  uint32_t flags = 0;
  void OnTick(Session& s, const TickRow& row) noexcept override {
    flags |= row.controller_flags;
    if (ControllerHalf* c = s.driver().controller()) peak = c->side().parity_peak_ratio();
  }
};
double MonitorPeak(const std::string& file, uint32_t* flags) {
  const Scenario sc = LoadScenario(file, kSrc);
  MonitorProbe probe;
  RunOptions o;
  o.progress = false;
  o.write_log = false;
  o.observers = {{&probe, 1}};
  const RunResult r = RunScenario(sc, o);
  REQUIRE(r.completed);
  *flags = probe.flags;
  return probe.peak;
}
}  // namespace

TEST_CASE("faults: the encoder monitor does not trip on the as-built and fast scenarios",
          "[faults][degraded][monitor]") {
  for (const char* name : {"asbuilt_accel_2g", "collab_fig5_fitted", "collab_drift_no_links"}) {
    uint32_t flags = 0;
    const double peak = MonitorPeak(kSrc + "/scenes/scenarios/" + name + ".yaml", &flags);
    INFO(name << ": peak residual / threshold " << peak);
    CHECK(peak > 0);  // the monitor ran
    CHECK(peak < 1);
    CHECK((flags & rapr::tick::kFlagEncoderInconsistent) == 0);
  }
}

// Hidden (run by hand: test_sim "[allscenarios]"): the margin on every scenario of
// scenes/scenarios.
TEST_CASE("faults: the encoder monitor's margin on every scenario", "[.][allscenarios]") {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(kSrc + "/scenes/scenarios"))
    if (e.path().extension() == ".yaml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const fs::path& f : files) {
    uint32_t flags = 0;
    const double peak = MonitorPeak(f.string(), &flags);
    WARN(f.stem().string() << ": peak residual / threshold " << peak);
    CHECK(peak < 1);
    CHECK((flags & rapr::tick::kFlagEncoderInconsistent) == 0);
  }
}

TEST_CASE("faults: with the ideal drive, an encoder spike stops the controller side at zero torque",
          "[faults][alloc]") {
  Scenario sc = LoadScenario(kSrc + "/scenes/faults/encoder_spike.yaml", kSrc);
  sc.drives = "ideal";
  AllocationProbe probe;
  RunOptions o;
  o.progress = false;
  o.write_log = false;
  o.observers = {{&probe, 1}};
  const RunResult r = RunScenario(sc, o);
  REQUIRE(r.completed);
  const uint64_t worst = probe.worst;
  CHECK(worst == 0);
  CHECK(r.metrics.at("fault_detect_cycles") == 0);
  // The ideal drive's safe state is zero applied torque: one cycle of command latency.
  CHECK(r.metrics.at("fault_safe_cycles") == 1);
  CHECK(r.metrics.at("fault_zero_torque_cycles") == 1);
  CHECK(r.fault_reaction == "controller stopped: implausible encoder step");
}
