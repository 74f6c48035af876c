// Options of `rapr bench` that select what some benchmarks run (set by hil/cli/cmd_bench.cc before
// the benchmarks run; read by the benchmarks that use them).
#pragma once

#include <cstdint>

#include <string>

namespace rapr::cli {

struct BenchOptions {
  /// `rapr bench hil --drives`: all (ideal, CANopen without and with acceptance filters), ideal,
  /// canopen (only the configuration `drives: canopen` runs), or scene (only the formulations).
  std::string drives = "all";
  /// `rapr bench realtime --dds`: the split pair as two processes over Cyclone DDS as well.
  bool dds = false;
};

/// `rapr bench realtime --dds` (hil/cli/cmd_bench_realtime_dds.cc): 0 ok, 1 a run failed.
/// `inproc_sync_to_feedback_p50_ns`: the in-process split pair's SYNC -> last feedback median of
/// the same run (the baseline of the DDS figures; <= 0: none).
int BenchRealtimeDds(int scale, int64_t inproc_sync_to_feedback_p50_ns = 0);

inline BenchOptions& GetBenchOptions() {
  static BenchOptions o;
  return o;
}

}  // namespace rapr::cli
