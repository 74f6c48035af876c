// The split HIL: plant and controller as two threads (in-process buses) or two `rapr` processes
// (Cyclone DDS on loopback; SocketCAN vcan0..2 in the QEMU guest), compared with the in-process
// run (the same session loop with the plugin and CanopenDriveSystem) bitwise, and the vanished-peer
// safe stop.
#define CATCH_CONFIG_MAIN
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "drives/master/master.h"
#include "hil/sim/log_reader.h"
#include "hil/sim/runner.h"
#include "hil/split/log_compare.h"
#include "hil/split/reference_run.h"
#include "hil/split/split_run.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using rapr::sim::LogTable;
using rapr::sim::ReadLog;
const std::string kSrc = RAPR_SOURCE_DIR_STR;
const std::string kScenario = kSrc + "/tests/split/split_short.yaml";

std::string TempDir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("rapr-split-" + std::to_string(::getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

// The exact in-process reference (log.csv, every column), computed once per test binary run.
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
        rapr::split::CompareLogs(Reference() + "/log.csv", dir + "/" + f, 0.0, all_rows);
    INFO(f << ": " << c.error << " worst " << c.worst);
    CHECK(c.error.empty());
    CHECK(c.columns >= 38);
    if (all_rows) CHECK(c.rows == 1000);
    CHECK(c.max_abs_diff == 0.0);  // bitwise: the logs are exact (round-trip) numbers
    CHECK(c.ok);
    std::printf("%s/%s: %zu rows x %zu columns, max |diff| vs in-process %.3g\n", dir.c_str(), f,
                c.rows, c.columns, c.max_abs_diff);
  }
}

// The first `rows` rows of every column `part` shares with `whole` are bitwise equal.
void RequirePrefixEqual(const LogTable& whole, const LogTable& part, size_t rows) {
  REQUIRE(whole.rows() >= rows);
  REQUIRE(part.rows() >= rows);
  size_t shared = 0;
  for (size_t j = 0; j < part.names.size(); ++j) {
    const int i = whole.index(part.names[j]);
    if (i < 0) continue;
    ++shared;
    for (size_t r = 0; r < rows; ++r) {
      INFO(part.names[j] << " row " << r);
      CHECK(whole.columns[static_cast<size_t>(i)][r] == part.columns[j][r]);
    }
  }
  CHECK(shared >= 38);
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
  const LogTable t = ReadLog(r.dir + "/plant.csv");
  REQUIRE(t.rows() == 299 + 20);  // 299 ticks with the controller, 20 logged after the loss
  const auto& mask = t.col("drive_state_fault_mask");
  const auto& sync = t.col("sync_seen");
  for (size_t i = 0; i < 299; ++i) {
    CHECK(mask[i] == 0);
    CHECK(sync[i] == 1);
  }
  // Detected at the first cycle without SYNC (the drive's 0x1006 monitor: > 1.5 periods since
  // the last SYNC); from then on every drive is in fault and applies no torque.
  for (size_t i = 299; i < t.rows(); ++i) {
    INFO("row " << i);
    CHECK(mask[i] == 511);
    CHECK(sync[i] == 0);
    for (int k = 0; k < 9; ++k)
      CHECK(t.col("tau_applied_q" + std::to_string(11 + 10 * (k / 3) + k % 3) + "_Nm")[i] == 0.0);
  }
  // Up to the loss the plant's log is the in-process run's.
  RequirePrefixEqual(ReadLog(Reference()), t, 299);
}

void PlantVanishes(const std::string& kind) {
  // The plant SIGKILLs itself at tick 300: the master quick-stops every drive (TPDO missing) within
  // 3 cycles of the loss; the controller logs 20 cycles and exits 4.
  TwoProcs r =
      RunTwo(kind, kind + "-plant-dies", {"--die-at-tick", "300"}, {"--peer-timeout-ms", "1500"});
  CHECK(r.plant_rc == 128 + SIGKILL);
  CHECK(r.controller_rc == rapr::split::kExitPeerLost);
  const LogTable t = ReadLog(r.dir + "/controller.csv");
  // Ticks 1..300 ran (tick 300's feedback came from the plant's tick 299), then 20 without
  // feedback.
  REQUIRE(t.rows() == 300 + 20);
  const auto& st = t.col("master_state");
  const auto& fresh = t.col("all_fresh");
  const double operational = static_cast<int>(rapr::drives::MasterState::kOperational);
  const double safe_stop = static_cast<int>(rapr::drives::MasterState::kSafeStop);
  for (size_t i = 0; i < 300; ++i) {
    CHECK(st[i] == operational);
    CHECK(fresh[i] == 1);
  }
  int first_safe = -1;
  for (size_t i = 300; i < t.rows(); ++i) {
    CHECK(fresh[i] == 0);
    if (first_safe < 0 && st[i] != operational) first_safe = static_cast<int>(i - 300) + 1;
  }
  std::printf("%s: master left 'operational' %d cycle(s) after the plant vanished (state %g)\n",
              kind.c_str(), first_safe, st.back());
  CHECK(first_safe >= 1);
  CHECK(first_safe <= 3);
  CHECK(st.back() == safe_stop);
  // Up to the loss the controller's log is the in-process run's (master_state and all_fresh too).
  RequirePrefixEqual(ReadLog(Reference()), t, 300);
}

}  // namespace

TEST_CASE("split pair (two threads, in-process buses) equals the in-process run bitwise",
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

TEST_CASE("rapr run's compact log is the exact reference rounded, and the comparison can fail",
          "[split]") {
  rapr::sim::Scenario sc = rapr::sim::LoadScenario(kScenario, kSrc);
  rapr::sim::RunOptions ro;
  ro.out_dir = TempDir("runner");
  ro.progress = false;
  rapr::sim::RunResult rr = rapr::sim::RunScenario(sc, ro);
  REQUIRE(rr.completed);
  // Compact: 4-9 significant digits per column (log_schema.cc), so not bitwise, but close.
  auto c = rapr::split::CompareLogs(Reference(), rr.log_path, 1e-5, true);
  INFO(c.error << " " << c.worst);
  CHECK(c.ok);
  CHECK(c.max_abs_diff > 0);
  CHECK(c.rows == 1000);
  // A changed value is seen, and named.
  LogTable t = ReadLog(Reference());
  const std::string bad = TempDir("bad") + "/controller.csv";
  {
    std::ofstream out(bad);
    for (size_t i = 0; i < t.names.size(); ++i) out << (i ? "," : "") << t.names[i];
    out << "\n";
    t.columns[static_cast<size_t>(t.index("tau_cmd_q22_Nm"))][500] += 2e-9;
    char buf[64];
    for (size_t r = 0; r < t.rows(); ++r) {
      for (size_t i = 0; i < t.names.size(); ++i) {
        std::snprintf(buf, sizeof buf, "%.17g", t.columns[i][r]);
        out << (i ? "," : "") << buf;
      }
      out << "\n";
    }
  }
  auto d = rapr::split::CompareLogs(Reference(), bad, 1e-9);
  CHECK_FALSE(d.ok);
  CHECK(d.max_abs_diff > 1e-9);
  CHECK(d.worst.find("tau_cmd_q22_Nm at tick 501") != std::string::npos);
  auto missing = rapr::split::CompareLogs(Reference(), "/nonexistent.csv", 1e-9);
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

TEST_CASE("vcan: plant and controller over vcan0..2 equal the in-process run, vanished peers",
          "[vcan]") {
  SplitEqualsInProcess("socketcan");
  ControllerVanishes("socketcan");
  PlantVanishes("socketcan");
}

TEST_CASE("split compare: a NaN against a number is a difference, equal infinities are not",
          "[split]") {
  const std::string dir = TempDir("compare-nan");
  auto put = [&](const char* name, const char* text) {
    std::ofstream(dir + "/" + name) << text;
    return dir + "/" + name;
  };
  const std::string ref = put("ref.csv", "tick,a,b\n1,1,inf\n2,2,5\n3,3,nan\n");
  // A NaN where the reference has a number, followed by equal rows: still different.
  auto c =
      rapr::split::CompareLogs(ref, put("nan.csv", "tick,a,b\n1,nan,inf\n2,2,5\n3,3,nan\n"), 0);
  CHECK_FALSE(c.ok);
  CHECK(std::isinf(c.max_abs_diff));
  CHECK(c.worst.find("a at tick 1") != std::string::npos);
  // Equal infinities and NaN against NaN: equal.
  auto same =
      rapr::split::CompareLogs(ref, put("same.csv", "tick,a,b\n1,1,inf\n2,2,5\n3,3,nan\n"), 0);
  CHECK(same.ok);
  CHECK(same.max_abs_diff == 0);
}
