// The load of a single emulated drive on the wall clock (`rapr node --clock wall --load`): the
// motor shaft with the joint's inertia and friction reflected through the belt, so that CST moves
// it and CSV/CSP regulate it. One rigid body on the motor side, no gravity and no coupling to the
// other joints (the closed chains of the robot are `rapr plant`'s business):
//   J_m ω' = τ_m − b_m ω − c_m sign(ω)   (stiction: ω stays 0 while |τ_m| ≤ c_m)
//   J_m = rotor + (joint-side inertia + the crank the joint carries) / N²,
//   c_m = c / N, b_m = b / N² (N = belt ratio: joint torque = N · motor torque, joint angle =
//   motor angle / N).
// Semi-implicit Euler (velocity first, then position with the new velocity); viscous damping is
// implicit, so any step is stable. noexcept, no allocation.
#pragma once

#include <cmath>

namespace rapr::drives {

struct NodeLoad {
  bool enabled = false;
  double inertia_kgm2 = 0;         ///< motor side, > 0 when enabled
  double coulomb_Nm = 0;           ///< motor side
  double viscous_Nms_per_rad = 0;  ///< motor side
  double angle_rad = 0;            ///< motor angle
  double velocity_rad_per_s = 0;   ///< motor velocity

  /// Advances the load by dt under the mean motor torque `torque_Nm` of the step.
  void Step(double torque_Nm, double dt_s) noexcept {
    if (!enabled || !(inertia_kgm2 > 0) || !(dt_s > 0)) return;
    const double J = inertia_kgm2, w = velocity_rad_per_s;
    if (w == 0 && std::fabs(torque_Nm) <= coulomb_Nm) return;  // sticks
    const double dir = w != 0 ? (w > 0 ? 1.0 : -1.0) : (torque_Nm > 0 ? 1.0 : -1.0);
    double w1 = (J * w + dt_s * (torque_Nm - coulomb_Nm * dir)) / (J + dt_s * viscous_Nms_per_rad);
    if (w != 0 && w1 * w < 0 && std::fabs(torque_Nm) <= coulomb_Nm) w1 = 0;  // friction stops it
    velocity_rad_per_s = std::isfinite(w1) ? w1 : 0;
    angle_rad += velocity_rad_per_s * dt_s;
  }
};

}  // namespace rapr::drives
