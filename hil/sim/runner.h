// Runs a scenario headless in lockstep: MuJoCo plant + the rapr plugin (controller + drives) at the
// scenario's period, as fast as the machine allows. Writes DIR/log.csv (one row per tick, flushed
// so that an interruption leaves a complete log up to the last tick), DIR/log.json (sidecar:
// scenario, robot-file hash, versions, seed) and DIR/metrics.json.
#pragma once

#include <atomic>
#include <map>
#include <string>

#include "hil/sim/scenario.h"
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
};

struct RunResult {
  bool completed = false;  ///< false: interrupted or failed
  bool interrupted = false;
  std::string error;  ///< set when the run could not start or faulted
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
  rt::RtReport realtime;  ///< filled when RunOptions::realtime
};

/// @return the result; never throws for a bad model or a run-time fault (see `error`).
RunResult RunScenario(const Scenario& scenario, const RunOptions& options);

/// FNV-1a 64 of a file's bytes, hex ("" when unreadable): the robot-file hash in the sidecar.
std::string FileHash(const std::string& path);

}  // namespace rapr::sim
