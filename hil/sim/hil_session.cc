#include "hil/sim/hil_session.h"

#include <cmath>
#include <filesystem>

#include "hil/sim/trajectory.h"

namespace rapr::sim {

Vector3d HandPosition(const OperatorSpec& op, const Vector3d& start, double t, Vector3d* vel) {
  Vector3d from = Vector3d::Zero();
  double t0 = 0;
  vel->setZero();
  for (const auto& [offset, dur] : op.hand_path) {
    if (t < t0 + dur) {
      double s, ds, dds;
      Quintic((t - t0) / dur, &s, &ds, &dds);
      *vel = (ds / dur) * (offset - from);
      return start + from + s * (offset - from);
    }
    from = offset;
    t0 += dur;
  }
  return start + from;
}

void ApplyOperatorWrench(const mjModel* m, mjData* d, const OperatorSpec& op, int handle_body,
                         const Vector3d& handle_start, const Eigen::Matrix3d& R_grip, double tp,
                         Vector3d* force_N, Vector3d* torque_Nm) {
  Vector3d F = Vector3d::Zero(), Tq = Vector3d::Zero();
  const bool active = handle_body >= 0 && op.kind != OperatorSpec::Kind::kNone &&
                      tp >= op.start_s && tp < op.stop_s;
  if (active) {
    mjtNum v6[6];  // [angular; linear], world frame
    mj_objectVelocity(m, d, mjOBJ_BODY, handle_body, v6, 0);
    switch (op.kind) {
      case OperatorSpec::Kind::kNone:
        break;
      case OperatorSpec::Kind::kConstant:
        F = op.force_N;
        break;
      case OperatorSpec::Kind::kSinusoid:
        F[op.axis] = op.amplitude_N * std::sin(2 * M_PI * op.frequency_hz * (tp - op.start_s) +
                                               op.phase_deg * M_PI / 180);
        break;
      case OperatorSpec::Kind::kHand: {
        Vector3d hv;
        Vector3d h = HandPosition(op, handle_start, tp - op.start_s, &hv);
        Vector3d x = Eigen::Map<const Vector3d>(d->xpos + 3 * handle_body);
        F = op.stiffness_N_per_m * (h - x) +
            op.damping_Ns_per_m * (hv - Vector3d(v6[3], v6[4], v6[5]));
        break;
      }
    }
    // The grip: the hand holds the handle's orientation like a wrist.
    Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> Rh(d->xmat + 9 * handle_body);
    Eigen::AngleAxisd aa(Eigen::Matrix3d(R_grip * Rh.transpose()));
    Tq = op.wrist_stiffness_Nm_per_rad * aa.angle() * aa.axis() -
         op.wrist_damping_Nms_per_rad * Vector3d(v6[0], v6[1], v6[2]);
  }
  if (handle_body >= 0)
    for (int c = 0; c < 3; ++c) {
      d->xfrc_applied[6 * handle_body + c] = F[c];
      d->xfrc_applied[6 * handle_body + 3 + c] = Tq[c];
    }
  *force_N = F;
  *torque_Nm = Tq;
}

void ConfigurePlantModel(const Scenario& sc, const std::array<int, 9>& dof_adr, mjModel* m) {
  m->opt.timestep = sc.period_us * 1e-6 / sc.substeps;
  m->opt.enableflags |= mjENBL_ENERGY;
  for (int dof : dof_adr) {
    m->dof_frictionloss[dof] *= sc.joint_friction_scale;
    m->dof_damping[dof] *= sc.joint_friction_scale;
  }
}

drives::CanopenDriveSystemConfig CanopenConfigFor(const robot::RobotDescription& robot,
                                                  int period_us) {
  const robot::ActuationDescription& act = robot.actuation;
  drives::CanopenDriveSystemConfig c;
  c.belt_ratio = act.belt_ratio;
  c.period_us = static_cast<uint32_t>(period_us);
  c.drive.motor.rated_torque_Nm = act.motor_rated_torque_Nm;
  c.drive.motor.peak_torque_Nm = act.motor_peak_torque_Nm;
  c.drive.motor.rotor_inertia_kgm2 = act.rotor_inertia_kgm2;
  return c;
}

std::unique_ptr<HilSession> HilSession::Create(const Scenario& sc, std::string* error) {
  std::unique_ptr<HilSession> s(new HilSession());
  char err[1024] = "";
  s->m_ = mj_loadXML(sc.scene_file.c_str(), nullptr, err, sizeof err);
  if (!s->m_) {
    *error = sc.scene_file + ": MuJoCo could not load the scene: " + err;
    return nullptr;
  }
  // The plugin checks the timestep against the period: set it before the plugin reads the model.
  s->m_->opt.timestep = sc.period_us * 1e-6 / sc.substeps;
  s->d_ = mj_makeData(s->m_);
  auto cfg = plugin::PluginConfig::FromModel(
      s->m_, std::filesystem::path(sc.scene_file).parent_path().string(), nullptr, error);
  if (!cfg) return nullptr;
  cfg->robot_file = sc.robot_file;
  cfg->period_us = sc.period_us;
  cfg->substeps = sc.substeps;
  cfg->velocity_filter_hz = sc.velocity_filter_hz;
  s->handle_ = plugin::CreateInstalled(s->m_, s->d_, *cfg, &sc.controller, error);
  if (!s->handle_) return nullptr;
  plugin::HilPlugin& P = s->plugin();
  ConfigurePlantModel(sc, P.dof_adr(), s->m_);
  if (sc.drives == "canopen") {
    // Nine emulated SGD7S drives and the CANopen master on an in-memory CAN FD bus.
    auto ds =
        std::make_unique<drives::CanopenDriveSystem>(CanopenConfigFor(P.robot(), sc.period_us));
    if (!ds->booted()) {
      *error = "the CANopen master did not bring the nine drives to Operation enabled";
      return nullptr;
    }
    P.SetDriveSystem(std::move(ds));
    P.Reset(s->m_, s->d_);
  }
  mj_kinematics(s->m_,
                s->d_);  // body poses at qpos0 (mj_forward would run a tick via mjcb_control)
  return s;
}

HilSession::~HilSession() {
  rapr_plugin_destroy(handle_);
  if (d_) mj_deleteData(d_);
  if (m_) mj_deleteModel(m_);
}

}  // namespace rapr::sim
