// The in-process HIL run of a scenario (HilPlugin::Compute inside mjcb_control with
// CanopenDriveSystem, set up exactly as hil/sim/runner.cc does for `drives: canopen`), logged at
// full precision (%.17g) with the columns of the split logs: the reference the split runs are
// compared with to 1e-9 (runner.cc's own log.csv is rounded to 4-9 significant digits).
#pragma once

#include <string>

namespace rapr::split {

/// Writes out_dir/plant.csv and out_dir/controller.csv. Returns "" or the error. Never throws.
std::string RunInProcessReference(const std::string& scenario_file, const std::string& source_dir,
                                  const std::string& out_dir);

}  // namespace rapr::split
