// Numeric comparison of two run logs (hil/sim/log_schema.h's columns, read with ReadLog): rows
// matched by `tick`, every column the two files share compared. The split logs (plant.csv,
// controller.csv) hold a subset of an in-process log's columns, so either compares with `rapr
// run`'s log.csv; at exact precision (`rapr run --log-exact`, the split logs, the reference run)
// a bitwise-equal run has max |diff| 0.
#pragma once

#include <string>
#include <vector>

namespace rapr::split {

struct LogComparison {
  bool ok = false;    ///< files read, same ticks, max_abs_diff <= tolerance
  std::string error;  ///< unreadable file, missing tick column, different row counts
  size_t rows = 0, columns = 0;
  double max_abs_diff = 0;  ///< over every shared column and row (NaN vs NaN: 0)
  std::string worst;        ///< "tau_cmd_q11_Nm at tick 123: a vs b"
};

/// Compares `candidate` with `reference`. Columns only in one file are ignored; `tick` must be in
/// both. `all_rows`: the candidate must have every reference row (false: a prefix, e.g. a run cut
/// short by a vanished peer). `ignore`: columns left out (e.g. `sync_seen`, which the in-process
/// run logs as 1 on every tick while a split plant logs whether a SYNC reached it). Never throws.
LogComparison CompareLogs(const std::string& reference, const std::string& candidate,
                          double tolerance, bool all_rows = true,
                          const std::vector<std::string>& ignore = {});

}  // namespace rapr::split
