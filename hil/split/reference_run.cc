#include "hil/split/reference_run.h"

#include "hil/sim/runner.h"

namespace rapr::split {

std::string RunInProcessReference(const std::string& scenario_file, const std::string& source_dir,
                                  const std::string& out_dir) {
  sim::Scenario sc;
  try {
    sc = sim::LoadScenario(scenario_file, source_dir);
  } catch (const std::exception& e) {
    return e.what();
  }
  sim::RunOptions o;
  o.out_dir = out_dir;
  o.progress = false;
  o.log_precision = sim::LogPrecision::kExact;
  const sim::RunResult r = sim::RunScenario(sc, o);
  if (!r.error.empty()) return r.error;
  return "";
}

}  // namespace rapr::split
