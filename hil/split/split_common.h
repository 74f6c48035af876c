// Internal to hil/split: what both sides of a split run share (log helpers). The drive
// configuration and the operator are hil/sim/hil_session.h's, as the in-process runner uses them.
#pragma once

#include <cstdio>
#include <string>

#include "drives/canopen_drive_system.h"
#include "hil/sim/scenario.h"
#include "plugin/robot/robot_description.h"

namespace rapr::split::detail {

/// Loads the scenario and its robot file (what both sides need first).
/// @return "" or the error message (a bad scenario or robot file: exit code 2 for the caller).
inline std::string LoadScenarioAndRobot(const std::string& scenario_file,
                                        const std::string& source_dir, sim::Scenario* sc,
                                        robot::RobotDescription* robot) {
  try {
    *sc = sim::LoadScenario(scenario_file, source_dir);
    *robot = robot::LoadRobotDescription(sc->robot_file);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

/// Nine CSV column names <prefix>_<joint>_<unit>, joints as the robot file names them.
inline void Names9(FILE* f, const std::array<std::string, 9>& joints, const char* prefix,
                   const char* unit) {
  for (const std::string& j : joints) std::fprintf(f, ",%s_%s_%s", prefix, j.c_str(), unit);
}
inline void PoseNames(FILE* f, const char* p) {
  std::fprintf(f, ",%s_x_m,%s_y_m,%s_z_m,%s_qw,%s_qx,%s_qy,%s_qz", p, p, p, p, p, p, p);
}
inline void WritePose(FILE* f, const robot::Pose& p) {
  Eigen::Vector4d q = p.quaternion_wxyz();
  std::fprintf(f, ",%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g", p.p_WP_W.x(), p.p_WP_W.y(),
               p.p_WP_W.z(), q[0], q[1], q[2], q[3]);
}

}  // namespace rapr::split::detail
