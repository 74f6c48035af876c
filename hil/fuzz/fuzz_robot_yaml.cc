// libFuzzer target: the robot file loader (plugin/robot: ParseRobotDescription). Any input either
// loads or throws RobotFileError naming the file; a loaded robot's numbers are finite.
#include <cmath>
#include <string>

#include "hil/fuzz/fuzz_common.h"
#include "plugin/robot/robot_description.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    rapr::robot::RobotDescription d = rapr::robot::ParseRobotDescription(text, "fuzz.yaml");
    if (!std::isfinite(d.home.p_WP_W.norm())) std::abort();  // validated: finite home pose
  } catch (const rapr::robot::RobotFileError& e) {
    rapr::fuzz::CheckNames(e.what(), "fuzz.yaml");
  }
  return 0;
}
