// The split HIL: plant and controller as two threads (in-process buses) or two `rapr` processes
// (Cyclone DDS on loopback; SocketCAN vcan0..2 in the QEMU guest), compared with the in-process
// run (HilPlugin + CanopenDriveSystem) at full precision, and the vanished-peer safe stop.
#define CATCH_CONFIG_MAIN
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "hil/sim/runner.h"
#include "hil/split/log_compare.h"
#include "hil/split/reference_run.h"
#include "hil/split/split_run.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
const std::string kSrc = RAPR_SOURCE_DIR_STR;
const std::string kScenario = kSrc + "/tests/split/split_short.yaml";

std::string TempDir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("rapr-split-" + std::to_string(::getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

// The full-precision in-process reference, computed once per test binary run.
const std::string& Reference() {
  static std::string dir;
  if (dir.empty()) {
    dir = TempDir("reference");
    const std::string err = rapr::split::RunInProcessReference(kScenario, kSrc, dir);
    if (!err.empty()) FAIL("reference: " << err);
  }
  return dir;
}

pid_t Spawn(std::vector<std::string> args) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (::posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
  return pid;
}

// Exit status (or 128 + signal), killing the child after `timeout_s`.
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

std::vector<std::string> Buses(const std::string& kind) {
  std::vector<std::string> b;
  const std::string part = "rapr-split-test-" + std::to_string(::getpid());
  for (int i = 0; i < 3; ++i)
    b.push_back(kind == "dds" ? "dds:leg" + std::to_string(i) + "?partition=" + part
                              : "socketcan:vcan" + std::to_string(i));
  return b;
}

struct TwoProcs {
  int plant_rc = -1, controller_rc = -1;
  std::string dir;
};

TwoProcs RunTwo(const std::string& kind, const std::string& name,
                const std::vector<std::string>& plant_extra = {},
                const std::vector<std::string>& controller_extra = {}) {
  TwoProcs r;
  r.dir = TempDir(name);
  auto args = [&](const char* cmd, const std::vector<std::string>& extra) {
    std::vector<std::string> a = {RAPR_EXE, cmd, kScenario, "--out", r.dir, "--quiet"};
    for (const auto& b : Buses(kind)) {
      a.push_back("--bus");
      a.push_back(b);
    }
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  pid_t plant = Spawn(args("plant", plant_extra));
  REQUIRE(plant > 0);
  pid_t ctl = Spawn(args("controller", controller_extra));
  REQUIRE(ctl > 0);
  r.controller_rc = Wait(ctl, 300);
  r.plant_rc = Wait(plant, 60);
  return r;
}

void RequireEqualToReference(const std::string& dir, bool all_rows = true) {
  for (const char* f : {"plant.csv", "controller.csv"}) {
    rapr::split::LogComparison c =
        rapr::split::CompareLogs(Reference() + "/" + f, dir + "/" + f, 1e-9, false, all_rows);
    INFO(f << ": " << c.error << " worst " << c.worst);
    CHECK(c.error.empty());
    CHECK(c.columns >= 38);
    if (all_rows) CHECK(c.rows == 1000);
    CHECK(c.max_abs_diff <= 1e-9);
    CHECK(c.ok);
    std::printf("%s/%s: %zu rows x %zu columns, max |diff| vs in-process %.3g\n", dir.c_str(), f,
                c.rows, c.columns, c.max_abs_diff);
  }
}

std::vector<std::vector<std::string>> ReadCsv(const std::string& path,
                                              std::vector<std::string>* names) {
  std::ifstream f(path);
  std::string line, cell;
  std::vector<std::vector<std::string>> rows;
  bool first = true;
  while (std::getline(f, line)) {
    std::vector<std::string> cells;
    std::istringstream in(line);
    while (std::getline(in, cell, ',')) cells.push_back(cell);
    if (first) {
      *names = cells;
      first = false;
    } else {
      rows.push_back(cells);
    }
  }
  return rows;
}

size_t Col(const std::vector<std::string>& names, const std::string& n) {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == n) return i;
  FAIL("no column " << n);
  return 0;
}

void SplitEqualsInProcess(const std::string& kind) {
  TwoProcs r = RunTwo(kind, kind + "-equal");
  CHECK(r.controller_rc == 0);
  CHECK(r.plant_rc == 0);
  RequireEqualToReference(r.dir);
}

void ControllerVanishes(const std::string& kind) {
  // The controller SIGKILLs itself at tick 300: the plant must detect it, fault the drives (SYNC
  // loss, EMCY 0x8100, zero torque), log 20 more cycles and exit 4.
  TwoProcs r =
      RunTwo(kind, kind + "-ctl-dies", {"--peer-timeout-ms", "1500"}, {"--die-at-tick", "300"});
  CHECK(r.controller_rc == 128 + SIGKILL);
  CHECK(r.plant_rc == rapr::split::kExitPeerLost);
  std::vector<std::string> names;
  auto rows = ReadCsv(r.dir + "/plant.csv", &names);
  REQUIRE(rows.size() == 299 + 20);  // 299 ticks with the controller, 20 logged after the loss
  const size_t mask = Col(names, "drives_fault_mask"), tau = Col(names, "tau_applied_q11_Nm");
  const size_t sync = Col(names, "sync_seen");
  for (size_t i = 0; i < 299; ++i) {
    CHECK(rows[i][mask] == "0");
    CHECK(rows[i][sync] == "1");
  }
  // Detected at the first cycle without SYNC (the drive's 0x1006 monitor: > 1.5 periods since
  // the last SYNC); from then on every drive is in fault and applies no torque.
  for (size_t i = 299; i < rows.size(); ++i) {
    INFO("row " << i);
    CHECK(rows[i][mask] == "511");
    CHECK(rows[i][sync] == "0");
    for (int k = 0; k < 9; ++k) CHECK(std::stod(rows[i][tau + k]) == 0.0);
  }
  // Up to the loss the plant's log is the in-process run's.
  rapr::split::LogComparison c = rapr::split::CompareLogs(Reference() + "/plant.csv",
                                                          r.dir + "/plant.csv", 1e-9, false, false);
  // Rows after the loss differ (no torque): only the prefix must match.
  std::vector<std::string> rn;
  auto ref = ReadCsv(Reference() + "/plant.csv", &rn);
  for (size_t i = 0; i < 299; ++i)
    CHECK(ref[i] == std::vector<std::string>(rows[i].begin(), rows[i].begin() + ref[i].size()));
  (void)c;
}

void PlantVanishes(const std::string& kind) {
  // The plant SIGKILLs itself at tick 300: the master quick-stops every drive (TPDO missing) within
  // 3 cycles of the loss; the controller logs 20 cycles and exits 4.
  TwoProcs r =
      RunTwo(kind, kind + "-plant-dies", {"--die-at-tick", "300"}, {"--peer-timeout-ms", "1500"});
  CHECK(r.plant_rc == 128 + SIGKILL);
  CHECK(r.controller_rc == rapr::split::kExitPeerLost);
  std::vector<std::string> names;
  auto rows = ReadCsv(r.dir + "/controller.csv", &names);
  // Ticks 1..300 ran (tick 300's feedback came from the plant's tick 299), then 20 without
  // feedback.
  REQUIRE(rows.size() == 300 + 20);
  const size_t st = Col(names, "master_state"), fresh = Col(names, "all_fresh");
  for (size_t i = 0; i < 300; ++i) {
    CHECK(rows[i][st] == "operational");
    CHECK(rows[i][fresh] == "1");
  }
  int first_safe = -1;
  for (size_t i = 300; i < rows.size(); ++i) {
    CHECK(rows[i][fresh] == "0");
    if (first_safe < 0 && rows[i][st] != "operational") first_safe = static_cast<int>(i - 300) + 1;
  }
  std::printf("%s: master left 'operational' %d cycle(s) after the plant vanished (%s)\n",
              kind.c_str(), first_safe, rows.back()[st].c_str());
  CHECK(first_safe >= 1);
  CHECK(first_safe <= 3);
  CHECK(rows.back()[st] == "safe stop");
  std::vector<std::string> rn;
  auto ref = ReadCsv(Reference() + "/controller.csv", &rn);
  for (size_t i = 0; i < 300; ++i)
    CHECK(ref[i] == std::vector<std::string>(rows[i].begin(), rows[i].end() - 2));
}

}  // namespace

TEST_CASE("split pair (two threads, in-process buses) equals the in-process run to 1e-9",
          "[split]") {
  rapr::split::SplitOptions o;
  o.scenario_file = kScenario;
  o.source_dir = kSrc;
  o.out_dir = TempDir("pair");
  o.quiet = true;
  rapr::split::SplitResult r = rapr::split::RunInProcessPair(o);
  INFO(r.message);
  REQUIRE(r.exit_code == 0);
  CHECK(r.ticks == 1000);
  RequireEqualToReference(o.out_dir);
}

TEST_CASE(
    "the full-precision reference is rapr run's log (same digits) and the comparison can fail",
    "[split]") {
  rapr::sim::Scenario sc = rapr::sim::LoadScenario(kScenario, kSrc);
  rapr::sim::RunOptions ro;
  ro.out_dir = TempDir("runner");
  ro.progress = false;
  rapr::sim::RunResult rr = rapr::sim::RunScenario(sc, ro);
  REQUIRE(rr.completed);
  for (const char* f : {"plant.csv", "controller.csv"}) {
    auto c = rapr::split::CompareLogs(rr.log_path, Reference() + "/" + f, 0, true);
    INFO(f << " " << c.error << " " << c.worst);
    CHECK(c.ok);
    CHECK(c.text_mismatches == 0);
    CHECK(c.rows == 1000);
  }
  // A changed value is seen.
  std::vector<std::string> names;
  auto rows = ReadCsv(Reference() + "/controller.csv", &names);
  const std::string bad = TempDir("bad") + "/controller.csv";
  {
    std::ofstream out(bad);
    for (size_t i = 0; i < names.size(); ++i) out << (i ? "," : "") << names[i];
    out << "\n";
    std::string& v = rows[500][Col(names, "tau_cmd_q22_Nm")];
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", std::stod(v) + 2e-9);  // just above the tolerance
    v = buf;
    for (auto& r : rows) {
      for (size_t i = 0; i < r.size(); ++i) out << (i ? "," : "") << r[i];
      out << "\n";
    }
  }
  auto c = rapr::split::CompareLogs(Reference() + "/controller.csv", bad, 1e-9, false);
  CHECK_FALSE(c.ok);
  CHECK(c.max_abs_diff > 0);
  CHECK(c.worst.find("tau_cmd_q22_Nm at tick 501") != std::string::npos);
  auto missing =
      rapr::split::CompareLogs(Reference() + "/controller.csv", "/nonexistent.csv", 1e-9, false);
  CHECK_FALSE(missing.ok);
  CHECK(missing.error.find("/nonexistent.csv: cannot read") != std::string::npos);
}

TEST_CASE("split: bad bus specs and counts are refused with the spec named", "[split]") {
  rapr::split::SplitOptions o;
  o.scenario_file = kScenario;
  o.source_dir = kSrc;
  o.out_dir = TempDir("bad-bus");
  o.quiet = true;
  o.buses = {"inproc:a", "inproc:b"};
  auto r = rapr::split::RunInProcessPair(o);
  CHECK(r.exit_code == 3);
  CHECK(r.message.find("nine drives must split evenly") != std::string::npos);
  o.buses = {"carrier-pigeon:leg0"};
  r = rapr::split::RunInProcessPair(o);
  CHECK(r.exit_code != 0);
  CHECK(r.message.find("carrier-pigeon") != std::string::npos);
}

#ifdef RAPR_BUS_HAVE_DDS
TEST_CASE("dds: plant and controller as two processes equal the in-process run", "[dds]") {
  SplitEqualsInProcess("dds");
}
TEST_CASE("dds: a vanished controller -> drives fault on SYNC loss, zero torque, plant exits 4",
          "[dds]") {
  ControllerVanishes("dds");
}
TEST_CASE("dds: a vanished plant -> master quick stop within 3 cycles, controller exits 4",
          "[dds]") {
  PlantVanishes("dds");
}
#endif

TEST_CASE("vcan: plant and controller over vcan0..2 equal the in-process run; vanished peers",
          "[vcan]") {
  SplitEqualsInProcess("socketcan");
  ControllerVanishes("socketcan");
  PlantVanishes("socketcan");
}
