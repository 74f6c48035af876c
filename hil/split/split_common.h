// Internal to hil/split: what both sides of a split run share before their session loops start.
#pragma once

#include <string>

#include "hil/sim/scenario.h"

namespace rapr::split::detail {

/// Loads the scenario (its robot files are validated by LoadScenario).
/// @return "" or the error message (a bad scenario or robot file: exit code 2 for the caller).
inline std::string LoadScenario(const std::string& scenario_file, const std::string& source_dir,
                                sim::Scenario* sc) {
  try {
    *sc = sim::LoadScenario(scenario_file, source_dir);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace rapr::split::detail
