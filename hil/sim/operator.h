// The scenario's simulated operator (scenario.h's OperatorSpec) acting on the MuJoCo plant's
// handle.
#pragma once

#include <mujoco/mujoco.h>

#include "hil/sim/scenario.h"

namespace rapr::sim {

/// The hand's position on its path at phase time `t` (quintic between the cumulative waypoints,
/// offsets from `start`), with its velocity in *vel.
Vector3d HandPosition(const OperatorSpec& op, const Vector3d& start, double t, Vector3d* vel);

/// The hand's rotation on its path at phase time `t` (rotation vector, rad, base frame; the same
/// quintic timing as HandPosition), with its angular velocity in *omega.
Vector3d HandRotation(const OperatorSpec& op, double t, Vector3d* omega);

/// The operator's wrench on the handle at phase time `tp` (world frame, at the handle's centre of
/// mass): the push or hand force, and the grip's wrist torque holding the orientation `R_grip`
/// (for a hand, turned by HandRotation along its path).
/// Written into d->xfrc_applied of `handle_body` (a negative body: nothing is applied, zeros out).
/// noexcept, no allocation.
void ApplyOperatorWrench(const mjModel* m, mjData* d, const OperatorSpec& op, int handle_body,
                         const Vector3d& handle_start, const Eigen::Matrix3d& R_grip, double tp,
                         Vector3d* force_N, Vector3d* torque_Nm) noexcept;

}  // namespace rapr::sim
