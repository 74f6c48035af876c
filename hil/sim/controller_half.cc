#include "hil/sim/controller_half.h"

namespace rapr::sim {

ControllerHalf::ControllerHalf(const Scenario& sc, tick::ControllerSide* side, const Pose& home)
    : sc_(sc), side_(side), start_pose_(home) {
  size_t n = 0;
  for (const Phase& ph : sc.phases) n += ph.record_at_s.size();
  taught_.reserve(n);
}

void ControllerHalf::BeginPhase(size_t pi, double t0_s) {
  const Phase& ph = sc_.phases[pi];
  phase_ = pi;
  rec_idx_ = 0;
  // After a collaborative phase the trajectory starts where the robot is (as the controller sees
  // it).
  if (pi > 0 && prev_mode_ != control::ControlMode::kTask) start_pose_ = side_->output().pose;
  traj_ = std::make_unique<Trajectory>(ph.trajectory, start_pose_, t0_s, taught_);
  side_->controller().SetMode(ph.mode);
}

void ControllerHalf::Sample(double t_s, control::Target* target) noexcept {
  traj_->Sample(t_s, target);
}

void ControllerHalf::Tick(const drives::JointFeedback& fb, double t_s,
                          drives::JointCommand* cmd) noexcept {
  control::Target target;
  Sample(t_s, &target);
  side_->Tick(fb, &target, cmd);
}

void ControllerHalf::AfterTick(double tp, uint32_t fault_mask, TickRow* row) noexcept {
  const control::ControllerOutput& out = side_->output();
  const Phase& ph = sc_.phases[phase_];
  // Teach: record the pose the controller sees.
  for (; rec_idx_ < ph.record_at_s.size() && tp + 1e-12 >= ph.record_at_s[rec_idx_]; ++rec_idx_)
    if (taught_.size() < taught_.capacity()) taught_.push_back(out.pose);
  row->mode = static_cast<int>(out.active_mode);
  row->controller_flags = out.flags;
  row->drive_fault_mask = fault_mask;
  row->saturation_scale = out.saturation_scale;
  row->q_meas_rad = side_->q_meas_rad();
  row->qdot_est_rad_per_s = side_->qdot_est_rad_per_s();
  for (int k = 0; k < 9; ++k) row->tau_cmd_Nm[k] = out.tau_Nm[k];
  row->pose_est = out.pose;
  row->pose_target = side_->target().pose;
  row->spring_energy_J = 0;
  if (ph.mode == control::ControlMode::kVirtualWall && (out.flags & control::kFlagOutsideWall)) {
    const Vector6d& zeta = side_->controller().impedance().zeta;
    row->spring_energy_J = 0.5 * zeta.dot(sc_.controller.task_gains.K * zeta);
  }
}

void ControllerHalf::EndPhase() {
  prev_mode_ = sc_.phases[phase_].mode;
  start_pose_ = traj_->final_pose();
}

}  // namespace rapr::sim
