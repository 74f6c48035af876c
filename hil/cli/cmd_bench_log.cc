// `rapr bench log`: the run log's formats measured on real rows — file size per simulated second,
// write cost per tick and read time — against the in-process HIL tick of the same rows (the
// baseline, measured in the same run).
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "hil/cli/command_registry.h"
#include "hil/sim/log_reader.h"
#include "hil/sim/log_writer.h"
#include "hil/sim/runner.h"

namespace rapr::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Keeps every row of a run (capacity reserved up front).
struct Capture final : sim::SessionObserver {
  std::vector<sim::TickRow> rows;
  void OnTick(sim::Session&, const sim::TickRow& r) noexcept override {
    if (rows.size() < rows.capacity()) rows.push_back(r);
  }
};

int BenchLog(int scale) {
  const std::string file = SourceDir() + "/scenes/scenarios/collab_push_fast.yaml";
  sim::Scenario sc;
  try {
    sc = sim::LoadScenario(file, SourceDir());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench log: %s\n", e.what());
    return kExitBadInput;
  }
  Capture cap;
  cap.rows.reserve(static_cast<size_t>(sc.duration_s() / (sc.period_us * 1e-6)) + 8);
  sim::RunOptions o;
  o.write_log = false;
  o.progress = false;
  o.observers = {{&cap, 1}};
  const sim::RunResult rr = sim::RunScenario(sc, o);
  if (!rr.completed || cap.rows.empty()) {
    std::fprintf(stderr, "bench log: the capture run failed: %s\n", rr.error.c_str());
    return kExitInternal;
  }
  const double tick_ns = rr.wall_time_s * 1e9 / static_cast<double>(rr.ticks);
  const double sim_s = rr.sim_time_s;
  std::printf(
      "rows: %zu ticks of %s (%.1f s simulated); baseline: the in-process HIL tick "
      "without a log, %.1f us\n\n",
      cap.rows.size(), sc.name.c_str(), sim_s, tick_ns * 1e-3);
  const std::array<std::string, 9> joints = {"q11", "q12", "q13", "q21", "q22",
                                             "q23", "q31", "q32", "q33"};
  const fs::path dir = fs::temp_directory_path() / ("rapr-bench-log-" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::printf(
      "| format | every | MB per sim. s | 120 s run | 1 h run | write ns/tick | / tick | "
      "read ms | read ns/row |\n|---|---|---|---|---|---|---|---|---|\n");
  struct Case {
    const char* ext;
    sim::LogPrecision prec;
    int every;
  };
  const Case cases[] = {
      {".csv", sim::LogPrecision::kCompact, 1},     {".csv", sim::LogPrecision::kExact, 1},
      {".csv.zst", sim::LogPrecision::kCompact, 1}, {".csv.zst", sim::LogPrecision::kExact, 1},
      {".csv", sim::LogPrecision::kCompact, 10},    {".csv.zst", sim::LogPrecision::kCompact, 10}};
  const int reps = scale > 0 ? scale : 1;
  for (const Case& c : cases) {
    const std::string path = (dir / (std::string("log") + c.ext)).string();
    double best_ns = 1e300;
    for (int rep = 0; rep < reps; ++rep) {
      sim::LogWriter w;
      sim::LogWriterOptions wo;
      wo.precision = c.prec;
      wo.every_n_ticks = c.every;
      std::string e;
      if (!w.Open(path, joints, wo, &e)) {
        std::fprintf(stderr, "bench log: %s\n", e.c_str());
        return kExitInternal;
      }
      const auto t0 = Clock::now();
      for (const sim::TickRow& r : cap.rows) w.Write(r);
      w.Close();
      const double ns = std::chrono::duration<double, std::nano>(Clock::now() - t0).count() /
                        static_cast<double>(cap.rows.size());
      best_ns = std::min(best_ns, ns);
    }
    const double mb = static_cast<double>(fs::file_size(path)) / 1e6;
    const auto r0 = Clock::now();
    const sim::LogTable t = sim::ReadLog(path);
    const double read_ms = std::chrono::duration<double, std::milli>(Clock::now() - r0).count();
    std::printf("| %s %s | %d | %.3f | %.0f MB | %.2f GB | %.0f | %.3f | %.0f | %.0f |\n", c.ext,
                c.prec == sim::LogPrecision::kExact ? "exact" : "compact", c.every, mb / sim_s,
                mb / sim_s * 120, mb / sim_s * 3600 / 1e3, best_ns, best_ns / tick_ns, read_ms,
                read_ms * 1e6 / static_cast<double>(std::max<size_t>(t.rows(), 1)));
  }
  fs::remove_all(dir);
  std::printf(
      "\n(write: formatting + buffered writes of every row, best of %d; '/ tick': the "
      "write cost over the baseline tick; read: ReadLog of the whole file)\n",
      reps);
  return 0;
}

BenchRegistrar bench("log", "Run-log formats: size per simulated second, write and read cost",
                     BenchLog);

}  // namespace
}  // namespace rapr::cli
