#include "hil/sim/runner.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "hil/sim/fault_metrics.h"
#include "hil/sim/faults.h"
#include "hil/sim/inprocess_driver.h"
#include "hil/sim/metrics.h"
#include "hil/sim/run_log.h"
#include "hil/time/rt_report_json.h"

namespace rapr::sim {

std::string FileHash(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return "";
  uint64_t h = 1469598103934665603ull;
  char c;
  while (f.get(c)) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

namespace {

using json = nlohmann::json;

// Progress: a bar on a terminal, a line every 10 % otherwise.
class Progress final : public SessionObserver {
 public:
  Progress(bool on, const std::string& name, uint64_t total)
      : on_(on && total > 0), tty_(on_ && isatty(fileno(stderr))), name_(name), total_(total) {}
  ~Progress() {
    if (tty_ && last_ >= 0) std::fprintf(stderr, "\n");
  }
  void OnTick(Session& s, const TickRow& row) noexcept override {
    Update(s.tick(), row.time_after_s);
  }
  void Update(uint64_t done, double t) noexcept {
    if (!on_) return;
    int pct = static_cast<int>(100.0 * done / total_);
    if (tty_ && pct != last_) {
      std::fprintf(stderr, "\r[%-25.*s] %3d%%  t = %6.2f s", pct / 4, "#########################",
                   pct, t);
    } else if (!tty_ && pct / 10 != last_ / 10) {
      std::fprintf(stderr, "%s: %d%% (t = %.2f s)\n", name_.c_str(), pct, t);
    }
    last_ = pct;
  }

 private:
  bool on_, tty_;
  std::string name_;
  uint64_t total_;
  int last_ = -1;
};

}  // namespace

RunResult RunScenario(const Scenario& sc, const RunOptions& opt) {
  RunResult res;
  namespace fs = std::filesystem;
  std::string e;
  std::error_code ec;
  if (opt.write_log) fs::create_directories(opt.out_dir, ec);
  std::unique_ptr<InProcessDriver> driver =
      InProcessDriver::Create(sc, opt.write_log ? opt.out_dir : "", &e);
  if (!driver) {
    res.error = e;
    return res;
  }
  res.warnings = driver->plant()->warnings();
  for (const std::string& w : res.warnings) std::fprintf(stderr, "rapr: warning: %s\n", w.c_str());
  plugin::HilPlugin* P = driver->plant()->plugin();
  const std::string plant_scene = driver->plant()->scene_file();

  // Each robot file hashed once (sidecar and report.md).
  const std::string controller_hash = FileHash(sc.robot_file);
  const std::string plant_hash = FileHash(sc.plant_robot_file);
  Session session(sc, driver.get());
  RunLog log;
  if (opt.write_log) {
    RunLogOptions lo;
    lo.dir = opt.out_dir;
    lo.zstd = opt.log_zstd;
    lo.writer.sides = LogSides::kAll;
    lo.writer.precision = opt.log_precision;
    lo.writer.every_n_ticks = opt.log_every_n_ticks;
    lo.qpos_every_n_ticks = opt.log_qpos_every_n_ticks;
    if (!log.Open(lo, robot::JointNames(P->robot()), driver->plant()->model()->nq, &res.error)) {
      res.log_error = res.error;  // an environment error (exit 3), not bad input
      return res;
    }
    res.log_path = log.path();
    json side = {{"scenario", sc.name},
                 {"scenario_file", sc.file},
                 {"description", sc.description},
                 {"robot_file", sc.robot_file},
                 {"robot_file_fnv1a64", controller_hash},
                 {"controller_robot_file", sc.robot_file},
                 {"controller_robot_file_fnv1a64", controller_hash},
                 {"plant_robot_file", sc.plant_robot_file},
                 {"plant_robot_file_fnv1a64", plant_hash},
                 {"scene_file", plant_scene},
                 {"scene_file_fnv1a64", FileHash(plant_scene)},
                 {"scene_generated", sc.scene_file.empty()},
                 {"rapr_bench_version", RAPR_VERSION_STR},
                 {"mujoco_version", mj_version()},
                 {"seed", sc.seed},
                 {"period_us", sc.period_us},
                 {"substeps", sc.substeps},
                 {"drives", sc.drives},
                 {"log_file", fs::path(log.path()).filename().string()},
                 {"log_every_n_ticks", opt.log_every_n_ticks},
                 {"log_precision", opt.log_precision == LogPrecision::kExact ? "exact" : "compact"},
                 {"qpos_file", opt.log_qpos_every_n_ticks > 0
                                   ? json(fs::path(log.qpos_path()).filename().string())
                                   : json(nullptr)},
                 {"qpos_every_n_ticks", opt.log_qpos_every_n_ticks},
                 {"columns_units", "in the CSV header names (hil/sim/log_schema.h)"}};
    std::ofstream(fs::path(opt.out_dir) / "log.json") << side.dump(2) << "\n";
    session.AddObserver(&log);
  }
  const double T = sc.period_us * 1e-6;
  RunMetrics metrics(sc, P->robot().home, T);
  session.AddObserver(&metrics);
  Progress progress(opt.progress, sc.name, session.total_ticks());
  session.AddObserver(&progress, 20);
  std::unique_ptr<FaultMetrics> fault_metrics;
  if (FaultInjection* f = driver->plant()->faults()) {
    fault_metrics = std::make_unique<FaultMetrics>(*f);
    session.AddObserver(fault_metrics.get());
  }
  for (const auto& [o, n] : opt.observers) session.AddObserver(o, n);

  SessionOptions so;
  so.stop = opt.stop;
  so.realtime = opt.realtime;
  SessionResult sr = session.Run(so);
  res.realtime = std::move(sr.realtime);
  res.interrupted = sr.interrupted;
  if (sr.failed) res.error = sr.error;
  if (opt.write_log) {
    std::string le;
    if (!log.Close(&le)) {
      res.log_error = le;
      if (res.error.empty()) res.error = le;
    }
  }
  res.wall_time_s = sr.wall_time_s;
  res.sim_time_s = sr.sim_time_s;
  res.ticks = sr.ticks;
  const bool stopped = !sr.completed;
  res.metrics = metrics.Finish();
  auto& M = res.metrics;
  if (fault_metrics) {
    for (const auto& [k, v] : fault_metrics->Finish()) M[k] = v;
    res.fault_reaction = fault_metrics->reaction();
  }
  res.assertions_hold = true;
  for (const Assertion& a : sc.assertions) {
    RunResult::Check c{a.metric, NAN, a.min, a.max, false};
    auto it = M.find(a.metric);
    if (it != M.end()) {
      c.value = it->second;
      c.pass = c.value >= a.min && c.value <= a.max;
    }
    res.assertions_hold &= c.pass;
    res.checks.push_back(c);
  }
  res.completed = !stopped && res.error.empty();
  if (opt.write_log) {
    json mj;
    for (auto& [k, v] : M) mj["metrics"][k] = v;
    json checks = json::array();
    for (auto& c : res.checks)
      checks.push_back({{"metric", c.metric},
                        {"value", c.value},
                        {"min", std::isfinite(c.min) ? json(c.min) : json(nullptr)},
                        {"max", std::isfinite(c.max) ? json(c.max) : json(nullptr)},
                        {"pass", c.pass}});
    mj["assertions"] = checks;
    mj["assertions_hold"] = res.assertions_hold;
    mj["completed"] = res.completed;
    mj["interrupted"] = res.interrupted;
    mj["error"] = res.error;
    mj["scenario"] = sc.name;
    mj["sim_time_s"] = res.sim_time_s;
    mj["wall_time_s"] = res.wall_time_s;
    mj["real_time_factor"] = res.wall_time_s > 0 ? res.sim_time_s / res.wall_time_s : 0;
    if (opt.realtime) {
      mj["realtime"] = time::RtReportJson(res.realtime, "tick_us");
    }
    res.metrics_path = (fs::path(opt.out_dir) / "metrics.json").string();
    std::ofstream(res.metrics_path) << mj.dump(2) << "\n";
    // A human-readable report beside the machine-readable files.
    std::ofstream md(fs::path(opt.out_dir) / "report.md");
    md << "# rapr run: " << sc.name << "\n\n"
       << sc.description << "\n\n"
       << "- scenario file: `" << sc.file << "`\n- controller robot file: `" << sc.robot_file
       << "` (fnv1a64 " << controller_hash << ")\n- plant robot file: `" << sc.plant_robot_file
       << "` (fnv1a64 " << plant_hash << ")\n- drives: " << sc.drives << "\n- " << res.ticks
       << " ticks of " << sc.period_us << " us, " << res.sim_time_s << " s simulated in "
       << res.wall_time_s << " s\n- result: "
       << (res.completed ? (res.assertions_hold ? "assertions hold" : "ASSERTIONS FAILED")
                         : (res.interrupted ? "interrupted" : "error: " + res.error))
       << "\n\n| assertion | value | min | max | |\n|---|---|---|---|---|\n";
    for (const auto& c : res.checks)
      md << "| " << c.metric << " | " << c.value << " | " << c.min << " | " << c.max << " | "
         << (c.pass ? "ok" : "**FAILED**") << " |\n";
    md << "\n| metric | value |\n|---|---|\n";
    for (const auto& [k, v] : M) md << "| " << k << " | " << v << " |\n";
    md << "\nPer-tick log: `" << fs::path(res.log_path).filename().string()
       << "` (units in the column names), sidecar `log.json`.\n";
  }
  return res;
}

}  // namespace rapr::sim
