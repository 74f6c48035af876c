// The one HIL loop of the bench. `rapr run` (in-process: plant, drives and controller in one
// process), `rapr plant` and `rapr controller` (each its half over a transport) and the split
// reference run all run Session::Run; what differs is the TickDriver, which does one tick with the
// halves present in the process:
//
//   loop (Session::Run)                    in-process (InProcessDriver)   split (hil/split)
//   for each phase:                        PlantHalf + plugin             plant: PlantHalf +
//   DriveBank
//     driver.BeginPhase, OnPhaseBegin       (ControllerSide, drives in     controller:
//     ControllerHalf for each tick:                         mjcb_control) + ControllerHalf  +
//     MasterSide
//       [real time: wait for the deadline]
//       driver.Tick(row)  -> stop / fail
//       observers' OnTick(row) (every N)
//     driver.EndPhase, OnPhaseEnd
//   OnEnd
//
// Observers (SessionObserver) attach at every tick (or every N ticks), at phase begin and end and
// at the end: the log writer, the metrics, the progress line; reports, faults and sweeps hook in
// the same way without touching the loop.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "hil/sim/log_schema.h"
#include "hil/sim/scenario.h"
#include "hil/time/realtime.h"

namespace rapr::sim {

class ControllerHalf;
class PlantHalf;
class Session;
struct SessionResult;

/// What a driver's tick ended with.
enum class TickStatus {
  kOk,      ///< the tick ran; its row is valid; go on
  kEnd,     ///< no tick ran: the run ends here (the peer ended it, a safe stop is over)
  kFailed,  ///< the tick failed (divergence, a broken bus): no valid row; see error()
};

/// One tick of the halves present in a process.
class TickDriver {
 public:
  virtual ~TickDriver() = default;
  /// Phase `pi` begins at bench time time_s(). Not on the tick path.
  virtual void BeginPhase(size_t pi, const Phase& phase) = 0;
  /// One tick: fills the row's identity and the columns of the halves present (tick and phase
  /// are set by the loop). noexcept; should not allocate.
  virtual TickStatus Tick(TickRow* row) noexcept = 0;
  virtual void EndPhase(size_t /*pi*/) {}
  /// Bench time before the next tick's step, s.
  virtual double time_s() const noexcept = 0;
  /// Why the last tick failed or stopped ("" when it did not).
  virtual std::string error() const { return ""; }
  /// The halves in this process (null when absent): for observers (metrics, renderers).
  virtual PlantHalf* plant() noexcept { return nullptr; }
  virtual ControllerHalf* controller() noexcept { return nullptr; }
};

/// A hook into the loop. OnTick is on the tick path: noexcept, no allocation.
class SessionObserver {
 public:
  virtual ~SessionObserver() = default;
  virtual void OnStart(Session& /*session*/) {}
  virtual void OnPhaseBegin(Session& /*session*/, size_t /*phase*/) {}
  virtual void OnTick(Session& /*session*/, const TickRow& /*row*/) noexcept {}
  /// `last`: the phase's last row (default-constructed when the phase ran no tick).
  virtual void OnPhaseEnd(Session& /*session*/, size_t /*phase*/, const TickRow& /*last*/) {}
  virtual void OnEnd(Session& /*session*/, const SessionResult& /*result*/) {}
};

struct SessionOptions {
  const std::atomic<bool>* stop = nullptr;  ///< set (e.g. by SIGINT) to stop before the next tick
  /// Pace the ticks to absolute wall-clock deadlines (period_us) in the loop (in-process runs;
  /// the split controller paces inside its driver). SCHED_FIFO and mlockall when permitted.
  bool realtime = false;
  std::string realtime_latency_name = "tick (encoders -> controller -> drives -> mj_step)";
};

struct SessionResult {
  uint64_t ticks = 0;        ///< ticks run
  bool completed = false;    ///< every phase ran to its end
  bool interrupted = false;  ///< SessionOptions::stop was set
  bool failed = false;       ///< the driver failed (error)
  bool stopped = false;      ///< the driver stopped the run cleanly before its end
  std::string error;
  double sim_time_s = 0, wall_time_s = 0;
  time::RtReport realtime;  ///< SessionOptions::realtime
};

class Session {
 public:
  Session(const Scenario& scenario, TickDriver* driver);
  /// `every_n_ticks` >= 1: OnTick for ticks 1, 1 + n, ... (n = 1: every tick). The observer
  /// outlives the session's Run.
  void AddObserver(SessionObserver* observer, int every_n_ticks = 1);
  /// Runs every phase. Never throws from the tick path; errors are in the result.
  SessionResult Run(const SessionOptions& options);

  const Scenario& scenario() const noexcept { return sc_; }
  TickDriver& driver() noexcept { return *driver_; }
  size_t phase() const noexcept { return phase_; }
  uint64_t tick() const noexcept { return tick_; }
  /// Ticks of the whole scenario, and of phase `pi`.
  uint64_t total_ticks() const noexcept { return TotalTicks(sc_); }
  static uint64_t TotalTicks(const Scenario& scenario) noexcept;
  uint64_t phase_ticks(size_t pi) const noexcept;

 private:
  struct Entry {
    SessionObserver* observer;
    uint64_t every;
  };
  const Scenario& sc_;
  TickDriver* driver_;
  std::vector<Entry> observers_;
  size_t phase_ = 0;
  uint64_t tick_ = 0;
};

}  // namespace rapr::sim
