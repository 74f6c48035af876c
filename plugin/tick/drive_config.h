// The drives' configurations from a robot file (belt ratio, motor figures, torque limits, encoder
// zero offsets): the only place the HIL builds them, so no robot figure is a literal elsewhere.
#pragma once

#include "drives/canopen_drive_system.h"
#include "drives/ideal_drive.h"
#include "plugin/robot/robot_description.h"

namespace rapr::tick {

/// The emulated CANopen drives and master for `robot` (the plant's robot file: its encoder zero
/// offsets are the drives').
drives::CanopenDriveSystemConfig CanopenConfigFor(const robot::RobotDescription& robot,
                                                  int period_us);

/// The ideal drive for `robot` (joint peak torque, the encoders with the file's zero offsets).
drives::IdealDriveSystem::Config IdealDriveConfigFor(const robot::RobotDescription& robot,
                                                     int latency_cycles);

}  // namespace rapr::tick
