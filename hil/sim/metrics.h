// The scenario metrics (the names KnownMetrics() lists), accumulated tick by tick from what the
// plugin recorded and what the plant shows (validation data: the controller never sees it).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "hil/sim/scenario.h"
#include "plugin/mujoco/hil_plugin.h"

namespace rapr::sim {

/// One tick as the metrics see it. Forces and velocities in the world frame.
struct TickSample {
  const plugin::TickRecord* record = nullptr;
  double phase_time_s = 0;                 ///< time since the phase began (before the tick's step)
  double time_s = 0;                       ///< bench time after the tick's step
  Vector3d ft_force_N = Vector3d::Zero();  ///< handle F/T: the force the operator puts through it
  Vector3d op_force_N = Vector3d::Zero(),
           op_torque_Nm = Vector3d::Zero();     ///< operator wrench applied
  Vector6d handle_velocity = Vector6d::Zero();  ///< [angular; linear] (mj_objectVelocity order)
  Vector3d platform_accel_mps2 = Vector3d::Zero(), platform_accel_rad_per_s2 = Vector3d::Zero();
  double closure_violation_m = 0;  ///< largest connect-equality violation
  double kinetic_energy_J = 0;     ///< MuJoCo's
  double spring_energy_J = 0;      ///< 1/2 zeta^T K zeta when a task-mode spring acts, else 0
};

class RunMetrics {
 public:
  RunMetrics(const Scenario& scenario, const Pose& home, double period_s);
  /// Starts a phase. `replay_check_times_s`: bench times at which a replayed pose must be reached.
  void BeginPhase(const Phase& phase, const Vector3d& p_platform_start,
                  std::vector<double> replay_check_times_s);
  void Add(const TickSample& s);
  /// Every metric by name (the admittance fit ones only when a sinusoidal push ran long enough).
  std::map<std::string, double> Finish() const;

 private:
  const Scenario& sc_;
  Pose home_;
  double T_;
  uint64_t ticks_ = 0;
  // Current phase.
  const Phase* phase_ = nullptr;
  Vector3d p_phase_start_ = Vector3d::Zero();
  std::vector<double> replay_checks_;
  size_t replay_idx_ = 0;
  double S0_ = 0, W_op_ = 0;
  bool S0_set_ = false;
  // Accumulators.
  double track_max_ = 0, track_sum2_ = 0, orient_max_ = 0, drift_max_ = 0, pen_max_ = 0,
         wall_force_max_ = 0, peak_tau_ = 0, peak_lin_ = 0, peak_ang_ = 0, closure_max_ = 0,
         fk_max_ = 0, replay_max_ = 0, tilt_max_ = 0, torsion_max_ = 0, horiz_max_ = 0,
         vert_max_ = 0, passivity_excess_ = -1e300, final_pos_ = 0, final_ori_ = 0;
  long track_n_ = 0, sat_ticks_ = 0, fault_ticks_ = 0;
  // Admittance fit of the last sinusoidal push: F = m a + d v along the push axis.
  std::vector<double> fit_F_, fit_v_, fit_a_, fit_t_;
  double fit_freq_ = 0;
};

}  // namespace rapr::sim
