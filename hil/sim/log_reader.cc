// TEMP log reader (issue 8's API, minimal, plain CSV only): the lead's version replaces it.
#include "hil/sim/log_reader.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace rapr::sim {

int LogTable::index(const std::string& name) const {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  return -1;
}

const std::vector<double>& LogTable::col(const std::string& name) const {
  int i = index(name);
  if (i < 0) throw LogReadError(path + ": no column '" + name + "'");
  return columns[i];
}

LogTable ReadLog(const std::string& path_or_run_dir) {
  namespace fs = std::filesystem;
  std::string path = path_or_run_dir;
  if (fs::is_directory(path)) path = (fs::path(path) / "log.csv").string();
  std::ifstream in(path);
  if (!in) throw LogReadError(path + ": cannot open the log");
  LogTable t;
  t.path = path;
  std::string line;
  if (!std::getline(in, line)) throw LogReadError(path + ":1: empty file, no header");
  {
    std::stringstream ss(line);
    std::string name;
    while (std::getline(ss, name, ',')) t.names.push_back(name);
  }
  if (t.names.empty()) throw LogReadError(path + ":1: bad header");
  t.columns.resize(t.names.size());
  size_t lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty()) continue;
    size_t c = 0;
    const char* p = line.c_str();
    while (true) {
      if (c >= t.names.size())
        throw LogReadError(path + ":" + std::to_string(lineno) + ": more cells than columns");
      char* end = nullptr;
      errno = 0;
      double v = std::strtod(p, &end);
      if (end == p || (*end != ',' && *end != '\0'))
        throw LogReadError(path + ":" + std::to_string(lineno) + ": cell " + std::to_string(c + 1) +
                           " (" + t.names[c] + ") is not a number");
      t.columns[c++].push_back(v);
      if (*end == '\0') break;
      p = end + 1;
    }
    if (c != t.names.size())
      throw LogReadError(path + ":" + std::to_string(lineno) + ": " + std::to_string(c) +
                         " cells, the header has " + std::to_string(t.names.size()));
  }
  return t;
}

}  // namespace rapr::sim
