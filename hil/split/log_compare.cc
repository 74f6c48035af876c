#include "hil/split/log_compare.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <vector>

#include "hil/sim/log_reader.h"

namespace rapr::split {

namespace {
std::string Num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}
}  // namespace

LogComparison CompareLogs(const std::string& reference, const std::string& candidate,
                          double tolerance, bool all_rows, const std::vector<std::string>& ignore) {
  LogComparison r;
  sim::LogTable a, b;
  try {
    a = sim::ReadLog(reference);
    b = sim::ReadLog(candidate);
  } catch (const sim::LogReadError& e) {
    r.error = e.what();
    return r;
  }
  if (!a.has("tick")) {
    r.error = a.path + ": no 'tick' column";
    return r;
  }
  if (!b.has("tick")) {
    r.error = b.path + ": no 'tick' column";
    return r;
  }
  std::vector<std::pair<size_t, size_t>> cols;  // (a, b)
  for (size_t j = 0; j < b.names.size(); ++j) {
    if (std::find(ignore.begin(), ignore.end(), b.names[j]) != ignore.end()) continue;
    const int i = a.index(b.names[j]);
    if (i >= 0) cols.push_back({static_cast<size_t>(i), j});
  }
  r.columns = cols.size();
  std::map<long long, size_t> row_of;
  const std::vector<double>& ta = a.col("tick");
  for (size_t i = 0; i < ta.size(); ++i) row_of[std::llround(ta[i])] = i;
  const std::vector<double>& tb = b.col("tick");
  for (size_t k = 0; k < tb.size(); ++k) {
    const long long tick = std::llround(tb[k]);
    auto it = row_of.find(tick);
    if (it == row_of.end()) {
      r.error = b.path + ": tick " + std::to_string(tick) + " is not in " + a.path;
      return r;
    }
    for (auto [ca, cb] : cols) {
      const double va = a.columns[ca][it->second], vb = b.columns[cb][k];
      // Equal values (infinities included) and NaN vs NaN: 0; NaN vs a number: infinite.
      const double diff = (va == vb || (std::isnan(va) && std::isnan(vb))) ? 0.0
                          : (std::isnan(va) || std::isnan(vb))
                              ? std::numeric_limits<double>::infinity()
                              : std::abs(va - vb);
      if (diff > r.max_abs_diff || (r.worst.empty() && diff > 0)) {
        r.max_abs_diff = diff;
        r.worst =
            b.names[cb] + " at tick " + std::to_string(tick) + ": " + Num(va) + " vs " + Num(vb);
      }
    }
    ++r.rows;
  }
  if (all_rows && b.rows() != a.rows())
    r.error = b.path + ": " + std::to_string(b.rows()) + " rows, " + a.path + ": " +
              std::to_string(a.rows());
  r.ok = r.error.empty() && r.max_abs_diff <= tolerance;
  return r;
}

}  // namespace rapr::split
