// `rapr controller`: the controller's half of the session loop (hil/sim/session.h) over the buses:
// the CANopen master (MasterSide) and the scenario's controller (ControllerHalf over
// tick::ControllerSide).
#include <signal.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "drives/master_side.h"
#include "hil/sim/controller_half.h"
#include "hil/sim/faults.h"
#include "hil/sim/run_log.h"
#include "hil/sim/session.h"
#include "hil/split/lockstep_bus.h"
#include "hil/split/split_common.h"
#include "hil/split/split_faults.h"
#include "hil/split/split_run.h"
#include "plugin/tick/drive_config.h"

namespace rapr::split {

namespace {

class ControllerDriver final : public sim::TickDriver {
 public:
  ControllerDriver(const SplitOptions& opt, const sim::Scenario& sc, sim::ControllerHalf* ctrl,
                   drives::MasterSide* master, LockstepBus* bus, uint32_t period_us,
                   SplitResult* res, sim::FaultInjection* faults, ControllerFaultRecorder* rec)
      : opt_(opt),
        sc_(sc),
        ctrl_(ctrl),
        ms_(master),
        bus_(bus),
        period_us_(period_us),
        res_(res),
        faults_(faults),
        rec_(rec),
        dt_(sc.period_us * 1e-6 / sc.substeps) {}

  auto OnFrame() {
    return [this](int, const canopen::Frame& f) { ms_->master().OnFrame(f, bus_->router()); };
  }

  // Boot over the bus (CanopenDriveSystem::Reset's sequence), the plant's physics frozen.
  // @return 0 or an exit code with *why.
  int Boot(std::string* why, int boot_max_cycles) {
    drives::Master& master = ms_->master();
    const std::array<double, 9> zero_motor{};
    master.Start(bus_->router());
    for (cycle_ = 1;; ++cycle_) {
      master.SetCommand(zero_motor.data(), true);
      master.BeginCycle(period_us_, bus_->router());
      if (master.state() == drives::MasterState::kOperational) {
        bus_->SendMarkers(cycle_, kMarkerBootDone, 0);
        return 0;
      }
      if (master.state() == drives::MasterState::kFailed ||
          static_cast<int>(cycle_) >= boot_max_cycles) {
        bus_->SendMarkers(cycle_, kMarkerAbort, 0);
        *why = std::string(
                   "controller: the master did not bring the nine drives to Operation enabled: ") +
               master.error();
        return kExitFailed;
      }
      bus_->SendMarkers(cycle_, kMarkerBooting, 0);
      uint8_t flags;
      WaitResult w = bus_->WaitCycle(cycle_, int64_t{opt_.peer_timeout_ms} * 1'000'000 * 10, &flags,
                                     OnFrame());
      if (w != WaitResult::kOk) {
        *why =
            "controller: the plant vanished during the boot (cycle " + std::to_string(cycle_) + ")";
        return kExitPeerLost;
      }
      master.EndCycle();
    }
  }

  void StartRealtime(uint64_t total_ticks) {
    res_->rt.wake_late_ns.Reserve(total_ticks + 16);
    res_->rt.period_ns.Reserve(total_ticks + 16);
    res_->rt.sync_to_feedback_ns.Reserve(total_ticks + 16);
    pacer_ = std::make_unique<time::Pacer>(int64_t{sc_.period_us} * 1000);
  }

  void BeginPhase(size_t pi, const sim::Phase&) override { ctrl_->BeginPhase(pi, t_sim_); }
  void EndPhase(size_t) override { ctrl_->EndPhase(); }

  sim::TickStatus Tick(sim::TickRow* row) noexcept override {
    if (loss_.Exhausted(opt_.loss_cycles)) return sim::TickStatus::kEnd;
    const uint64_t done = row->tick - 1;  // ticks before this one
    if (static_cast<int64_t>(row->tick) == opt_.die_at_tick) ::raise(SIGKILL);
    const int64_t period_ns = int64_t{sc_.period_us} * 1000;
    // This tick's faults (overrun, NaN target) and the wire's time for what crosses now: the TPDOs
    // of the plant's last sample and this tick's SYNC, RPDOs and NMT ((tick - 1) T, as in-process).
    if (faults_) faults_->Advance(row->tick, nullptr);
    if (pacer_ && pending_send_) {
      // Deadline: SYNC + RPDOs (built at the end of the previous cycle) go out now.
      const int64_t late = pacer_->WaitNext();
      const int64_t now = time::MonotonicNs();
      res_->rt.wake_late_ns.Add(late < 0 ? 0 : late);
      if (last_wake_) res_->rt.period_ns.Add(now - last_wake_);
      last_wake_ = now;
      bus_->SendMarkers(cycle_, kMarkerStep, now);
      sync_sent_ns_ = now;
      ++res_->rt.cycles;
    }
    pending_send_ = false;
    if (!loss_.lost) {
      uint8_t flags = 0;
      const int64_t timeout = (pacer_ && done > 0)
                                  ? (sync_sent_ns_ + period_ns * 9 / 10) - time::MonotonicNs()
                                  : int64_t{opt_.peer_timeout_ms} * 1'000'000;
      const WaitResult w = bus_->WaitCycle(cycle_, timeout, &flags, OnFrame());
      if (w == WaitResult::kOk && pacer_ && done > 0)
        res_->rt.sync_to_feedback_ns.Add(time::MonotonicNs() - sync_sent_ns_);
      char why[96] = "";
      if (w == WaitResult::kOk && (flags & kMarkerAbort)) {
        std::snprintf(why, sizeof why, "the plant aborted");
      } else if (w == WaitResult::kSequence) {
        std::snprintf(why, sizeof why, "cycle sequence broken");
      } else if (w == WaitResult::kTimeout) {
        if (pacer_ && done > 0) {
          ++res_->rt.deadline_misses;
          if (++consecutive_missing_ >= opt_.loss_cycles)
            std::snprintf(why, sizeof why, "no TPDO for %d cycles", consecutive_missing_);
        } else {
          std::snprintf(why, sizeof why, "no TPDO/marker within %d ms", opt_.peer_timeout_ms);
        }
      } else {
        consecutive_missing_ = 0;
      }
      if (why[0]) {
        loss_.Declare(static_cast<int64_t>(done), why);
        if (!opt_.quiet)
          std::fprintf(
              stderr,
              "controller: plant lost after tick %llu (%s): master cycles on without feedback\n",
              static_cast<unsigned long long>(done), why);
      }
    } else {
      bus_->Drain(OnFrame());
    }
    drives::JointFeedback fb;
    const bool fresh = ms_->ReadFeedback(&fb);
    if (faults_) faults_->FilterFeedback(&fb, fresh);  // overrun: stale feedback
    if (ms_->master().state() == drives::MasterState::kSafeStop) loss_.MarkSafe();
    // The controller (not after a loss: safe state, zero torque; the master quick-stops).
    drives::JointCommand cmd;
    if (!loss_.lost) {
      if (faults_ && faults_->state().nan_target) {
        // A NaN target: ControllerHalf::Tick's two steps with the target filtered between them
        // (in-process the fault wraps the plugin's target source the same way).
        control::Target target;
        ctrl_->Sample(t_sim_, &target);
        faults_->FilterTarget(&target);
        ctrl_->side().Tick(fb, &target, &cmd);
      } else {
        ctrl_->Tick(fb, t_sim_, &cmd);
      }
    } else {
      cmd.torque_Nm.fill(0);
      cmd.enable = true;  // the master in safe stop holds its quick stop whatever we ask
    }
    row->time_s = t_sim_;
    ctrl_->AfterTick(row->phase_time_s, fb.fault_mask, row);
    if (loss_.lost) row->controller_flags = 0;
    row->tau_cmd_Nm = cmd.torque_Nm;
    row->all_fresh = fb.all_fresh;
    // Joint -> motor torque, SYNC + RPDOs (overrun: the master repeats the last command).
    if (faults_) faults_->FilterCommand(&cmd);
    ms_->WriteCommand(cmd, period_us_, bus_->router());
    // The master's state after its cycle (its SYNC-time checks, e.g. a heartbeat timeout, run in
    // WriteCommand), as the in-process row has it.
    row->master_state = static_cast<int>(ms_->master().state());
    if (rec_) rec_->Record(*row, ms_->master(), &ctrl_->side());
    ++cycle_;
    if (pacer_ && !loss_.lost) {
      pending_send_ = true;
    } else {
      bus_->SendMarkers(cycle_, loss_.lost ? kMarkerAbort : kMarkerStep, 0);
    }
    for (int s = 0; s < sc_.substeps; ++s) t_sim_ += dt_;  // d->time of the in-process run
    return sim::TickStatus::kOk;
  }

  double time_s() const noexcept override { return t_sim_; }
  sim::ControllerHalf* controller() noexcept override { return ctrl_; }

  // After the loop: the last SYNC of a real-time run, the plant's last half-cycle, the end marker.
  bool Finish() {
    if (pacer_ && pending_send_) {
      pacer_->WaitNext();
      bus_->SendMarkers(cycle_, kMarkerStep, time::MonotonicNs());
    }
    uint8_t flags;
    const WaitResult w = bus_->WaitCycle(cycle_, int64_t{opt_.peer_timeout_ms} * 1'000'000, &flags,
                                         [](int, const canopen::Frame&) {});
    bus_->SendMarkers(cycle_ + 1, kMarkerEnd, 0);
    return w == WaitResult::kOk;
  }

  const detail::PeerLoss& loss() const { return loss_; }
  uint32_t cycle() const { return cycle_; }

 private:
  const SplitOptions& opt_;
  const sim::Scenario& sc_;
  sim::ControllerHalf* ctrl_;
  drives::MasterSide* ms_;
  LockstepBus* bus_;
  uint32_t period_us_;
  SplitResult* res_;
  sim::FaultInjection* faults_;
  ControllerFaultRecorder* rec_;
  const double dt_;   // MuJoCo's m->opt.timestep
  double t_sim_ = 0;  // d->time of the in-process run
  std::unique_ptr<time::Pacer> pacer_;
  int64_t last_wake_ = 0, sync_sent_ns_ = 0;
  bool pending_send_ = false;  // real time: this cycle's frames wait for the deadline
  int consecutive_missing_ = 0;
  uint32_t cycle_ = 0;
  detail::PeerLoss loss_;
};

}  // namespace

SplitResult RunController(const SplitOptions& opt) {
  SplitResult res;
  auto fail = [&](int code, const std::string& msg) { return detail::Fail(&res, code, msg); };
  sim::Scenario sc;
  const std::string bad = detail::LoadScenario(opt.scenario_file, opt.source_dir, &sc);
  if (!bad.empty()) return fail(kExitBadInput, bad);
  robot::RobotDescription robot;
  std::unique_ptr<tick::ControllerSide> side;
  try {
    robot = robot::LoadRobotDescription(sc.robot_file);
    side = std::make_unique<tick::ControllerSide>(robot, sc.controller, sc.period_us * 1e-6,
                                                  sc.velocity_filter_hz);
  } catch (const std::exception& e) {
    return fail(kExitBadInput, e.what());
  }
  drives::CanopenDriveSystemConfig dc = tick::CanopenConfigFor(robot, sc.period_us);
  // The scenario's fault policy, as in-process (hil/sim/plant_half.cc): degraded = the master
  // isolates one lost drive and keeps the others enabled.
  dc.master.degraded_on_drive_fault =
      sc.controller.degraded.on_drive_fault == control::DriveFaultPolicy::kDegraded;
  const std::string fe = detail::CheckFaultScenario(sc, opt);
  if (!fe.empty()) return fail(kExitBadInput, fe);
  std::unique_ptr<drives::MasterSide> master;
  std::unique_ptr<LockstepBus> bus;
  std::unique_ptr<sim::FaultInjection> faults;
  std::unique_ptr<ControllerFaultRecorder> rec;
  // Real time before the buses open: the transports' threads (Cyclone's receive threads) inherit
  // SCHED_FIFO, and mlockall's cost is paid before the boot, not before the first paced SYNC.
  if (opt.realtime) time::EnterRealtime(&res.rt);
  try {
    master = std::make_unique<drives::MasterSide>(dc.master, dc.belt_ratio);
    if (!sc.faults.empty()) {
      faults = std::make_unique<sim::FaultInjection>(sc, -1, -1);
      faults->AttachMaster(dc.master);
      rec = std::make_unique<ControllerFaultRecorder>(faults->first_fault_tick());
    }
    bus = std::make_unique<LockstepBus>(opt.buses, Role::kController, opt.hub,
                                        WireFaults(faults.get()));
  } catch (const std::exception& ex) {
    return fail(kExitInternal, ex.what());
  }
  sim::RunLog log;
  std::string e = detail::OpenSideLog(opt, "controller", sim::LogSides::kController,
                                      robot::JointNames(robot), 0, &log, &res);
  if (!e.empty()) return fail(kExitInternal, e);

  if (!opt.quiet)
    std::fprintf(stderr, "controller: %s, %d bus(es), looking for the plant...\n", sc.name.c_str(),
                 bus->num_buses());
  if (const std::string m = detail::MeetPeer(opt, bus.get(), "controller", "plant"); !m.empty())
    return fail(kExitInternal, m);
  sim::ControllerHalf ctrl(sc, side.get(), robot.home);
  ControllerDriver driver(opt, sc, &ctrl, master.get(), bus.get(), dc.period_us, &res, faults.get(),
                          rec.get());
  std::string why;
  if (const int rc = driver.Boot(&why, dc.boot_max_cycles)) return fail(rc, why);
  res.boot_cycles = driver.cycle();
  if (!opt.quiet)
    std::fprintf(stderr, "controller: nine drives in Operation enabled after %u cycles\n",
                 driver.cycle());

  if (opt.realtime) driver.StartRealtime(sim::Session::TotalTicks(sc));
  std::string le;
  detail::RunSide(sc, &driver, &log, driver.loss(), &res, &le, opt.controller_observers);
  if (rec) {
    const std::string we =
        rec->Write((std::filesystem::path(opt.out_dir) / kControllerFaultFile).string());
    if (!we.empty() && le.empty()) le = we;
  }
  const detail::PeerLoss& loss = driver.loss();
  if (loss.lost) {
    char buf[640];
    std::snprintf(
        buf, sizeof buf,
        "controller: plant lost after tick %lld (%s); safe stop: master %s (%s) %d cycle(s) "
        "after the loss, quick stop sent to every drive",
        static_cast<long long>(loss.detected_tick), loss.why,
        drives::MasterStateName(master->master().state()), master->master().error(),
        loss.safe_stop_cycles);
    res.message = buf;
    res.exit_code = kExitPeerLost;
    return res;
  }
  if (!le.empty()) return fail(kExitInternal, le);
  const bool last = driver.Finish();
  res.message = "controller: " + std::to_string(res.ticks) + " ticks, boot " +
                std::to_string(res.boot_cycles) + " cycles, master " +
                drives::MasterStateName(master->master().state()) +
                (last ? "" : " (the plant's last cycle did not arrive)");
  return res;
}

}  // namespace rapr::split
