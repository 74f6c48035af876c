#include "plugin/tick/drive_config.h"

#include "plugin/tick/controller_side.h"

namespace rapr::tick {

drives::CanopenDriveSystemConfig CanopenConfigFor(const robot::RobotDescription& robot,
                                                  int period_us) {
  const robot::ActuationDescription& act = robot.actuation;
  drives::CanopenDriveSystemConfig c;
  c.belt_ratio = act.belt_ratio;
  c.period_us = static_cast<uint32_t>(period_us);
  c.drive.motor.rated_torque_Nm = act.motor_rated_torque_Nm;
  c.drive.motor.peak_torque_Nm = act.motor_peak_torque_Nm;
  c.drive.motor.rotor_inertia_kgm2 = act.rotor_inertia_kgm2;
  const auto enc = tick::JointEncoders(robot);
  for (int k = 0; k < 9; ++k) c.encoder_zero_offset_rad[k] = enc[k].zero_offset_rad;
  return c;
}

drives::IdealDriveSystem::Config IdealDriveConfigFor(const robot::RobotDescription& robot,
                                                     int latency_cycles) {
  drives::IdealDriveSystem::Config c;
  c.peak_torque_Nm = robot.actuation.joint_peak_torque_Nm;
  c.encoders = tick::JointEncoders(robot);
  c.latency_cycles = latency_cycles;
  return c;
}

}  // namespace rapr::tick
