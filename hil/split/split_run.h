// `rapr plant` and `rapr controller`: the HIL loop of a scenario split into two processes that talk
// only CANopen over real buses (SocketCAN, Cyclone DDS) or in-process buses.
//
// Plant: MuJoCo (the scenario's scene and operator forces) and the nine emulated SGD7S drives.
// Controller: the CANopen master and plugin::ControllerSide (the scenario's phases: mode per phase,
// the task-mode Trajectory target). Per HIL tick k (lockstep, the order of HilPlugin::Compute with
// CanopenDriveSystem, so that the numbers equal the in-process `rapr run`):
//   controller: wait plant marker k-1 -> master OnFrame (bus 0, 1, 2) -> EndCycle -> feedback ->
//               ControllerSide::Tick -> SetCommand -> BeginCycle (SYNC + RPDOs) -> marker k
//   plant:      wait controller marker k -> drives OnFrame -> Process (torque) -> ctrl -> mj_step
//               -> sample encoders (SamplePlant) -> TPDOs -> marker k
// Boot (NMT reset, identity, SDO configuration, NMT start, 402 walk) runs the same exchange with
// the physics frozen, as CanopenDriveSystem::Reset does (the drives sample a zero joint state).
//
// Peer loss (lockstep: no marker within peer_timeout_ms wall clock; real time: 20 cycles without
// the peer's frames): the plant keeps running its drives and physics without SYNC for
// `loss_cycles` cycles -- every drive detects SYNC loss (> 1.5 x 0x1006 = 2 cycles), faults with
// EMCY 0x8100 and applies zero torque -- logs them and exits kExitPeerLost; the controller runs
// master cycles without TPDOs -- the master quick-stops every drive (kSafeStop, "TPDO missing")
// after max_missed_tpdo_cycles + 1 = 3 cycles -- logs them and exits kExitPeerLost.
//
// Faults (a scenario's `faults:`, lockstep, three buses for the wire faults): the plant injects the
// drive-side and plant faults, the controller the overrun and NaN targets, and each side's sending
// endpoints go through bus::FaultTransport (hil/sim/faults.h has the split of the list); each side
// writes its half of the fault metrics next to its log (split_faults.h).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hil/bus/bus_spec.h"
#include "hil/exit_codes.h"
#include "hil/sim/session.h"
#include "hil/time/realtime.h"

namespace rapr::split {

using ::rapr::kExitPeerLost;  // hil/exit_codes.h

struct SplitOptions {
  std::vector<std::string> buses;  ///< --bus specs (default three DDS buses leg0..leg2)
  std::string scenario_file;
  std::string source_dir;  ///< repository root (default robot and scene)
  std::string out_dir = "runs/split";
  int peer_timeout_ms = 1000;    ///< lockstep: wall-clock wait for the peer's cycle
  int start_timeout_ms = 30000;  ///< waiting for the peer to appear
  int loss_cycles = 20;          ///< cycles run after a peer loss (safe stop), logged
  int64_t die_at_tick = -1;      ///< test hook: SIGKILL ourselves at this tick (a vanished peer)
  bool realtime = false;         ///< 2 kHz absolute deadlines (controller), SYNC-driven plant
  bool quiet = false;
  bus::InProcessHub* hub = nullptr;  ///< inproc buses (both sides in one process)
  /// More observers of the plant's / the controller's session (tests: allocation counting on the
  /// side's thread). Not owned.
  std::vector<sim::SessionObserver*> plant_observers, controller_observers;
};

struct SplitResult {
  int exit_code = 0;
  std::string message;  ///< one-line summary or the error
  uint64_t ticks = 0;   ///< HIL ticks run (logged rows, safe-stop rows included)
  uint64_t boot_cycles = 0;
  bool peer_lost = false;
  int64_t loss_detected_tick = -1;  ///< last tick with the peer, when lost
  int safe_stop_cycles = -1;        ///< cycles from the loss to the safe stop (drives / master)
  std::string log_path;
  ::rapr::time::RtReport rt;  ///< real time only
};

/// Runs the plant side. Never throws; errors are in the result (hil/exit_codes.h: 2 bad input, 3
/// environment, 4 peer lost).
SplitResult RunPlant(const SplitOptions& options);
/// Runs the controller side. Never throws.
SplitResult RunController(const SplitOptions& options);
/// Both sides in two threads of this process over in-process buses `inproc:leg0..2` (or `buses`).
/// out_dir/plant.csv and out_dir/controller.csv.
SplitResult RunInProcessPair(const SplitOptions& options);

}  // namespace rapr::split
