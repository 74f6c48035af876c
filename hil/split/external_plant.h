// `rapr plant --clock sync|wall`: the MuJoCo plant and the nine emulated SGD7S drives on the buses
// for ANY CANopen master -- no cycle markers (0x7F0/0x7F1), nothing but CiA 301/402 frames.
//
//   --clock sync  the physics advances one period per SYNC: a cycle is complete when the SYNC of
//                 that cycle has arrived on every bus (frames after a bus's SYNC wait in the
//                 transport until the cycle ran). Per cycle: every frame up to the SYNC to its
//                 drives (as they arrive) -> DriveBank::Process(period) -> [physics: mj_step] ->
//                 encoders sample -> SYNC TPDOs. Deterministic whatever the master's pace. Before
//                 the first SYNC the drives run on the wall clock (boot-up, heartbeat, SDO
//                 timeouts); once SYNC flows their time is SYNC time only.
//   --clock wall  2 kHz on absolute deadlines (hil/time Pacer, SCHED_FIFO and mlockall when
//                 permitted): every period the frames received so far go to the drives, then
//                 Process(period), [mj_step], sampling and the TPDOs due. The drives' own SYNC-loss
//                 (1.5 x 0x1006) and RPDO deadline (0x140x:5) timing run on that clock.
// In both, frames are handed to the drives as they arrive: NMT, heartbeat and SDO are answered at
// any time. The physics is frozen (the encoders read the initial pose) until the start condition
// holds (default: all nine drives in Operation enabled), then runs to the scenario's end.
// The run ends at the scenario's end, on an NMT Stop / Reset of all nodes after the physics
// started (the master's clean end, exit 0), or -- sync clock -- when no SYNC came for
// --peer-timeout-ms after the start (exit 4, the log is kept).
// Writes out_dir/plant.csv (the plant's log columns, exact), log.json, metrics.json, report.md as
// `rapr run` does, and commands.csv: per tick and drive the controlword, mode and target torque
// the drive ran the tick with (what `RunCommandReplay` replays through the in-process path).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "drives/sgd7s/sgd7s_node.h"
#include "hil/sim/session.h"
#include "hil/split/split_run.h"

namespace rapr::split {

enum class ExternalClock { kSync, kWall };
/// When the physics starts.
enum class PhysicsStart {
  kAllEnabled,  ///< every drive in Operation enabled (default)
  kAnyEnabled,  ///< one drive in Operation enabled
  kImmediate,   ///< with the first cycle
};

struct ExternalPlantOptions {
  SplitOptions split;  ///< buses, scenario, out_dir, peer_timeout_ms, start_timeout_ms, quiet, hub
  ExternalClock clock = ExternalClock::kSync;
  PhysicsStart start = PhysicsStart::kAllEnabled;
  drives::PdoProfile pdo_profile = drives::PdoProfile::kFd;
  /// More observers of the plant's session (tests: allocation counting on the plant's thread).
  std::vector<sim::SessionObserver*> observers;
};

struct ExternalPlantResult {
  SplitResult split;          ///< exit code, message, ticks, log path, real-time report (wall)
  uint64_t syncs = 0;         ///< SYNC cycles completed (all buses)
  uint64_t boot_syncs = 0;    ///< SYNC cycles before the physics started
  uint64_t frames_in = 0;     ///< frames received from the master
  std::string commands_path;  ///< commands.csv
};

/// Runs the plant for an external master. Never throws (hil/exit_codes.h in the result).
ExternalPlantResult RunExternalPlant(const ExternalPlantOptions& options);

/// Replays commands.csv of an external-master run through the project's in-process path: our
/// master (drives::MasterSide) boots the same nine drives on a MemoryBus
/// (drives::CanopenDriveSystem), then each tick writes the recorded joint torque (the recorded
/// target torque, per mille of rated, x rated x belt ratio) one cycle ahead (our master's RPDO is
/// applied at the next SYNC), and the plant steps as in the external run. Stops before the first
/// tick whose command our master cannot express (a controlword other than Enable operation, a
/// mode other than CST); the torque of the first tick must be 0 (our boot ends with 0).
/// Writes out_dir/plant.csv (same columns, exact). @return "" or the error; *ticks = rows.
std::string RunCommandReplay(const std::string& scenario_file, const std::string& source_dir,
                             const std::string& commands_csv, const std::string& out_dir,
                             drives::PdoProfile profile, uint64_t* ticks);

}  // namespace rapr::split
