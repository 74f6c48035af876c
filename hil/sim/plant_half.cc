#include "hil/sim/plant_half.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "hil/sim/faults.h"
#include "hil/sim/operator.h"
#include "plugin/mujoco/plant_probe.h"
#include "plugin/mujoco/rapr_plugin.h"
#include "plugin/scene/mjcf_io.h"
#include "plugin/scene/scene_generator.h"
#include "plugin/tick/controller_side.h"
#include "plugin/tick/drive_config.h"

namespace rapr::sim {

namespace fs = std::filesystem;

void ConfigurePlantModel(const Scenario& sc, const std::array<int, 9>& dof_adr, mjModel* m) {
  m->opt.timestep = sc.period_us * 1e-6 / sc.substeps;
  m->opt.enableflags |= mjENBL_ENERGY;
  for (int dof : dof_adr) {
    m->dof_frictionloss[dof] *= sc.joint_friction_scale;
    m->dof_damping[dof] *= sc.joint_friction_scale;
  }
}

plugin::HilPlugin* PlantHalf::plugin() const noexcept { return plugin::Instance(plugin_); }

std::unique_ptr<PlantHalf> PlantHalf::Create(const Scenario& sc, const Options& opt,
                                             std::string* error) {
  std::unique_ptr<PlantHalf> p(new PlantHalf());
  p->sc_ = &sc;
  try {
    p->robot_ = robot::LoadRobotDescription(sc.plant_robot_file);
  } catch (const robot::RobotFileError& e) {
    *error = e.what();
    return nullptr;
  }
  // The scene: the scenario's, or generated from the plant's robot file.
  p->scene_file_ = sc.scene_file;
  if (p->scene_file_.empty()) {
    scene::SceneOptions so;
    so.timestep_s = sc.period_us * 1e-6 / sc.substeps;
    so.substeps = sc.substeps;
    so.robot_file_relative = fs::absolute(sc.plant_robot_file).lexically_normal().string();
    std::string xml;
    try {
      xml = scene::GenerateMjcf(p->robot_, so);
    } catch (const std::exception& e) {
      *error = sc.plant_robot_file + ": cannot generate the plant's scene: " + e.what();
      return nullptr;
    }
    std::error_code ec;
    fs::path dir = opt.scene_out_dir;
    if (dir.empty()) dir = fs::temp_directory_path(ec) / ("rapr-plant-" + std::to_string(getpid()));
    fs::create_directories(dir, ec);
    p->scene_file_ = (dir / "plant_scene.xml").string();
    std::ofstream f(p->scene_file_);
    f << xml;
    if (!f.good()) {
      *error = p->scene_file_ + ": cannot write the generated plant scene";
      return nullptr;
    }
  }
  char err[1024] = "";
  p->m_ = mj_loadXML(p->scene_file_.c_str(), nullptr, err, sizeof err);
  if (!p->m_) {
    *error = p->scene_file_ + ": MuJoCo could not load the scene: " + err;
    return nullptr;
  }
  mjModel* m = p->m_;
  // The plugin checks the timestep against the period: set it before the configuration is read.
  m->opt.timestep = sc.period_us * 1e-6 / sc.substeps;
  p->d_ = mj_makeData(m);
  // The scene's own settings: the scenario's period, substeps and filter take precedence.
  plugin::PluginConfig::Overrides ov;
  ov.period_us = sc.period_us;
  ov.substeps = sc.substeps;
  ov.velocity_filter_hz = sc.velocity_filter_hz;
  ov.robot_file = fs::absolute(sc.robot_file).lexically_normal().string();  // the controller's
  std::vector<std::string> disagree;
  auto cfg = plugin::PluginConfig::FromModel(m, fs::path(p->scene_file_).parent_path().string(),
                                             nullptr, error, &ov, &disagree);
  if (!cfg) return nullptr;
  for (const std::string& w : disagree)
    p->warnings_.push_back(p->scene_file_ + ": the scenario's " + w + " (" + sc.file + ")");
  // The robot's joints and motors (named after the plant's robot file).
  const std::array<std::string, 9> names = robot::JointNames(p->robot_);
  for (int k = 0; k < 9; ++k) {
    const int j = mj_name2id(m, mjOBJ_JOINT, names[k].c_str());
    const int a = mj_name2id(m, mjOBJ_ACTUATOR, ("m_" + names[k]).c_str());
    if (j < 0 || a < 0 || m->jnt_type[j] != mjJNT_HINGE) {
      *error = p->scene_file_ + ": no hinge joint '" + names[k] + "' with a motor 'm_" + names[k] +
               "' (names from " + sc.plant_robot_file + ")";
      return nullptr;
    }
    p->qpos_adr_[k] = m->jnt_qposadr[j];
    p->dof_adr_[k] = m->jnt_dofadr[j];
    p->actuator_[k] = a;
  }
  p->platform_body_ = mj_name2id(m, mjOBJ_BODY, "platform");
  if (p->platform_body_ < 0) {
    *error = p->scene_file_ + ": no body named 'platform'";
    return nullptr;
  }
  const int pj = m->body_jntadr[p->platform_body_];
  if (pj >= 0 && m->jnt_type[pj] == mjJNT_FREE) p->platform_dof_ = m->jnt_dofadr[pj];
  p->handle_body_ = mj_name2id(m, mjOBJ_BODY, "handle");
  const int fs_id = mj_name2id(m, mjOBJ_SENSOR, "handle_force");
  const int ts_id = mj_name2id(m, mjOBJ_SENSOR, "handle_torque");
  p->force_adr_ = fs_id >= 0 ? m->sensor_adr[fs_id] : -1;
  p->torque_adr_ = ts_id >= 0 ? m->sensor_adr[ts_id] : -1;
  p->ft_site_ = mj_name2id(m, mjOBJ_SITE, "handle_ft");
  p->qvel_step_.assign(m->nv, 0);
  if (!sc.faults.empty() && !opt.install_plugin && !opt.caller_injects_faults) {
    *error =
        sc.file + ": key 'faults': fault injection runs in-process only (rapr run, rapr faults)";
    return nullptr;
  }
  if (opt.install_plugin) {
    p->plugin_ = plugin::CreateInstalled(m, p->d_, *cfg, &sc.controller, error);
    if (!p->plugin_) return nullptr;
    // The plant's drives: the plant robot file's encoders and limits.
    plugin::HilPlugin& P = *p->plugin();
    try {
      if (sc.drives == "canopen") {
        // Nine emulated SGD7S drives and the CANopen master on an in-memory CAN FD bus.
        drives::CanopenDriveSystemConfig dc = tick::CanopenConfigFor(p->robot_, sc.period_us);
        // The master converts with the controller's belief (as the split `rapr controller`).
        dc.master_belt_ratio = P.robot().actuation.belt_ratio;
        // In-process, one lost SYNC frame is ridden through (the drive holds its last command for
        // a cycle); two in a row fault the drive (0x8100), as the master tolerates
        // max_missed_tpdo_cycles = 2. The split `rapr plant` keeps the 1.5-period window (its
        // vanished-peer test expects the fault at the first cycle without SYNC).
        dc.drive.sync_missing_tolerated = 1;
        // The scenario's fault policy (controller: on_drive_fault): degraded = the master isolates
        // one lost drive and keeps the others enabled (drives/master/master.h).
        dc.master.degraded_on_drive_fault =
            sc.controller.degraded.on_drive_fault == control::DriveFaultPolicy::kDegraded;
        auto ds = std::make_unique<drives::CanopenDriveSystem>(dc);
        if (!ds->booted()) {
          *error = "the CANopen master did not bring the nine drives to Operation enabled: " +
                   std::string(ds->master().error());
          return nullptr;
        }
        drives::CanopenDriveSystem* canopen = ds.get();
        std::unique_ptr<drives::DriveSystem> sys = std::move(ds);
        if (!sc.faults.empty()) {
          p->faults_ = std::make_unique<FaultInjection>(sc, p->platform_body_, p->handle_body_);
          sys = p->faults_->Wrap(std::move(sys), canopen, tick::JointEncoders(p->robot_));
        }
        P.SetDriveSystem(std::move(sys));
      } else {
        drives::IdealDriveSystem::Config ic = tick::IdealDriveConfigFor(
            p->robot_,
            sc.drive_latency_cycles >= 0 ? sc.drive_latency_cycles : cfg->latency_cycles);
        ic.torque_constant_scale = sc.torque_constant_scale;
        ic.encoder_noise_counts = sc.encoder_noise_counts;
        ic.noise_seed = sc.seed;
        std::unique_ptr<drives::DriveSystem> sys = std::make_unique<drives::IdealDriveSystem>(ic);
        if (!sc.faults.empty()) {
          p->faults_ = std::make_unique<FaultInjection>(sc, p->platform_body_, p->handle_body_);
          sys = p->faults_->Wrap(std::move(sys), nullptr, tick::JointEncoders(p->robot_));
        }
        P.SetDriveSystem(std::move(sys));
      }
    } catch (const std::exception& e) {
      *error = sc.plant_robot_file + ": the drives cannot be built: " + e.what();
      return nullptr;
    }
    P.Reset(m, p->d_);
  } else {
    for (int k = 0; k < 9; ++k) p->d_->ctrl[p->actuator_[k]] = 0;
  }
  ConfigurePlantModel(sc, p->dof_adr_, m);
  mj_kinematics(m, p->d_);  // body poses at qpos0 (mj_forward would run a tick via mjcb_control)
  return p;
}

PlantHalf::~PlantHalf() {
  if (plugin_) rapr_plugin_destroy(plugin_);
  if (d_) mj_deleteData(d_);
  if (m_) mj_deleteModel(m_);
}

void PlantHalf::BeginPhase(const Phase& ph) noexcept {
  op_ = &ph.op;
  handle_start_ = handle_body_ >= 0
                      ? Vector3d(Eigen::Map<const Vector3d>(d_->xpos + 3 * handle_body_))
                      : Vector3d::Zero();
  R_grip_ = handle_body_ >= 0
                ? Eigen::Matrix3d(Eigen::Map<const plugin::RowMajor3>(d_->xmat + 9 * handle_body_))
                : Eigen::Matrix3d::Identity();
}

void PlantHalf::ApplyOperator(double tp, TickRow* row) noexcept {
  ApplyOperatorWrench(m_, d_, *op_, handle_body_, handle_start_, R_grip_, tp, &row->op_force_N,
                      &row->op_torque_Nm);
  if (faults_) faults_->BeginTick(row->tick, m_, d_, &row->op_force_N);
}

void PlantHalf::JointState(drives::PlantJointState* s) const noexcept {
  for (int k = 0; k < 9; ++k) {
    s->position_rad[k] = d_->qpos[qpos_adr_[k]];
    s->velocity_rad_per_s[k] = d_->qvel[dof_adr_[k]];
  }
}

namespace {
// How often MuJoCo found a bad qpos, qvel or qacc (mj_checkPos/Vel/Acc: it warns and resets the
// state to qpos0, so a diverged state would otherwise come back finite).
int BadStateWarnings(const mjData* d) noexcept {
  return d->warning[mjWARN_BADQPOS].number + d->warning[mjWARN_BADQVEL].number +
         d->warning[mjWARN_BADQACC].number;
}
}  // namespace

bool PlantHalf::Step(const drives::PlantJointTorque* applied, TickRow* row) noexcept {
  // ctrl before mj_step = ctrl set in mjcb_control (read only in mj_fwdActuation).
  if (applied)
    for (int k = 0; k < 9; ++k) d_->ctrl[actuator_[k]] = applied->torque_Nm[k];
  for (int k = 0; k < 9; ++k) row->q_true_rad[k] = d_->qpos[qpos_adr_[k]];
  // The F/T sensors of the previous step (what the plugin's tick sees inside mj_step).
  const bool ft_sensors = force_adr_ >= 0 || torque_adr_ >= 0;
  const Vector6d ft = ft_sensors ? plugin::SensorWrench(d_, force_adr_, torque_adr_)
                                 : Vector6d(Eigen::Map<const Vector6d>(ft_prev_));
  row->time_s = d_->time;
  const int bad_before = BadStateWarnings(d_);
  if (!ft_sensors && sc_->substeps == 1) mju_copy(qvel_step_.data(), d_->qvel, m_->nv);
  mj_step(m_, d_);
  // This step's kinematics (still in xpos / xmat after mj_step).
  row->pose_true = plugin::BodyPose(d_, platform_body_);
  row->V_WP_W = plugin::BodyTwist(m_, d_, platform_body_, /*at_com=*/false);
  for (int s = 1; s < sc_->substeps; ++s) {
    if (!ft_sensors && s == sc_->substeps - 1) mju_copy(qvel_step_.data(), d_->qvel, m_->nv);
    mj_step(m_, d_);
  }
  row->time_after_s = d_->time;
  // No F/T sensors in the scene: the same reading, from this step's qacc along the handle's chain
  // (what mj_step's mj_rnePostConstraint would give, without its pass over all 21 bodies).
  if (!ft_sensors && ft_site_ >= 0 &&
      scene::ChainAcceleration(m_, d_, m_->site_bodyid[ft_site_], qvel_step_.data()))
    scene::LeafSiteForceTorque(m_, d_, ft_site_, ft_prev_, ft_prev_ + 3);
  if (ft_site_ >= 0) {
    // Signed as the force the operator puts through the handle, world frame.
    Eigen::Map<const plugin::RowMajor3> Rs(d_->site_xmat + 9 * ft_site_);
    row->ft_force_N = -(Rs * ft.head<3>());
    row->ft_torque_Nm = -(Rs * ft.tail<3>());
  }
  row->closure_violation_m = plugin::ClosureViolation(d_);
  if (platform_dof_ >= 0) {
    Eigen::Map<const plugin::RowMajor3> Rp(d_->xmat + 9 * platform_body_);
    row->A_WP_W.head<3>() = Eigen::Map<const Vector3d>(d_->qacc + platform_dof_);
    row->A_WP_W.tail<3>() = Rp * Eigen::Map<const Vector3d>(d_->qacc + platform_dof_ + 3);
  } else {
    // The platform on a ball joint (the default scene): from MuJoCo's cacc, which mj_step computed
    // for the handle's F/T sensors, or (no sensors) computed here along the platform's chain.
    if (!ft_sensors) scene::ChainAcceleration(m_, d_, platform_body_, qvel_step_.data());
    row->A_WP_W = plugin::BodyAcceleration(m_, d_, platform_body_);
  }
  row->kinetic_energy_J = d_->energy[1];
  if (handle_body_ >= 0) row->V_WH_W = plugin::BodyTwist(m_, d_, handle_body_, /*at_com=*/true);
  if (BadStateWarnings(d_) != bad_before) return false;  // MuJoCo reset a diverged state
  for (int i = 0; i < m_->nq; ++i)
    if (!std::isfinite(d_->qpos[i])) return false;
  for (int i = 0; i < m_->nv; ++i)
    if (!std::isfinite(d_->qvel[i])) return false;
  return true;
}

}  // namespace rapr::sim
