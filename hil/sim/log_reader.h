// TEMP log reader (issue 8's API, minimal): the lead's version replaces this file at merge.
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

struct LogTable {
  std::string path;                          ///< the file read
  std::vector<std::string> names;            ///< column names, file order
  std::vector<std::vector<double>> columns;  ///< columns[i][row]
  size_t rows() const { return columns.empty() ? 0 : columns[0].size(); }
  int index(const std::string& name) const;  ///< -1 when absent
  bool has(const std::string& name) const { return index(name) >= 0; }
  /// @throws LogReadError naming the file and the column when absent.
  const std::vector<double>& col(const std::string& name) const;
};

/// Reads a log file (.csv), or `DIR/log.csv` when given a run directory.
/// @throws LogReadError (missing file, bad header, a row with the wrong cell count or a non-number,
/// named by line).
LogTable ReadLog(const std::string& path_or_run_dir);

}  // namespace rapr::sim
