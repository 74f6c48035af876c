// Crash safety of a run's log: a run killed with SIGKILL in the middle leaves a log that ReadLog
// reads up to the last flush, at most flush_rows (200 rows = 0.1 s at 2 kHz) behind the ticks the
// run had done; a torn final row is dropped with a warning. The run is the real RunScenario (what
// `rapr run` calls) in a forked child, so the parent knows exactly how many ticks it had done.
#include <catch2/catch.hpp>

#include <signal.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "hil/sim/log_reader.h"
#include "hil/sim/runner.h"
#include "hil/sim/scenario.h"

namespace {

namespace fs = std::filesystem;
using namespace rapr::sim;
using Catch::Matchers::Contains;

std::string TmpDir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("rapr-cli-crash-" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

// Counts the ticks the run has done into memory shared with the parent (after the log's observer:
// the session calls observers in the order they were added, the log first).
struct TickCounter final : SessionObserver {
  std::atomic<uint64_t>* done;
  void OnTick(Session&, const TickRow& row) noexcept override {
    done->store(row.tick, std::memory_order_relaxed);
  }
};

struct KillResult {
  uint64_t ticks_done = 0;
  LogTable log;
};

// Runs collab_drift (20000 ticks) in a child and SIGKILLs it once it has done `kill_after` ticks.
KillResult RunAndKill(const std::string& out, bool zstd, int log_every, uint64_t kill_after) {
  auto* shared = static_cast<std::atomic<uint64_t>*>(mmap(nullptr, sizeof(std::atomic<uint64_t>),
                                                          PROT_READ | PROT_WRITE,
                                                          MAP_SHARED | MAP_ANONYMOUS, -1, 0));
  REQUIRE(shared != MAP_FAILED);
  new (shared) std::atomic<uint64_t>(0);
  const Scenario sc = LoadScenario(
      std::string(RAPR_SOURCE_DIR) + "/scenes/scenarios/collab_drift.yaml", RAPR_SOURCE_DIR);
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    TickCounter counter;
    counter.done = shared;
    RunOptions opt;
    opt.out_dir = out;
    opt.progress = false;
    opt.log_zstd = zstd;
    opt.log_every_n_ticks = log_every;
    opt.observers.push_back({&counter, 1});
    RunScenario(sc, opt);
    _exit(0);  // not reached in time: the parent kills first
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (shared->load() < kill_after && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  KillResult r;
  r.ticks_done = shared->load();
  munmap(shared, sizeof(std::atomic<uint64_t>));
  REQUIRE(WIFSIGNALED(status));
  REQUIRE(WTERMSIG(status) == SIGKILL);
  r.log = ReadLog(out);
  return r;
}

void CheckBoundedLoss(const KillResult& r, int log_every) {
  const LogTable& t = r.log;
  const auto& tick = t.col("tick");
  INFO("ticks done " << r.ticks_done << ", rows read " << t.rows());
  REQUIRE(t.rows() > 0);
  // Whole rows, in order, from the first tick: nothing lost but the tail.
  for (size_t i = 0; i < t.rows(); ++i)
    REQUIRE(tick[i] == static_cast<double>(1 + i * static_cast<size_t>(log_every)));
  // At most one flush (200 rows) behind the ticks done; never ahead of them.
  const uint64_t logged_ticks = static_cast<uint64_t>(tick.back());
  CHECK(logged_ticks <= r.ticks_done + 1);
  CHECK(r.ticks_done + 1 - logged_ticks <= 200u * static_cast<uint64_t>(log_every));
  // Every row has every column (the reader checks it), and the numbers are the run's.
  for (double z : t.col("p_true_z_m")) REQUIRE(z > 0.3);
}

}  // namespace

TEST_CASE("kill -9 in the middle of a run leaves a CSV log readable up to the last flush",
          "[crash]") {
  const KillResult r = RunAndKill(TmpDir("csv"), false, 1, 3137);
  CheckBoundedLoss(r, 1);
}

TEST_CASE("kill -9 in the middle of a csv.zst run, decimated, leaves a readable log", "[crash]") {
  const KillResult r = RunAndKill(TmpDir("zst"), true, 10, 5011);
  CheckBoundedLoss(r, 10);
  // The writer never closed the zstd frame: the reader says so.
  bool warned = false;
  for (const auto& w : r.log.warnings) warned |= w.find("no frame end") != std::string::npos;
  CHECK(warned);
}

TEST_CASE("ReadLog drops a torn final row with a warning naming the file and line", "[crash]") {
  const std::string d = TmpDir("torn");
  const std::string p = d + "/log.csv";
  {
    std::ofstream f(p);
    f << "time_s,tick,x_m\n0.0,1,0.5\n0.0005,2,0.51\n0.001,3,0.5";  // a kill mid-row
  }
  const LogTable t = ReadLog(p);
  CHECK(t.rows() == 2);
  REQUIRE(t.warnings.size() == 1);
  CHECK_THAT(t.warnings[0], Contains(p + ":4: torn final row"));
  // A whole log has no warning.
  {
    std::ofstream f(p);
    f << "time_s,tick,x_m\n0.0,1,0.5\n";
  }
  CHECK(ReadLog(p).warnings.empty());
}
