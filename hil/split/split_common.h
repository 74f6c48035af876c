// Internal to hil/split: what both sides of a split run share before their session loops start.
#pragma once

#include <cstdio>
#include <string>

#include "hil/exit_codes.h"
#include "hil/sim/run_log.h"
#include "hil/sim/scenario.h"
#include "hil/sim/session.h"
#include "hil/split/lockstep_bus.h"
#include "hil/split/split_run.h"

namespace rapr::split::detail {

/// Loads the scenario (its robot files are validated by LoadScenario).
/// @return "" or the error message (a bad scenario or robot file: exit code 2 for the caller).
inline std::string LoadScenario(const std::string& scenario_file, const std::string& source_dir,
                                sim::Scenario* sc) {
  try {
    *sc = sim::LoadScenario(scenario_file, source_dir);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

/// A scenario's faults in a split run: the wire faults address a leg's bus, so they need the three
/// buses of the in-process model (one per leg); not with --realtime (lockstep only).
/// @return "" or the error (exit code 2 for the caller).
inline std::string CheckFaultScenario(const sim::Scenario& sc, const SplitOptions& opt) {
  if (sc.faults.empty()) return "";
  if (sc.drives != "canopen")
    return sc.file +
           ": key 'faults': a split run injects faults on the CANopen drives (drives: canopen)";
  if (opt.realtime)
    return sc.file +
           ": key 'faults': fault injection in a split run is lockstep only (no --realtime)";
  if (opt.buses.size() != 3)
    for (const sim::FaultSpec& f : sc.faults) switch (f.kind) {
        case sim::FaultSpec::Kind::kFrameLoss:
        case sim::FaultSpec::Kind::kFrameCorruption:
        case sim::FaultSpec::Kind::kBusOff:
        case sim::FaultSpec::Kind::kSyncLoss:
        case sim::FaultSpec::Kind::kHeartbeatLoss:
          return sc.file + ": key '" + f.key + "': a wire fault in a split run needs three buses " +
                 "(one per leg, as in-process), not " + std::to_string(opt.buses.size());
        default:
          break;
      }
  return "";
}

/// Ends a side's run with `code` and `message`.
inline SplitResult& Fail(SplitResult* res, int code, const std::string& message) {
  res->exit_code = code;
  res->message = message;
  return *res;
}

/// Opens a side's log (`stem`.csv in out_dir: its sides' columns, exact numbers, written every 200
/// rows). @return "" or the error.
inline std::string OpenSideLog(const SplitOptions& opt, const char* stem, sim::LogSides sides,
                               const std::array<std::string, 9>& joints, int nq, sim::RunLog* log,
                               SplitResult* res) {
  sim::RunLogOptions lo;
  lo.dir = opt.out_dir;
  lo.stem = stem;
  lo.writer.sides = sides;
  lo.writer.precision = sim::LogPrecision::kExact;
  std::string e;
  if (!log->Open(lo, joints, nq, &e)) return e;
  res->log_path = log->path();
  return "";
}

/// Waits for the peer (`me` waits for `peer`) on every bus and runs the start-up handshake.
/// @return "" or the message.
inline std::string MeetPeer(const SplitOptions& opt, LockstepBus* bus, const char* me,
                            const char* peer) {
  if (bus->WaitForPeers(opt.start_timeout_ms) && bus->Handshake(opt.start_timeout_ms)) return "";
  return std::string(me) + ": no " + peer + " answered on every bus within " +
         std::to_string(opt.start_timeout_ms) + " ms";
}

/// A side's record of a vanished peer: when it was detected, why, and how many cycles the side ran
/// on after it (the safe stop). Set on the tick path: no allocation.
struct PeerLoss {
  bool lost = false;
  int cycles = 0;              ///< cycles run since the loss (1 = the cycle that detected it)
  int safe_stop_cycles = -1;   ///< cycles from the loss to the safe stop (-1: not reached)
  int64_t detected_tick = -1;  ///< the last tick with the peer
  char why[96] = "";

  void Declare(int64_t last_tick_with_peer, const char* reason) noexcept {
    lost = true;
    cycles = 1;
    detected_tick = last_tick_with_peer;
    std::snprintf(why, sizeof why, "%s", reason);
  }
  /// After a loss, counts one more cycle; true once `loss_cycles` have run (the side stops).
  bool Exhausted(int loss_cycles) noexcept { return lost && ++cycles > loss_cycles; }
  void MarkSafe() noexcept {
    if (lost && safe_stop_cycles < 0) safe_stop_cycles = cycles;
  }
};

/// Runs a side's session (its driver already booted) with its log, and fills the result's ticks
/// and loss figures. @return the session's result; *log_error is set when the log failed.
inline sim::SessionResult RunSide(const sim::Scenario& sc, sim::TickDriver* driver,
                                  sim::RunLog* log, const PeerLoss& loss, SplitResult* res,
                                  std::string* log_error,
                                  const std::vector<sim::SessionObserver*>& observers = {}) {
  sim::Session session(sc, driver);
  session.AddObserver(log);
  for (sim::SessionObserver* o : observers) session.AddObserver(o);
  const sim::SessionResult sr = session.Run(sim::SessionOptions{});
  res->ticks = sr.ticks;
  log->Close(log_error);
  res->peer_lost = loss.lost;
  res->loss_detected_tick = loss.detected_tick;
  res->safe_stop_cycles = loss.safe_stop_cycles;
  return sr;
}

}  // namespace rapr::split::detail
