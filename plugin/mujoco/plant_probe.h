// What the bench reads off the MuJoCo plant (validation data; the controller never sees it): the
// platform's pose and twist, the handle's F/T sensor, the closed chains' violation. One
// implementation for the plugin's tick record and the session's plant side (hil/sim/plant_half.h).
// noexcept, no allocation.
#pragma once

#include <algorithm>
#include <cmath>

#include <mujoco/mujoco.h>

#include "plugin/robot/types.h"

namespace rapr::plugin {

using RowMajor3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

/// Pose X_WB of `body` from the last kinematics pass (xpos, xmat).
inline robot::Pose BodyPose(const mjData* d, int body) noexcept {
  robot::Pose p;
  p.p_WP_W = Eigen::Map<const Eigen::Vector3d>(d->xpos + 3 * body);
  p.R_WB = Eigen::Map<const RowMajor3>(d->xmat + 9 * body);
  return p;
}

/// Twist [v; ω] in the world frame of `body` (MuJoCo's [ω; v] reordered): v of the body frame's
/// origin (`at_com` false, e.g. the platform's P) or of its centre of mass (`at_com` true, where
/// xfrc_applied acts). Needs the velocity stage (cvel) of the current step.
inline robot::Vector6d BodyTwist(const mjModel* m, const mjData* d, int body,
                                 bool at_com) noexcept {
  mjtNum v6[6];
  mj_objectVelocity(m, d, at_com ? mjOBJ_BODY : mjOBJ_XBODY, body, v6, 0);
  robot::Vector6d V;
  V << v6[3], v6[4], v6[5], v6[0], v6[1], v6[2];
  return V;
}

/// Acceleration [a; α] in the world frame of `body`'s frame origin (e.g. the platform's P), from
/// MuJoCo's cacc of the current step: valid after mj_step when mj_rnePostConstraint ran in it (a
/// force, torque or accelerometer sensor in the model makes mj_sensorAcc run it: `--ft-sensors`,
/// `--legacy` scenes), or after scene::ChainAcceleration on the body's path (hil/sim's plant does
/// that for the shipped scene, which has no in-step sensors since issue 13). MuJoCo's cacc carries -gravity (the world body's acceleration is
/// set to -g so that accelerometers read specific force); it is added back, so a body at rest reads
/// zero. Needed for a platform without a freejoint (the ball mount); with a freejoint this equals the
/// freejoint's qacc (world linear, body-frame angular rotated to world) to rounding (test_plugin).
inline robot::Vector6d BodyAcceleration(const mjModel* m, const mjData* d, int body) noexcept {
  mjtNum a6[6];
  mj_objectAcceleration(m, d, mjOBJ_XBODY, body, a6, 0);
  robot::Vector6d A;
  A << a6[3] + m->opt.gravity[0], a6[4] + m->opt.gravity[1], a6[5] + m->opt.gravity[2], a6[0],
      a6[1], a6[2];
  return A;
}

/// The F/T sensor pair's reading [f; τ] in its site frame (zeros for a missing sensor, adr < 0).
inline robot::Vector6d SensorWrench(const mjData* d, int force_adr, int torque_adr) noexcept {
  robot::Vector6d w = robot::Vector6d::Zero();
  if (force_adr >= 0) w.head<3>() = Eigen::Map<const Eigen::Vector3d>(d->sensordata + force_adr);
  if (torque_adr >= 0) w.tail<3>() = Eigen::Map<const Eigen::Vector3d>(d->sensordata + torque_adr);
  return w;
}

/// Largest |violation| of the equality constraints (the closed chains' connects), m.
inline double ClosureViolation(const mjData* d) noexcept {
  double c = 0;
  for (int i = 0; i < d->nefc; ++i)
    if (d->efc_type[i] == mjCNSTR_EQUALITY) c = std::max(c, std::abs(d->efc_pos[i]));
  return c;
}

}  // namespace rapr::plugin
