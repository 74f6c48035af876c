// `rapr controller`: the CANopen master and plugin::ControllerSide over the buses.
#include <signal.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "hil/sim/hil_session.h"
#include "hil/sim/scenario.h"
#include "hil/sim/trajectory.h"
#include "hil/split/lockstep_bus.h"
#include "hil/split/split_common.h"
#include "hil/split/split_run.h"
#include "plugin/mujoco/controller_side.h"

namespace rapr::split {

namespace fs = std::filesystem;

SplitResult RunController(const SplitOptions& opt) {
  SplitResult res;
  auto fail = [&](int code, const std::string& msg) {
    res.exit_code = code;
    res.message = msg;
    return res;
  };
  sim::Scenario sc;
  robot::RobotDescription robot;
  const std::string bad =
      detail::LoadScenarioAndRobot(opt.scenario_file, opt.source_dir, &sc, &robot);
  if (!bad.empty()) return fail(2, bad);
  std::unique_ptr<plugin::ControllerSide> side;
  try {
    side = std::make_unique<plugin::ControllerSide>(robot, sc.controller, sc.period_us * 1e-6,
                                                    sc.velocity_filter_hz);
  } catch (const std::exception& e) {
    return fail(2, e.what());
  }
  const drives::CanopenDriveSystemConfig dc = sim::CanopenConfigFor(robot, sc.period_us);
  drives::Master master(dc.master);
  std::unique_ptr<LockstepBus> bus;
  try {
    bus = std::make_unique<LockstepBus>(opt.buses, Role::kController, opt.hub);
  } catch (const std::exception& ex) {
    return fail(3, ex.what());
  }
  std::error_code ec;
  fs::create_directories(opt.out_dir, ec);
  res.log_path = (fs::path(opt.out_dir) / "controller.csv").string();
  FILE* log = std::fopen(res.log_path.c_str(), "w");
  if (!log) return fail(3, res.log_path + ": cannot write the log");
  std::setvbuf(log, nullptr, _IOLBF, 1 << 16);
  std::fprintf(log, "time_s,tick,phase,mode,controller_flags,drive_fault_mask,saturation_scale");
  const std::array<std::string, 9> joint_names = robot::JointNames(robot);
  detail::Names9(log, joint_names, "q_meas", "rad");
  detail::Names9(log, joint_names, "qdot_est", "rad_per_s");
  detail::Names9(log, joint_names, "tau_cmd", "Nm");
  detail::PoseNames(log, "p_est");
  detail::PoseNames(log, "p_target");
  std::fprintf(log, ",master_state,all_fresh\n");

  if (!opt.quiet)
    std::fprintf(stderr, "controller: %s, %d bus(es), looking for the plant...\n", sc.name.c_str(),
                 bus->num_buses());
  if (!bus->WaitForPeers(opt.start_timeout_ms) || !bus->Handshake(opt.start_timeout_ms)) {
    std::fclose(log);
    return fail(3, "controller: no plant answered on every bus within " +
                       std::to_string(opt.start_timeout_ms) + " ms");
  }
  auto on_frame = [&](int, const canopen::Frame& f) { master.OnFrame(f, bus->router()); };
  const std::array<double, 9> zero_motor{};

  // Boot over the bus (CanopenDriveSystem::Reset's sequence), the plant's physics frozen.
  master.Start(bus->router());
  uint32_t cycle = 1;
  for (;; ++cycle) {
    master.SetCommand(zero_motor.data(), true);
    master.BeginCycle(dc.period_us, bus->router());
    if (master.state() == drives::MasterState::kOperational) {
      bus->SendMarkers(cycle, kMarkerBootDone, 0);
      break;
    }
    if (master.state() == drives::MasterState::kFailed ||
        static_cast<int>(cycle) >= dc.boot_max_cycles) {
      bus->SendMarkers(cycle, kMarkerAbort, 0);
      std::fclose(log);
      return fail(1,
                  std::string("controller: the master did not bring the nine drives to Operation "
                              "enabled: ") +
                      master.error());
    }
    bus->SendMarkers(cycle, kMarkerBooting, 0);
    uint8_t flags;
    WaitResult w =
        bus->WaitCycle(cycle, int64_t{opt.peer_timeout_ms} * 1'000'000 * 10, &flags, on_frame);
    if (w != WaitResult::kOk) {
      std::fclose(log);
      return fail(kExitPeerLost, "controller: the plant vanished during the boot (cycle " +
                                     std::to_string(cycle) + ")");
    }
    master.EndCycle();
  }
  res.boot_cycles = cycle;
  if (!opt.quiet)
    std::fprintf(stderr, "controller: nine drives in Operation enabled after %u cycles\n", cycle);

  // Real time.
  std::unique_ptr<rt::Pacer> pacer;
  const double T = sc.period_us * 1e-6;
  const uint64_t total = static_cast<uint64_t>(std::llround(sc.duration_s() / T));
  if (opt.realtime) {
    rt::EnterRealtime(&res.rt);
    res.rt.wake_late_ns.Reserve(total + 16);
    res.rt.period_ns.Reserve(total + 16);
    res.rt.sync_to_feedback_ns.Reserve(total + 16);
    pacer = std::make_unique<rt::Pacer>(int64_t{sc.period_us} * 1000);
  }
  const int64_t period_ns = int64_t{sc.period_us} * 1000;
  int64_t last_wake = 0, sync_sent_ns = 0;
  bool pending_send = false;  // real time: this cycle's frames wait for the deadline
  int consecutive_missing = 0;

  const double dt = sc.period_us * 1e-6 / sc.substeps;  // MuJoCo's m->opt.timestep
  double t_sim = 0;                                     // d->time of the in-process run
  uint64_t tick = 0;
  bool lost = false;
  int lost_cycles = 0;
  std::string why;
  robot::Pose start_pose = robot.home;
  control::ControlMode prev_mode = control::ControlMode::kTask;
  std::vector<robot::Pose> taught;
  drives::JointFeedback fb;
  drives::JointCommand cmd;
  for (size_t pi = 0; pi < sc.phases.size() && !(lost && lost_cycles > opt.loss_cycles); ++pi) {
    const sim::Phase& ph = sc.phases[pi];
    const double t0 = t_sim;
    if (pi > 0 && prev_mode != control::ControlMode::kTask) start_pose = side->output().pose;
    sim::Trajectory traj(ph.trajectory, start_pose, t0, taught);
    side->controller().SetMode(ph.mode);
    const uint64_t n = static_cast<uint64_t>(std::llround(ph.duration_s / T));
    size_t rec_idx = 0;
    for (uint64_t k = 0; k < n; ++k) {
      if (lost && ++lost_cycles > opt.loss_cycles) break;
      if (static_cast<int64_t>(tick + 1) == opt.die_at_tick) ::raise(SIGKILL);
      const double tp = t_sim - t0;
      if (pacer && pending_send) {
        // Deadline: SYNC + RPDOs (built at the end of the previous cycle) go out now.
        const int64_t late = pacer->WaitNext();
        const int64_t now = rt::MonotonicNs();
        res.rt.wake_late_ns.Add(late < 0 ? 0 : late);
        if (last_wake) res.rt.period_ns.Add(now - last_wake);
        last_wake = now;
        bus->SendMarkers(cycle, kMarkerStep, now);
        sync_sent_ns = now;
        ++res.rt.cycles;
      }
      pending_send = false;
      if (!lost) {
        uint8_t flags = 0;
        const int64_t timeout = (pacer && tick > 0)
                                    ? (sync_sent_ns + period_ns * 9 / 10) - rt::MonotonicNs()
                                    : int64_t{opt.peer_timeout_ms} * 1'000'000;
        WaitResult w = bus->WaitCycle(cycle, timeout, &flags, on_frame);
        if (w == WaitResult::kOk && pacer && tick > 0)
          res.rt.sync_to_feedback_ns.Add(rt::MonotonicNs() - sync_sent_ns);
        if (w == WaitResult::kOk && (flags & kMarkerAbort)) {
          lost = true;
          why = "the plant aborted";
        } else if (w == WaitResult::kSequence) {
          lost = true;
          why = "cycle sequence broken";
        } else if (w == WaitResult::kTimeout) {
          if (pacer && tick > 0) {
            ++res.rt.deadline_misses;
            if (++consecutive_missing >= opt.loss_cycles) {
              lost = true;
              why = "no TPDO for " + std::to_string(consecutive_missing) + " cycles";
            }
          } else {
            lost = true;
            why = "no TPDO/marker within " + std::to_string(opt.peer_timeout_ms) + " ms";
          }
        } else {
          consecutive_missing = 0;
        }
        if (lost) {
          lost_cycles = 1;
          res.peer_lost = true;
          res.loss_detected_tick = static_cast<int64_t>(tick);
          if (!opt.quiet)
            std::fprintf(
                stderr,
                "controller: plant lost after tick %llu (%s): master cycles on without feedback\n",
                static_cast<unsigned long long>(tick), why.c_str());
        }
      } else {
        bus->Drain(on_frame);
      }
      // ReadFeedback (CanopenDriveSystem).
      master.EndCycle();
      fb.all_fresh = true;
      fb.fault_mask = 0;
      for (int j = 0; j < 9; ++j) {
        const drives::MasterNodeFeedback& nf = master.feedback(j);
        fb.motor_position_counts[j] = nf.position_counts;
        fb.torque_actual_Nm[j] =
            nf.torque_actual_per_mille * 1e-3 * master.rated_torque_Nm(j) * dc.belt_ratio;
        fb.statusword[j] = nf.statusword;
        if (nf.fault || !nf.fresh) fb.fault_mask |= 1u << j;
        fb.all_fresh &= nf.fresh;
      }
      fb.cycle = master.cycle();
      if (lost && res.safe_stop_cycles < 0 && master.state() == drives::MasterState::kSafeStop)
        res.safe_stop_cycles = lost_cycles;
      // The controller (not after a loss: safe state, zero torque; the master quick-stops).
      control::Target target;
      traj.Sample(t_sim, &target);
      if (!lost) {
        side->Tick(fb, &target, &cmd);
      } else {
        cmd.torque_Nm.fill(0);
        cmd.enable = false;
      }
      const control::ControllerOutput& out = side->output();
      ++tick;
      // Log row (runner.cc column names).
      std::fprintf(log, "%.17g,%llu,%zu,%d,%u,%u,%.17g", t_sim,
                   static_cast<unsigned long long>(tick), pi, static_cast<int>(out.active_mode),
                   lost ? 0u : out.flags, fb.fault_mask, out.saturation_scale);
      for (double v : side->q_meas_rad()) std::fprintf(log, ",%.17g", v);
      for (double v : side->qdot_est_rad_per_s()) std::fprintf(log, ",%.17g", v);
      for (double v : cmd.torque_Nm) std::fprintf(log, ",%.17g", v);
      detail::WritePose(log, out.pose);
      detail::WritePose(log, side->target().pose);
      std::fprintf(log, ",%s,%d\n", drives::MasterStateName(master.state()), fb.all_fresh ? 1 : 0);
      while (rec_idx < ph.record_at_s.size() && tp + 1e-12 >= ph.record_at_s[rec_idx]) {
        taught.push_back(out.pose);
        ++rec_idx;
      }
      // WriteCommand (CanopenDriveSystem): joint -> motor torque, SYNC + RPDOs.
      std::array<double, 9> motor{};
      for (int j = 0; j < 9; ++j) motor[j] = cmd.torque_Nm[j] / dc.belt_ratio;
      master.SetCommand(motor.data(), lost ? true : cmd.enable);
      master.BeginCycle(dc.period_us, bus->router());
      ++cycle;
      if (pacer && !lost) {
        pending_send = true;
      } else {
        bus->SendMarkers(cycle, lost ? kMarkerAbort : kMarkerStep, 0);
      }
      for (int s = 0; s < sc.substeps; ++s) t_sim += dt;
    }
    prev_mode = ph.mode;
    start_pose = traj.final_pose();
  }
  res.ticks = tick;
  if (lost) {
    std::fclose(log);
    char buf[320];
    std::snprintf(
        buf, sizeof buf,
        "controller: plant lost after tick %lld (%s); safe stop: master %s (%s) %d cycle(s) "
        "after the loss, quick stop sent to every drive",
        static_cast<long long>(res.loss_detected_tick), why.c_str(),
        drives::MasterStateName(master.state()), master.error(), res.safe_stop_cycles);
    res.message = buf;
    res.exit_code = kExitPeerLost;
    return res;
  }
  if (pacer && pending_send) {
    pacer->WaitNext();
    bus->SendMarkers(cycle, kMarkerStep, rt::MonotonicNs());
  }
  // The plant's last half-cycle, then the end marker.
  uint8_t flags;
  WaitResult w = bus->WaitCycle(cycle, int64_t{opt.peer_timeout_ms} * 1'000'000, &flags,
                                [](int, const canopen::Frame&) {});
  bus->SendMarkers(cycle + 1, kMarkerEnd, 0);
  std::fclose(log);
  res.message = "controller: " + std::to_string(tick) + " ticks, boot " +
                std::to_string(res.boot_cycles) + " cycles, master " +
                drives::MasterStateName(master.state()) +
                (w == WaitResult::kOk ? "" : " (the plant's last cycle did not arrive)");
  return res;
}

}  // namespace rapr::split
