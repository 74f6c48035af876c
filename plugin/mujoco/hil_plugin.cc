#include "plugin/mujoco/hil_plugin.h"

#include "plugin/mujoco/plant_probe.h"
#include "plugin/tick/drive_config.h"

namespace rapr::plugin {

std::unique_ptr<HilPlugin> HilPlugin::Create(const mjModel* m, mjData* d,
                                             const PluginConfig& config,
                                             const control::ControllerConfig* controller_config,
                                             std::string* error) {
  std::unique_ptr<HilPlugin> p(new HilPlugin());
  p->config_ = config;
  try {
    p->robot_ = robot::LoadRobotDescription(config.robot_file);
  } catch (const robot::RobotFileError& e) {
    *error = e.what();
    return nullptr;
  }
  // The scene generator names the hinges and motors after the robot file's joints.
  const std::array<std::string, 9> names = robot::JointNames(p->robot_);
  for (int k = 0; k < 9; ++k) {
    const char* name = names[k].c_str();
    int j = mj_name2id(m, mjOBJ_JOINT, name);
    if (j < 0 || m->jnt_type[j] != mjJNT_HINGE) {
      *error = std::string("rapr plugin: the model has no hinge joint named '") + name + "'";
      return nullptr;
    }
    p->qpos_adr_[k] = m->jnt_qposadr[j];
    p->dof_adr_[k] = m->jnt_dofadr[j];
    std::string act = std::string("m_") + name;
    int a = mj_name2id(m, mjOBJ_ACTUATOR, act.c_str());
    if (a < 0 || m->actuator_trntype[a] != mjTRN_JOINT || m->actuator_trnid[2 * a] != j) {
      *error = "rapr plugin: the model has no motor '" + act + "' on joint " + name;
      return nullptr;
    }
    p->actuator_[k] = a;
  }
  p->platform_body_ = mj_name2id(m, mjOBJ_BODY, "platform");
  if (p->platform_body_ < 0) {
    *error = "rapr plugin: the model has no body named 'platform'";
    return nullptr;
  }
  p->handle_body_ = mj_name2id(m, mjOBJ_BODY, "handle");

  control::ControllerConfig cc = controller_config
                                     ? *controller_config
                                     : control::ControllerConfig::FromDescription(p->robot_);
  try {
    p->side_ = std::make_unique<tick::ControllerSide>(p->robot_, cc, config.period_s(),
                                                      config.velocity_filter_hz);
  } catch (const std::invalid_argument& e) {
    *error = std::string("rapr plugin: ") + e.what();
    return nullptr;
  }
  try {
    p->drives_ = std::make_unique<drives::IdealDriveSystem>(
        tick::IdealDriveConfigFor(p->robot_, config.latency_cycles));
  } catch (const std::invalid_argument& e) {
    *error = std::string("rapr plugin: ") + p->robot_.source_file + ": " + e.what();
    return nullptr;
  }
  p->Reset(m, d);
  return p;
}

void HilPlugin::Reset(const mjModel* m, mjData* d) noexcept {
  drives_->Reset();
  side_->Reset();
  step_count_ = 0;
  ticked_ = false;
  record_ = TickRecord{};
  for (int k = 0; k < 9; ++k) d->ctrl[actuator_[k]] = 0;
}

void HilPlugin::Compute(const mjModel* m, mjData* d) noexcept {
  ticked_ = (step_count_ % static_cast<uint64_t>(config_.substeps)) == 0;
  ++step_count_;
  if (!ticked_) return;  // hold ctrl between ticks

  // 1. Encoders sample the plant (state after the previous step); feedback goes to the master.
  drives::PlantJointState plant;
  for (int k = 0; k < 9; ++k) {
    plant.position_rad[k] = d->qpos[qpos_adr_[k]];
    plant.velocity_rad_per_s[k] = d->qvel[dof_adr_[k]];
  }
  drives_->SampleFeedback(plant);

  // 2. Controller: what the real one sees.
  drives::JointFeedback fb;
  drives_->ReadFeedback(&fb);
  control::Target target;
  if (target_source_) target_source_->Sample(d->time, &target);
  drives::JointCommand cmd;
  side_->Tick(fb, target_source_ ? &target : nullptr, &cmd);
  const control::ControllerOutput& out_ = side_->output();

  // 3. Command -> drives -> MuJoCo ctrl.
  drives_->WriteCommand(cmd);
  drives::PlantJointTorque applied;
  drives_->ProcessCycle(static_cast<uint32_t>(config_.period_us), &applied);
  for (int k = 0; k < 9; ++k) d->ctrl[actuator_[k]] = applied.torque_Nm[k];

  // 4. The record (validation data from MuJoCo is only logged, never fed back).
  TickRecord& r = record_;
  ++r.tick;
  r.time_s = d->time;
  r.q_meas_rad = side_->q_meas_rad();
  r.qdot_est_rad_per_s = side_->qdot_est_rad_per_s();
  r.q_true_rad = plant.position_rad;
  for (int k = 0; k < 9; ++k) {
    r.tau_cmd_Nm[k] = out_.tau_Nm[k];
    r.tau_applied_Nm[k] = applied.torque_Nm[k];
  }
  r.pose_est = out_.pose;
  r.twist_est = out_.twist;
  r.pose_true = BodyPose(d, platform_body_);
  r.target = side_->target();
  r.saturation_scale = out_.saturation_scale;
  r.mode = out_.active_mode;
  r.controller_flags = out_.flags;
  r.drive_fault_mask = fb.fault_mask;
  r.all_fresh = fb.all_fresh;
}

}  // namespace rapr::plugin
