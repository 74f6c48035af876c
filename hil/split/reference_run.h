// The in-process HIL run of a scenario (`rapr run`'s session loop with the in-process driver: the
// plugin inside mjcb_control with the scenario's drives) logged with every column at exact
// (round-trip) precision: the reference the split runs are compared with, bitwise.
#pragma once

#include <string>

namespace rapr::split {

/// Writes out_dir/log.csv (every column, exact numbers) and its sidecar. Returns "" or the error.
/// Never throws.
std::string RunInProcessReference(const std::string& scenario_file, const std::string& source_dir,
                                  const std::string& out_dir);

}  // namespace rapr::split
