// `rapr plant`: MuJoCo + the scenario's operator + nine emulated SGD7S drives on the buses.
#include <signal.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include <mujoco/mujoco.h>

#include "hil/sim/hil_session.h"
#include "hil/sim/scenario.h"
#include "hil/sim/trajectory.h"
#include "hil/split/lockstep_bus.h"
#include "hil/split/split_common.h"
#include "hil/split/split_run.h"
#include "plugin/mujoco/plugin_config.h"

namespace rapr::split {

namespace {

namespace fs = std::filesystem;
using sim::OperatorSpec;
using sim::Vector3d;

struct Mj {
  mjModel* m = nullptr;
  mjData* d = nullptr;
  ~Mj() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }
};

constexpr size_t kMaxFramesPerBus = 512;

}  // namespace

SplitResult RunPlant(const SplitOptions& opt) {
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
  // MuJoCo as hil/sim/runner.cc sets it up.
  Mj mj;
  char err[1024] = "";
  mj.m = mj_loadXML(sc.scene_file.c_str(), nullptr, err, sizeof err);
  if (!mj.m) return fail(2, sc.scene_file + ": MuJoCo could not load the scene: " + err);
  mjModel* m = mj.m;
  m->opt.timestep = sc.period_us * 1e-6 / sc.substeps;  // before the config check below
  mj.d = mj_makeData(m);
  mjData* d = mj.d;
  std::string e;
  auto cfg = plugin::PluginConfig::FromModel(m, fs::path(sc.scene_file).parent_path().string(),
                                             nullptr, &e);
  if (!cfg) return fail(2, e);
  const std::array<std::string, 9> joint_names = robot::JointNames(robot);
  std::array<int, 9> qpos_adr{}, dof_adr{}, act{};
  for (int k = 0; k < 9; ++k) {
    int j = mj_name2id(m, mjOBJ_JOINT, joint_names[k].c_str());
    int a = mj_name2id(m, mjOBJ_ACTUATOR, ("m_" + joint_names[k]).c_str());
    if (j < 0 || a < 0) return fail(2, sc.scene_file + ": no joint/motor for " + joint_names[k]);
    qpos_adr[k] = m->jnt_qposadr[j];
    dof_adr[k] = m->jnt_dofadr[j];
    act[k] = a;
  }
  sim::ConfigurePlantModel(sc, dof_adr, m);
  const int platform_body = mj_name2id(m, mjOBJ_BODY, "platform");
  const int handle_body = mj_name2id(m, mjOBJ_BODY, "handle");
  if (platform_body < 0) return fail(2, sc.scene_file + ": no body named 'platform'");
  const int fs_adr = [&] {
    int s = mj_name2id(m, mjOBJ_SENSOR, "handle_force");
    return s >= 0 ? m->sensor_adr[s] : -1;
  }();
  const int ts_adr = [&] {
    int s = mj_name2id(m, mjOBJ_SENSOR, "handle_torque");
    return s >= 0 ? m->sensor_adr[s] : -1;
  }();
  const int ft_site = mj_name2id(m, mjOBJ_SITE, "handle_ft");
  for (int k = 0; k < 9; ++k) d->ctrl[act[k]] = 0;  // HilPlugin::Reset
  mj_kinematics(m, d);                              // as the runner

  // The drives.
  const drives::CanopenDriveSystemConfig dc = sim::CanopenConfigFor(robot, sc.period_us);
  std::array<std::unique_ptr<drives::Sgd7sNode>, 9> drv;
  for (int k = 0; k < 9; ++k)
    drv[k] = std::make_unique<drives::Sgd7sNode>(dc.master.nodes[k].node_id, dc.drive);

  std::unique_ptr<LockstepBus> bus;
  try {
    bus = std::make_unique<LockstepBus>(opt.buses, Role::kPlant, opt.hub);
  } catch (const std::exception& ex) {
    return fail(3, ex.what());
  }
  std::vector<int> drive_bus(9);
  for (int k = 0; k < 9; ++k) drive_bus[k] = bus->BusOf(dc.master.nodes[k].node_id);

  // Log.
  std::error_code ec;
  fs::create_directories(opt.out_dir, ec);
  res.log_path = (fs::path(opt.out_dir) / "plant.csv").string();
  FILE* log = std::fopen(res.log_path.c_str(), "w");
  if (!log) return fail(3, res.log_path + ": cannot write the log");
  std::setvbuf(log, nullptr, _IOLBF, 1 << 16);  // a row per write: complete up to the last tick
  std::fprintf(log, "time_s,tick,phase");
  detail::Names9(log, joint_names, "q_true", "rad");
  detail::Names9(log, joint_names, "tau_applied", "Nm");
  detail::PoseNames(log, "p_true");
  std::fprintf(log, ",ft_fx_N,ft_fy_N,ft_fz_N,ft_tx_Nm,ft_ty_Nm,ft_tz_Nm");
  std::fprintf(log, ",op_fx_N,op_fy_N,op_fz_N,closure_violation_m,drives_fault_mask,sync_seen\n");

  if (!opt.quiet)
    std::fprintf(stderr, "plant: %s, %d bus(es), waiting for a master...\n", sc.name.c_str(),
                 bus->num_buses());
  if (!bus->WaitForPeers(opt.start_timeout_ms) || !bus->Handshake(opt.start_timeout_ms)) {
    std::fclose(log);
    return fail(3, "plant: no controller answered on every bus within " +
                       std::to_string(opt.start_timeout_ms) + " ms");
  }
  for (auto& x : drv) x->PowerOn();

  // Per-bus frame buffers: a bus's frames go to each of its drives in turn (as MemoryBus does).
  std::vector<std::vector<canopen::Frame>> inbox(bus->num_buses());
  for (auto& v : inbox) v.reserve(kMaxFramesPerBus);
  bool sync_seen = false;
  auto on_frame = [&](int b, const canopen::Frame& f) {
    auto& v = inbox[static_cast<size_t>(b)];
    if (v.size() < v.capacity()) v.push_back(f);
    if (f.cob_id() == 0x080) sync_seen = true;
  };
  auto deliver = [&] {
    for (int k = 0; k < 9; ++k) {
      const int b = drive_bus[k];
      for (const canopen::Frame& f : inbox[static_cast<size_t>(b)])
        drv[k]->OnFrame(f, bus->port(b));
    }
    for (auto& v : inbox) v.clear();
  };
  drives::PlantJointTorque applied;
  auto process = [&] {
    for (int k = 0; k < 9; ++k) {
      drv[k]->Process(dc.period_us, bus->port(drive_bus[k]));
      applied.torque_Nm[k] = drv[k]->applied_torque_Nm() * dc.belt_ratio;
    }
  };
  drives::PlantJointState plant;  // zero during boot (CanopenDriveSystem::Reset)
  auto sample_and_send = [&](uint32_t cycle, uint8_t flags) {
    for (int k = 0; k < 9; ++k) {
      double q = (plant.position_rad[k] - dc.joint_offset_rad[k]) * dc.belt_ratio;
      drv[k]->SamplePlant(q, plant.velocity_rad_per_s[k] * dc.belt_ratio);
      drv[k]->SendSyncTpdos(bus->port(drive_bus[k]));
    }
    bus->SendMarkers(cycle, flags, static_cast<int64_t>(std::llround(d->time * 1e9)));
  };
  auto read_plant = [&] {
    for (int k = 0; k < 9; ++k) {
      plant.position_rad[k] = d->qpos[qpos_adr[k]] + cfg->qpos_offset_rad[k];
      plant.velocity_rad_per_s[k] = d->qvel[dof_adr[k]];
    }
  };
  auto fault_mask = [&] {
    uint32_t mask = 0;
    for (int k = 0; k < 9; ++k) {
      auto s = drv[k]->state();
      if (s == cia402::State::kFault || s == cia402::State::kFaultReactionActive) mask |= 1u << k;
    }
    return mask;
  };
  const int64_t timeout_ns = opt.realtime ? int64_t{opt.loss_cycles} * sc.period_us * 1000
                                          : int64_t{opt.peer_timeout_ms} * 1'000'000;

  // Boot: drives answer the master over the bus, physics frozen.
  uint32_t cycle = 1;
  for (;; ++cycle) {
    uint8_t flags = 0;
    WaitResult w =
        bus->WaitCycle(cycle, int64_t{opt.peer_timeout_ms} * 1'000'000 * 10, &flags, on_frame);
    if (w != WaitResult::kOk || (flags & (kMarkerAbort | kMarkerEnd))) {
      std::fclose(log);
      return fail(w == WaitResult::kOk ? 1 : kExitPeerLost,
                  "plant: the controller " +
                      std::string(w == WaitResult::kOk ? "aborted" : "vanished") +
                      " during the boot (cycle " + std::to_string(cycle) + ")");
    }
    deliver();
    process();
    if (flags & kMarkerBootDone) {
      read_plant();
      sample_and_send(cycle, 0);
      break;
    }
    sample_and_send(cycle, 0);
  }
  res.boot_cycles = cycle;
  if (!opt.quiet) std::fprintf(stderr, "plant: booted in %u cycles, stepping\n", cycle);

  // HIL ticks.
  const double T = sc.period_us * 1e-6;
  uint64_t tick = 0;
  bool lost = false, ended = false;
  int lost_cycles = 0;
  std::string why;
  for (size_t pi = 0; pi < sc.phases.size() && !lost && !ended; ++pi) {
    const sim::Phase& ph = sc.phases[pi];
    const double t0 = d->time;
    const uint64_t n = static_cast<uint64_t>(std::llround(ph.duration_s / T));
    Vector3d handle_start = handle_body >= 0
                                ? Vector3d(Eigen::Map<const Vector3d>(d->xpos + 3 * handle_body))
                                : Vector3d::Zero();
    Eigen::Matrix3d R_grip = Eigen::Matrix3d::Identity();
    if (handle_body >= 0)
      R_grip =
          Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * handle_body);
    for (uint64_t k = 0; k < n; ++k) {
      if (lost && ++lost_cycles > opt.loss_cycles) break;
      if (!lost) {
        if (static_cast<int64_t>(tick + 1) == opt.die_at_tick) ::raise(SIGKILL);
        uint8_t flags = 0;
        sync_seen = false;
        ++cycle;
        WaitResult w = bus->WaitCycle(cycle, timeout_ns, &flags, on_frame);
        if (w == WaitResult::kOk && (flags & kMarkerEnd)) {
          ended = true;
          break;
        }
        if (w != WaitResult::kOk || (flags & kMarkerAbort)) {
          lost = true;
          lost_cycles = 1;
          res.peer_lost = true;
          res.loss_detected_tick = static_cast<int64_t>(tick);
          why = w == WaitResult::kTimeout    ? "no SYNC/marker within the timeout"
                : w == WaitResult::kSequence ? "cycle sequence broken"
                                             : "controller aborted";
          if (!opt.quiet)
            std::fprintf(
                stderr, "plant: controller lost after tick %llu (%s): drives run on without SYNC\n",
                static_cast<unsigned long long>(tick), why.c_str());
        }
        deliver();
      }
      process();
      if (lost && res.safe_stop_cycles < 0 && fault_mask() == 0x1FF)
        res.safe_stop_cycles = lost_cycles;
      Vector3d F, Tq;
      sim::ApplyOperatorWrench(m, d, ph.op, handle_body, handle_start, R_grip, d->time - t0, &F,
                               &Tq);
      // ctrl before mj_step = ctrl set in mjcb_control (read only in mj_fwdActuation).
      for (int j = 0; j < 9; ++j) d->ctrl[act[j]] = applied.torque_Nm[j];
      // What HilPlugin::Compute records inside the first mj_step: the F/T sensors of the previous
      // step; the platform pose of this step's kinematics (still in xpos after mj_step).
      Eigen::Matrix<double, 6, 1> ft_wrench = Eigen::Matrix<double, 6, 1>::Zero();
      if (fs_adr >= 0) ft_wrench.head<3>() = Eigen::Map<const Vector3d>(d->sensordata + fs_adr);
      if (ts_adr >= 0) ft_wrench.tail<3>() = Eigen::Map<const Vector3d>(d->sensordata + ts_adr);
      const double time_s = d->time;
      const drives::PlantJointState sampled = plant;
      mj_step(m, d);
      robot::Pose pose_true;
      pose_true.p_WP_W = Eigen::Map<const Eigen::Vector3d>(d->xpos + 3 * platform_body);
      pose_true.R_WB = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(
          d->xmat + 9 * platform_body);
      for (int s = 1; s < sc.substeps; ++s) mj_step(m, d);
      ++tick;
      bool diverged = !std::isfinite(d->qpos[0]) || !std::isfinite(d->qvel[0]);
      Vector3d ft_f = Vector3d::Zero(), ft_t = Vector3d::Zero();
      if (ft_site >= 0) {
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> Rs(d->site_xmat +
                                                                          9 * ft_site);
        ft_f = -(Rs * ft_wrench.head<3>());
        ft_t = -(Rs * ft_wrench.tail<3>());
      }
      double closure = 0;
      for (int i = 0; i < d->nefc; ++i)
        if (d->efc_type[i] == mjCNSTR_EQUALITY)
          closure = std::max(closure, std::abs(d->efc_pos[i]));
      std::fprintf(log, "%.17g,%llu,%zu", time_s, static_cast<unsigned long long>(tick), pi);
      for (double v : sampled.position_rad) std::fprintf(log, ",%.17g", v);
      for (double v : applied.torque_Nm) std::fprintf(log, ",%.17g", v);
      detail::WritePose(log, pose_true);
      std::fprintf(log, ",%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%u,%d\n",
                   ft_f.x(), ft_f.y(), ft_f.z(), ft_t.x(), ft_t.y(), ft_t.z(), F.x(), F.y(), F.z(),
                   closure, fault_mask(), sync_seen ? 1 : 0);
      read_plant();
      if (diverged) {
        bus->SendMarkers(cycle, kMarkerAbort, 0);
        std::fclose(log);
        res.ticks = tick;
        return fail(1, "plant: the simulation diverged at t = " + std::to_string(d->time) + " s");
      }
      if (!lost) {
        sample_and_send(cycle, 0);
      } else {
        // Without SYNC no TPDO is due; EMCYs from Process go out.
        for (int b = 0; b < bus->num_buses(); ++b) bus->port(b).Flush();
      }
    }
  }
  res.ticks = tick;
  std::fclose(log);
  if (lost) {
    const uint32_t mask = fault_mask();
    char buf[256];
    std::snprintf(
        buf, sizeof buf,
        "plant: controller lost after tick %lld (%s); safe stop: drives in fault mask 0x%03X, "
        "EMCY 0x%04X (node 1), applied torque %.3g N·m; all drives in fault %d cycle(s) after the "
        "loss (%d logged)",
        static_cast<long long>(res.loss_detected_tick), why.c_str(), mask, drv[0]->error_code(),
        applied.torque_Nm[0], res.safe_stop_cycles,
        lost_cycles > opt.loss_cycles ? opt.loss_cycles : lost_cycles);
    res.message = buf;
    res.exit_code = kExitPeerLost;
    return res;
  }
  if (!ended) {
    // The scenario is over here too: wait for the controller's end marker.
    uint8_t flags = 0;
    ++cycle;
    bus->WaitCycle(cycle, int64_t{opt.peer_timeout_ms} * 1'000'000, &flags, on_frame);
  }
  res.message = "plant: " + std::to_string(tick) + " ticks, boot " +
                std::to_string(res.boot_cycles) + " cycles";
  return res;
}

}  // namespace rapr::split
