// The one reader of a run's logs (log_schema.h's columns, log_writer.h's formats): what fitting,
// reports, `rapr split compare` and the tests read logs with.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace rapr::sim {

/// A log that cannot be used: what() = "FILE:LINE: problem" or "FILE: no column 'NAME'".
class LogReadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A log read into memory, column by column.
struct LogTable {
  std::string path;                          ///< the file read
  std::vector<std::string> names;            ///< column names, file order
  std::vector<std::vector<double>> columns;  ///< columns[i][row]
  /// What the reader tolerated: a torn final row (no newline: a run killed or out of disk
  /// mid-write) dropped, a zstd stream without its frame end (the writer never closed it).
  std::vector<std::string> warnings;

  size_t rows() const { return columns.empty() ? 0 : columns[0].size(); }
  /// -1 when absent.
  int index(const std::string& name) const;
  bool has(const std::string& name) const { return index(name) >= 0; }
  /// @throws LogReadError naming the file and the column when absent.
  const std::vector<double>& col(const std::string& name) const;
};

/// Reads a log file (`.csv`, or `.csv.zst` zstd-compressed), or `DIR/log.csv[.zst]` when given a
/// run directory. Every cell must be a number ("nan" and "inf" are numbers). A log cut short by a
/// crash or a full disk is read up to its last whole row: a final row without its newline is
/// dropped with a warning in LogTable::warnings (crash safety: log_writer.h states the bound).
/// @throws LogReadError on a missing or unreadable file, a corrupt zstd stream, an empty or
///         duplicated header name, a row with the wrong number of cells or a cell that is not a
///         number (naming the line and the column).
LogTable ReadLog(const std::string& path_or_run_dir);

/// The path ReadLog reads for a run directory or file (the file itself when not a directory).
std::string ResolveLogPath(const std::string& path_or_run_dir, const std::string& stem = "log");

}  // namespace rapr::sim
