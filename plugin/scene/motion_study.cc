#include "plugin/scene/motion_study.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <ctime>
#include <vector>

#include "plugin/robot/dynamics.h"
#include "plugin/robot/kinematics.h"
#include "plugin/scene/mjcf_io.h"

namespace rapr::scene {
namespace {

using robot::Matrix96d;
using robot::Pose;
using robot::Vector3d;
using robot::Vector6d;
using robot::Vector9d;

struct Desired {
  Pose pose;
  Vector6d twist = Vector6d::Zero();  // [v; w], base frame
  Vector6d accel = Vector6d::Zero();
};

// Quintic 0 -> 1 over T: s, s', s''.
void Quintic(double t, double T, double* s, double* sd, double* sdd) {
  double x = std::min(std::max(t / T, 0.0), 1.0);
  *s = x * x * x * (10 - 15 * x + 6 * x * x);
  *sd = (t < 0 || t > T) ? 0 : 30 * x * x * (1 - x) * (1 - x) / T;
  *sdd = (t < 0 || t > T) ? 0 : 60 * x * (1 - x) * (1 - 2 * x) / (T * T);
}

Desired Interpolate(const Pose& a, const Pose& b, double t, double T) {
  double s, sd, sdd;
  Quintic(t, T, &s, &sd, &sdd);
  Eigen::AngleAxisd aa(b.R_WB * a.R_WB.transpose());
  Desired des;
  Vector3d dp = b.p_WP_W - a.p_WP_W;
  des.pose.p_WP_W = a.p_WP_W + s * dp;
  des.pose.R_WB = Eigen::AngleAxisd(s * aa.angle(), aa.axis()).toRotationMatrix() * a.R_WB;
  des.twist << sd * dp, sd * aa.angle() * aa.axis();
  des.accel << sdd * dp, sdd * aa.angle() * aa.axis();
  return des;
}

// This thread's CPU time: on a shared machine the time a step is descheduled does not count.
double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace

MotionStudyResult Run2gMotion(const robot::RobotDescription& D, const mjModel* m, mjData* d) {
  MotionStudyResult r;
  const auto names = robot::JointNames(D);
  int qadr[9], dadr[9], act[9];
  for (int k = 0; k < 9; ++k) {
    const int j = mj_name2id(m, mjOBJ_JOINT, names[k].c_str());
    act[k] = mj_name2id(m, mjOBJ_ACTUATOR, ("m_" + names[k]).c_str());
    if (j < 0 || act[k] < 0) return r.ok = false, r;
    qadr[k] = m->jnt_qposadr[j];
    dadr[k] = m->jnt_dofadr[j];
  }
  const int platform = mj_name2id(m, mjOBJ_BODY, "platform");
  if (platform < 0) return r.ok = false, r;
  // A scene without MuJoCo's handle F/T sensors: the plant computes their reading (and the
  // platform's acceleration) after each step along the handle's chain; that is counted in the
  // step's cost, since mj_step does it for a scene with the sensors.
  const int ft_site = mj_name2id(m, mjOBJ_SITE, "handle_ft");
  const bool post_step_ft = ft_site >= 0 && mj_name2id(m, mjOBJ_SENSOR, "handle_force") < 0 &&
                            mj_name2id(m, mjOBJ_SENSOR, "handle_torque") < 0;
  std::vector<mjtNum> qvel_step(m->nv);
  auto q = [&] {
    Vector9d v;
    for (int k = 0; k < 9; ++k) v[k] = d->qpos[qadr[k]];
    return v;
  };
  auto qdot = [&] {
    Vector9d v;
    for (int k = 0; k < 9; ++k) v[k] = d->qvel[dadr[k]];
    return v;
  };
  robot::RobotKinematics kin(D);
  robot::RobotDynamics dyn(D);
  const double kp_Nm_per_rad = 3000, kd_Nms_per_rad = 12;
  struct Seg {
    Vector3d to;
    double T;
  };
  const std::vector<Seg> segs = {{{0.06, 0, 0}, 0.12},   {{-0.06, 0, 0}, 0.17}, {{0, 0, 0}, 0.12},
                                 {{0, 0, 0.06}, 0.12},   {{0, 0, -0.06}, 0.17}, {{0, 0, 0}, 0.12},
                                 {{0.04, 0, 0.04}, 0.1}, {{0, 0, 0}, 0.1}};
  const double dt = m->opt.timestep;
  std::vector<Vector3d> vel;
  double step_s = 0;
  const Pose home = D.home;
  Pose from = home;
  mj_resetData(m, d);
  mj_forward(m, d);
  for (const Seg& sg : segs) {
    Pose to = home;
    to.p_WP_W = home.p_WP_W + sg.to;
    for (double t = 0; t < sg.T + 0.02; t += dt) {
      const Desired des = Interpolate(from, to, t, sg.T);
      r.peak_acc_cmd_mps2 = std::max(r.peak_acc_cmd_mps2, des.accel.head<3>().norm());
      // Computed torque + joint PD about the IK.
      Vector9d qd;
      if (kin.InverseKinematics(des.pose, &qd) != robot::IkStatus::kOk) return r.ok = false, r;
      robot::KinematicState st;
      kin.Evaluate(des.pose, qd, &st);
      if (!st.valid) return r.ok = false, r;
      Matrix96d Jdot;
      kin.JacobianDerivative(st, des.twist, &Jdot);
      robot::DynamicsTerms terms;
      dyn.Compute(st, des.twist, Jdot, robot::DynamicsOptions{}, &terms);
      const Vector6d u = terms.M * des.accel + terms.C * des.twist + terms.g;
      const Eigen::LLT<robot::Matrix6d> llt(st.J.transpose() * st.J);
      if (llt.info() != Eigen::Success) return r.ok = false, r;
      const Vector9d tau_ff = st.J * llt.solve(u);
      const Vector9d tau =
          tau_ff + kp_Nm_per_rad * (qd - q()) + kd_Nms_per_rad * (st.J * des.twist - qdot());
      for (int k = 0; k < 9; ++k) {
        d->ctrl[act[k]] = tau[k];
        if (k == 8) r.ctrl.insert(r.ctrl.end(), d->ctrl, d->ctrl + m->nu);
        r.peak_tau_Nm = std::max(r.peak_tau_Nm, std::abs(tau[k]));
      }
      const double t0 = ThreadCpuSeconds();
      if (post_step_ft) mju_copy(qvel_step.data(), d->qvel, m->nv);
      mj_step(m, d);
      if (post_step_ft) {
        mjtNum f[3], t[3];
        ChainAcceleration(m, d, m->site_bodyid[ft_site], qvel_step.data());
        LeafSiteForceTorque(m, d, ft_site, f, t);
      }
      step_s += ThreadCpuSeconds() - t0;
      ++r.steps;
      r.mean_solver_iter += d->solver_iter;
      mj_kinematics(m, d);  // mj_step leaves xpos at the pre-integration qpos
      mj_comPos(m, d);      // cdof for the velocity below
      // The platform origin's velocity (world), its acceleration as the mean over 5 ms.
      mjtNum v6[6];
      mj_objectVelocity(m, d, mjOBJ_XBODY, platform, v6, 0);
      vel.emplace_back(v6[3], v6[4], v6[5]);
      if (vel.size() > 10)
        r.peak_acc_mps2 =
            std::max(r.peak_acc_mps2, (vel.back() - vel[vel.size() - 11]).norm() / (10 * dt));
      const double c = MaxConnectViolation_m(m, d);
      if (!(c == c)) return r.ok = false, r;
      r.max_closure_m = std::max(r.max_closure_m, c);
      Pose fk;
      if (!kin.ForwardKinematics(q(), &fk)) return r.ok = false, r;
      const Eigen::Vector3d p(d->xpos + 3 * platform);
      const mjtNum* xq = d->xquat + 4 * platform;
      const Eigen::Matrix3d R =
          Eigen::Quaterniond(xq[0], xq[1], xq[2], xq[3]).normalized().toRotationMatrix();
      r.max_fk_dp_m = std::max(r.max_fk_dp_m, (fk.p_WP_W - p).norm());
      r.max_fk_dr_rad =
          std::max(r.max_fk_dr_rad, Eigen::AngleAxisd(fk.R_WB.transpose() * R).angle());
    }
    from = to;
  }
  r.step_us = 1e6 * step_s / r.steps;
  r.mean_solver_iter /= r.steps;
  return r;
}

double ReplayStepUs(const mjModel* m, mjData* d, const std::vector<double>& ctrl) {
  if (m->nu < 1 || ctrl.empty() || ctrl.size() % m->nu != 0) return 0;
  const int ft_site = mj_name2id(m, mjOBJ_SITE, "handle_ft");
  const bool post_step_ft = ft_site >= 0 && mj_name2id(m, mjOBJ_SENSOR, "handle_force") < 0 &&
                            mj_name2id(m, mjOBJ_SENSOR, "handle_torque") < 0;
  std::vector<mjtNum> qvel_step(m->nv);
  const size_t steps = ctrl.size() / m->nu;
  mj_resetData(m, d);
  mj_forward(m, d);
  mjtNum f[3], t[3];
  const double t0 = ThreadCpuSeconds();
  for (size_t s = 0; s < steps; ++s) {
    mju_copy(d->ctrl, ctrl.data() + s * m->nu, m->nu);
    if (post_step_ft) mju_copy(qvel_step.data(), d->qvel, m->nv);
    mj_step(m, d);
    if (post_step_ft) {
      ChainAcceleration(m, d, m->site_bodyid[ft_site], qvel_step.data());
      LeafSiteForceTorque(m, d, ft_site, f, t);
    }
  }
  return 1e6 * (ThreadCpuSeconds() - t0) / static_cast<double>(steps);
}

}  // namespace rapr::scene
