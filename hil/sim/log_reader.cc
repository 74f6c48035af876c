// TEMP log reader (fit branch); see log_reader.h.
#include "hil/sim/log_reader.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace rapr::sim {

int LogTable::index(const std::string& name) const {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  return -1;
}

const std::vector<double>& LogTable::col(const std::string& name) const {
  const int i = index(name);
  if (i < 0) throw LogReadError(path + ": no column '" + name + "'");
  return columns[i];
}

LogTable ReadLog(const std::string& arg) {
  LogTable t;
  struct stat st {};
  t.path = (stat(arg.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) ? arg + "/log.csv" : arg;
  std::ifstream in(t.path);
  if (!in) throw LogReadError(t.path + ": cannot open the log");
  std::string line;
  if (!std::getline(in, line) || line.empty()) throw LogReadError(t.path + ":1: empty file, no header");
  {
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) t.names.push_back(cell);
  }
  t.columns.assign(t.names.size(), {});
  for (int lineno = 2; std::getline(in, line); ++lineno) {
    if (line.empty()) continue;
    size_t c = 0;
    const char* s = line.c_str();
    while (true) {
      if (c >= t.names.size())
        throw LogReadError(t.path + ":" + std::to_string(lineno) + ": more cells than the header's " +
                           std::to_string(t.names.size()));
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(s, &end);
      if (end == s || (*end != ',' && *end != '\0' && *end != '\r'))
        throw LogReadError(t.path + ":" + std::to_string(lineno) + ": column '" + t.names[c] +
                           "': not a number");
      t.columns[c].push_back(v);
      ++c;
      if (*end != ',') break;
      s = end + 1;
    }
    if (c != t.names.size())
      throw LogReadError(t.path + ":" + std::to_string(lineno) + ": " + std::to_string(c) +
                         " cells, the header has " + std::to_string(t.names.size()));
  }
  return t;
}

}  // namespace rapr::sim
