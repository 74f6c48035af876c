// Numeric comparison of a split run's CSV logs with an in-process log (hil/sim/runner.cc's
// log.csv, or the full-precision reference of reference_run.h): rows matched by `tick`, every
// column the two files share compared.
#pragma once

#include <string>

namespace rapr::split {

struct LogComparison {
  bool ok = false;    ///< files read, same ticks, max_abs_diff <= tolerance
  std::string error;  ///< unreadable file, missing tick column, different row counts
  size_t rows = 0, columns = 0;
  double max_abs_diff = 0;  ///< over every shared numeric column and row
  std::string worst;        ///< "tau_cmd_q11_Nm at tick 123: a vs b"
  /// With `runner_format`: values of `candidate` printed with runner.cc's printf format per column
  /// that differ from the reference's text (0 = identical to the printed precision).
  size_t text_mismatches = 0;
};

/// Compares `candidate` (a split log) with `reference`. Columns only in one file are ignored;
/// `tick` must be in both. `runner_format`: the reference is runner.cc's log.csv (limited
/// precision): count text mismatches after reprinting, and `ok` means none (max_abs_diff is then
/// bounded by the reference's rounding). `all_rows`: the candidate must have every reference row
/// (false: a prefix, e.g. a run cut short by a vanished peer). Never throws.
LogComparison CompareLogs(const std::string& reference, const std::string& candidate,
                          double tolerance, bool runner_format, bool all_rows = true);

}  // namespace rapr::split
