// libFuzzer target: the scenario loader (hil/sim: LoadScenario). Any input either loads or throws
// ScenarioError naming the file; a loaded scenario has finite, non-negative phase durations.
#include <cmath>
#include <string>

#include "hil/fuzz/fuzz_common.h"
#include "hil/sim/scenario.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = rapr::fuzz::InputFile(data, size, "_scenario.yaml");
  try {
    rapr::sim::Scenario sc = rapr::sim::LoadScenario(path, RAPR_SOURCE_DIR);
    for (const auto& p : sc.phases)
      if (!(std::isfinite(p.duration_s) && p.duration_s >= 0)) std::abort();
  } catch (const rapr::sim::ScenarioError& e) {
    rapr::fuzz::CheckNames(e.what(), path);
  }
  return 0;
}
