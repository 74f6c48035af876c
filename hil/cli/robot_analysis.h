// Shared helpers of the command families: loading the robot file with the CLI's error contract.
#pragma once

#include <string>

#include "hil/cli/command_registry.h"
#include "plugin/robot/robot_description.h"

namespace rapr::cli {

/// Loads the robot file; a bad file ends `rapr` with exit 2 and a message naming the file and key.
inline robot::RobotDescription LoadRobotOrExit(const std::string& path) {
  try {
    return robot::LoadRobotDescription(path);
  } catch (const robot::RobotFileError& e) {
    throw Exit{kExitBadInput, e.what()};
  }
}

}  // namespace rapr::cli
