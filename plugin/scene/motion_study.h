// The 2g motion behind the scene's closure settings (plugin/scene/README.md): quintic
// point-to-point segments in +-x, +-z and diagonally (commanded peak 3.3 g), tracked with the
// model's computed torque tau = J (J^T J)^-1 (M a + C t + g) (eq. 18 with W = I, tau0 = 0) plus a
// stiff joint PD about the model's IK. Run on any generated scene, it measures the closures'
// violation, the model's FK against MuJoCo's platform pose, and the cost of each mj_step. Used by
// test_scene and by `rapr bench hil` (the formulations side by side).
#pragma once

#include <mujoco/mujoco.h>

#include <vector>

#include "plugin/robot/robot_description.h"

namespace rapr::scene {

struct MotionStudyResult {
  double peak_acc_cmd_mps2 = 0;  ///< commanded peak platform acceleration
  double peak_acc_mps2 = 0;      ///< measured: the platform origin's, mean over 5 ms
  double peak_tau_Nm = 0;
  double max_closure_m = 0;                   ///< MaxConnectViolation_m after every step
  double max_fk_dp_m = 0, max_fk_dr_rad = 0;  ///< model FK of MuJoCo's q vs MuJoCo's platform
  /// Mean thread CPU time of one mj_step (tracker not counted; the time the thread is
  /// descheduled on a loaded machine does not count); for a scene without the handle's F/T
  /// sensors plus the post-step F/T computation that replaces them (ChainAcceleration +
  /// LeafSiteForceTorque), so that scenes with and without the sensors compare fairly.
  double step_us = 0;
  double mean_solver_iter = 0;
  /// The torques applied at each step (nu per step), for ReplayStepUs.
  std::vector<double> ctrl;
  long steps = 0;
  bool ok = true;  ///< the IK/model held along the path and nothing went NaN
};

/// Runs the 2g motion from qpos0 (mj_resetData) on (m, d), a scene generated from `description`
/// (its hinges named after the description's joints, a body `platform`). Allocates (setup only).
/// @return ok = false when a name is missing, the IK fails along the path or the state goes NaN.
MotionStudyResult Run2gMotion(const robot::RobotDescription& description, const mjModel* m,
                              mjData* d);

/// The same steps again, open loop: mj_resetData, then for each step the recorded ctrl and
/// mj_step (plus the post-step F/T for a scene without the handle's F/T sensors, as in
/// Run2gMotion), timed as one batch in thread CPU time, no tracker and no timer between steps
/// (as `rapr bench hil` times its bare mj_step). @return us per step (0 when ctrl is empty or
/// does not match m->nu).
double ReplayStepUs(const mjModel* m, mjData* d, const std::vector<double>& ctrl);

}  // namespace rapr::scene
