// The scenario metrics (the names KnownMetrics() lists), accumulated tick by tick from the
// session's rows (controller estimate and plant truth: validation data, the controller never sees
// it). An observer of the in-process session (session.h); it needs the plant half for the
// platform's position at each phase start.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "hil/sim/scenario.h"
#include "hil/sim/session.h"

namespace rapr::sim {

class RunMetrics final : public SessionObserver {
 public:
  RunMetrics(const Scenario& scenario, const Pose& home, double period_s);

  /// Starts a phase. `replay_check_times_s`: bench times at which a replayed pose must be reached;
  /// `hold_end_times_s`: bench times at which a hold segment ends (HoldEndTimes), where the hold
  /// errors are sampled. Reserves the admittance fit's samples for the phase (no allocation per
  /// tick).
  void BeginPhase(const Phase& phase, const Vector3d& p_platform_start,
                  std::vector<double> replay_check_times_s, std::vector<double> hold_end_times_s);
  void Add(const TickRow& row) noexcept;
  /// Every metric by name (the admittance fit ones only when a sinusoidal push ran long enough).
  std::map<std::string, double> Finish() const;

  // SessionObserver: BeginPhase from the session's plant and controller halves, Add every tick.
  void OnPhaseBegin(Session& session, size_t phase) override;
  void OnTick(Session& /*session*/, const TickRow& row) noexcept override { Add(row); }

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
  std::vector<double> hold_checks_;  // bench times at the end of the phase's hold segments
  size_t hold_idx_ = 0;
  robot::Matrix3d R_phase_start_ = robot::Matrix3d::Identity();
  bool R_phase_start_set_ = false;
  double S0_ = 0, W_op_ = 0;
  bool S0_set_ = false;
  // Accumulators.
  double track_max_ = 0, track_sum2_ = 0, orient_max_ = 0, drift_max_ = 0, pen_max_ = 0,
         wall_force_max_ = 0, peak_tau_ = 0, peak_lin_ = 0, peak_ang_ = 0, closure_max_ = 0,
         fk_max_ = 0, replay_max_ = 0, tilt_max_ = 0, torsion_max_ = 0, horiz_max_ = 0,
         vert_max_ = 0, passivity_excess_ = -1e300, final_pos_ = 0, final_ori_ = 0,
         hold_ori_max_ = 0, hold_pos_max_ = 0, drift_rot_max_ = 0;
  long track_n_ = 0, sat_ticks_ = 0, fault_ticks_ = 0;
  // Admittance fit of the last sinusoidal push: F = m a + d v along the push axis.
  std::vector<double> fit_F_, fit_v_, fit_a_, fit_t_;
  double fit_freq_ = 0;
};

/// Bench times at which the replay of taught pose k must have arrived (end of its hold), for a
/// phase starting at t0 with `taught` poses taught so far.
std::vector<double> ReplayCheckTimes(const Phase& phase, double t0, size_t taught, double period_s);

/// Bench times at the end of each `hold` segment of a phase starting at t0 (the last tick of the
/// hold): where hold_orientation_error_max_deg / hold_position_error_max_m are taken.
std::vector<double> HoldEndTimes(const Phase& phase, double t0, double period_s);

}  // namespace rapr::sim
