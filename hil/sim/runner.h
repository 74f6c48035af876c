// `rapr run`: one scenario headless, in-process, in lockstep (or paced to real time): the session
// loop (session.h) with the in-process driver and the standard observers (metrics, log, progress).
// Writes DIR/log.csv[.zst] (log_schema.h's columns; complete up to the last flush after a crash,
// up to the last tick after an interruption), DIR/qpos.csv[.zst] (optional), DIR/log.json
// (sidecar: scenario, the plant's and the controller's robot files with their hashes, scene,
// versions, seed, log format), DIR/metrics.json and DIR/report.md.
#pragma once

#include <atomic>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "hil/sim/log_schema.h"
#include "hil/sim/scenario.h"
#include "hil/sim/session.h"
#include "hil/time/realtime.h"

namespace rapr::sim {

struct RunOptions {
  std::string out_dir = "runs/last";
  bool progress = true;  ///< progress bar on a terminal, plain lines otherwise
  bool write_log = true;
  const std::atomic<bool>* stop = nullptr;  ///< set (e.g. by SIGINT) to stop at the next tick
  /// Pace the ticks to absolute wall-clock deadlines (period_us) instead of running as fast as
  /// possible; SCHED_FIFO and mlockall when permitted. Timing figures go to RunResult::realtime.
  bool realtime = false;
  // The log.
  int log_every_n_ticks = 1;  ///< decimation of log.csv (metrics always see every tick)
  bool log_zstd = false;      ///< log.csv.zst (and qpos.csv.zst) instead of .csv
  LogPrecision log_precision = LogPrecision::kCompact;
  int log_qpos_every_n_ticks = 0;  ///< > 0: qpos.csv every N ticks
  /// More observers (reports, fault injectors, tests), each with its every-N-ticks.
  std::vector<std::pair<SessionObserver*, int>> observers;
};

struct RunResult {
  bool completed = false;  ///< false: interrupted or failed
  bool interrupted = false;
  std::string
      error;  ///< set when the run could not start, faulted, or its log could not be written
  std::string log_error;  ///< the log could not be written (full disk, ...): rows before it stay
  std::map<std::string, double> metrics;
  struct Check {
    std::string metric;
    double value, min, max;
    bool pass;
  };
  std::vector<Check> checks;
  bool assertions_hold = false;
  double wall_time_s = 0, sim_time_s = 0;
  uint64_t ticks = 0;
  std::string log_path, metrics_path;
  std::vector<std::string> warnings;  ///< e.g. scene settings the scenario overrides
  time::RtReport realtime;            ///< filled when RunOptions::realtime
  /// Fault runs: what reacted first to the injected fault (fault_metrics.h), "" when nothing did.
  std::string fault_reaction;
};

/// @return the result; never throws for a bad model or a run-time fault (see `error`).
RunResult RunScenario(const Scenario& scenario, const RunOptions& options);

/// FNV-1a 64 of a file's bytes, hex ("" when unreadable): the robot-file hash in the sidecar.
std::string FileHash(const std::string& path);

}  // namespace rapr::sim
