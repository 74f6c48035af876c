// Internal to hil/split: what both sides of a split run share (drive configuration as the
// in-process runner builds it, log helpers).
#pragma once

#include <cstdio>
#include <string>

#include "drives/canopen_drive_system.h"
#include "plugin/robot/robot_description.h"

namespace rapr::split::detail {

/// The drive/master configuration of hil/sim/runner.cc for `drives: canopen`.
inline drives::CanopenDriveSystemConfig DriveConfig(const robot::RobotDescription& robot,
                                                    int period_us) {
  const robot::ActuationDescription& act = robot.actuation;
  drives::CanopenDriveSystemConfig c;
  c.belt_ratio = act.belt_ratio;
  c.period_us = static_cast<uint32_t>(period_us);
  c.drive.motor.rated_torque_Nm = act.motor_rated_torque_Nm;
  c.drive.motor.peak_torque_Nm = act.motor_peak_torque_Nm;
  c.drive.motor.rotor_inertia_kgm2 = act.rotor_inertia_kgm2;
  return c;
}

inline const char* const kJointNames[9] = {"q11", "q12", "q13", "q21", "q22",
                                           "q23", "q31", "q32", "q33"};

inline void Names9(FILE* f, const char* prefix, const char* unit) {
  for (const char* j : kJointNames) std::fprintf(f, ",%s_%s_%s", prefix, j, unit);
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
