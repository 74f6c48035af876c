#include "hil/split/log_compare.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

namespace rapr::split {

namespace {

struct Csv {
  std::vector<std::string> names;
  std::vector<std::vector<std::string>> rows;
};

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

bool Read(const std::string& path, Csv* csv, std::string* error) {
  std::ifstream f(path);
  if (!f) {
    *error = path + ": cannot read";
    return false;
  }
  std::string line;
  if (!std::getline(f, line)) {
    *error = path + ": empty (no header)";
    return false;
  }
  csv->names = Split(line);
  int n = 1;
  while (std::getline(f, line)) {
    ++n;
    if (line.empty()) continue;
    csv->rows.push_back(Split(line));
    if (csv->rows.back().size() != csv->names.size()) {
      *error = path + ":" + std::to_string(n) + ": " + std::to_string(csv->rows.back().size()) +
               " cells, the header has " + std::to_string(csv->names.size());
      return false;
    }
  }
  return true;
}

// runner.cc's printf format of a column.
const char* RunnerFormat(const std::string& c) {
  auto starts = [&](const char* p) { return c.rfind(p, 0) == 0; };
  if (c == "time_s") return "%.6f";
  if (c == "tick" || c == "phase" || c == "mode" || c == "controller_flags" ||
      c == "drive_fault_mask")
    return "%.0f";
  if (c == "saturation_scale") return "%.6g";
  if (starts("q_meas") || starts("q_true") || starts("p_")) return "%.9g";
  if (starts("qdot_est") || starts("tau_")) return "%.7g";
  if (starts("ft_") || starts("op_")) return "%.6g";
  if (c == "closure_violation_m") return "%.4g";
  return nullptr;
}

}  // namespace

LogComparison CompareLogs(const std::string& reference, const std::string& candidate,
                          double tolerance, bool runner_format, bool all_rows) {
  LogComparison r;
  Csv a, b;
  if (!Read(reference, &a, &r.error) || !Read(candidate, &b, &r.error)) return r;
  std::map<std::string, size_t> ia;
  for (size_t i = 0; i < a.names.size(); ++i) ia[a.names[i]] = i;
  std::vector<std::pair<size_t, size_t>> cols;  // (a, b)
  for (size_t j = 0; j < b.names.size(); ++j) {
    auto it = ia.find(b.names[j]);
    if (it != ia.end()) cols.push_back({it->second, j});
  }
  if (!ia.count("tick")) {
    r.error = reference + ": no 'tick' column";
    return r;
  }
  r.columns = cols.size();
  // Rows by tick.
  std::map<long, size_t> row_of;
  const size_t ta = ia["tick"];
  for (size_t i = 0; i < a.rows.size(); ++i)
    row_of[std::strtol(a.rows[i][ta].c_str(), nullptr, 10)] = i;
  size_t tb = b.names.size();
  for (size_t j = 0; j < b.names.size(); ++j)
    if (b.names[j] == "tick") tb = j;
  if (tb == b.names.size()) {
    r.error = candidate + ": no 'tick' column";
    return r;
  }
  for (const auto& row : b.rows) {
    const long tick = std::strtol(row[tb].c_str(), nullptr, 10);
    auto it = row_of.find(tick);
    if (it == row_of.end()) {
      r.error = candidate + ": tick " + std::to_string(tick) + " is not in " + reference;
      return r;
    }
    const auto& ra = a.rows[it->second];
    for (auto [ca, cb] : cols) {
      char* end = nullptr;
      const double va = std::strtod(ra[ca].c_str(), &end);
      if (end == ra[ca].c_str()) continue;  // text column (e.g. master_state)
      const double vb = std::strtod(row[cb].c_str(), nullptr);
      const double diff = std::isnan(va) && std::isnan(vb) ? 0 : std::abs(va - vb);
      if (!(diff <= r.max_abs_diff)) {
        r.max_abs_diff = diff;
        r.worst =
            b.names[cb] + " at tick " + std::to_string(tick) + ": " + ra[ca] + " vs " + row[cb];
      }
      if (runner_format) {
        if (const char* fmt = RunnerFormat(b.names[cb])) {
          char buf[64];
          std::snprintf(buf, sizeof buf, fmt, vb);
          if (ra[ca] != buf) {
            if (r.text_mismatches == 0 && r.worst.find("(text)") == std::string::npos)
              r.worst += "; first text mismatch " + b.names[cb] + " at tick " +
                         std::to_string(tick) + ": " + ra[ca] + " vs " + buf + " (text)";
            ++r.text_mismatches;
          }
        }
      }
    }
    ++r.rows;
  }
  if (all_rows && b.rows.size() != a.rows.size())
    r.error = candidate + ": " + std::to_string(b.rows.size()) + " rows, " + reference + ": " +
              std::to_string(a.rows.size());
  // runner.cc's log is rounded to its print precision: there the text comparison decides.
  r.ok = r.error.empty() && (runner_format ? r.text_mismatches == 0 : r.max_abs_diff <= tolerance);
  return r;
}

}  // namespace rapr::split
