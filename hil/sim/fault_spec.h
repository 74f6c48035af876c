// One entry of a scenario's `faults:` list (scenario.h parses it, faults.h injects it). Every
// fault acts through the path the real fault would take: the drives' fault path (0x2F00, their
// supply, their 0x6072), the drives' encoder sampling, the wire between the master and the drives
// (hil/bus/fault_transport.h), the drives' SYNC timing, the controller's cycle, the plant (MuJoCo
// body mass, a force on the handle). None is a special case in the controller.
#pragma once

#include <cstdint>
#include <string>

#include "plugin/robot/types.h"

namespace rapr::sim {

struct FaultSpec {
  enum class Kind {
    kDriveFault,       ///< `cause` overcurrent | overtemperature | i2t, or `code`: 0x2F00 write
    kDrivePowerLoss,   ///< the drive's supply: no frames, no torque; back = power-on (boot-up)
    kEncoderFreeze,    ///< the encoder sample holds its value (position; velocity 0)
    kEncoderNoise,     ///< Gaussian noise of `sigma_counts` on every sample
    kEncoderSpike,     ///< `counts` added to the samples of the fault's duration (default 1 tick)
    kEncoderJump,      ///< `counts` added from then on (a lost count / reference jump)
    kFrameLoss,        ///< frames of `frames` lost with probability `rate` (1: a burst)
    kFrameCorruption,  ///< one payload bit flipped in frames of `frames` with probability `rate`
    kBusOff,           ///< every frame to and from the leg's drives lost
    kSyncJitter,       ///< the drives' SYNC instants move by up to +-`jitter_us` (uniform)
    kSyncLoss,         ///< every SYNC lost
    kHeartbeatLoss,    ///< the master's (target master) or a drive's heartbeat lost
    kOverrun,          ///< the controller misses its deadline for `ticks` ticks
    kTorqueLimit,      ///< the drives' 0x6072 lowered to `max_torque_per_mille`
    kPayload,          ///< `mass_kg` added to the platform (MuJoCo body_mass at run time)
    kImpulse,          ///< `force_N` on the handle for the fault's duration (default 20 ms)
    kNan,              ///< NaN into `into`: encoder (the drive's sample) or target (controller)
  };
  Kind kind = Kind::kDriveFault;
  std::string key;              ///< e.g. faults[2] (messages, tables)
  std::string kind_name;        ///< as written
  std::string expect;           ///< the required reaction, as the scenario states it (tables)
  uint64_t start_tick = 1;      ///< first tick it acts on (row `tick`; 1 = the run's first tick)
  uint64_t duration_ticks = 0;  ///< 0: until the end of the run (one-shot kinds: see faults.h)
  /// Target: joint 0..8 (robot order, `joint:K` or its name), leg 0..2 (`leg:L`), all (-1 both),
  /// or the master (`master`).
  int joint = -1, leg = -1;
  bool master = false;
  uint32_t frame_classes = 0x1FF;  ///< kFrameLoss / kFrameCorruption (bus::ClassBit)
  double rate = 1.0;
  uint16_t code = 0;  ///< kDriveFault: EMCY code written to 0x2F00
  double counts = 0, sigma_counts = 0, jitter_us = 0;
  int ticks = 0;                                      ///< kOverrun
  int max_torque_per_mille = 0;                       ///< kTorqueLimit (0x6072, ‰ of rated)
  double mass_kg = 0;                                 ///< kPayload
  robot::Vector3d force_N = robot::Vector3d::Zero();  ///< kImpulse (world frame)
  bool nan_target = false;  ///< kNan: into the controller's target (else the encoder)
};

}  // namespace rapr::sim
