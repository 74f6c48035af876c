#include "hil/sim/metrics.h"

#include <cmath>
#include <complex>

#include "hil/sim/controller_half.h"
#include "hil/sim/plant_half.h"

namespace rapr::sim {

namespace {
constexpr double kRadToDeg = 180.0 / M_PI;

double AngleBetween(const robot::Matrix3d& A, const robot::Matrix3d& B) {
  Eigen::AngleAxisd aa(Eigen::Matrix3d(A.transpose() * B));
  return std::abs(aa.angle());
}
}  // namespace

std::vector<double> ReplayCheckTimes(const Phase& ph, double t0, size_t taught, double T) {
  std::vector<double> out;
  double tt = t0;
  for (const Segment& s : ph.trajectory) {
    if (s.kind == Segment::Kind::kReplay)
      for (size_t k = 0; k < taught; ++k)
        out.push_back(tt + (k + 1) * (s.replay_segment_s + s.replay_hold_s) - T);
    tt += s.duration_s;
  }
  return out;
}

std::vector<double> HoldEndTimes(const Phase& ph, double t0, double T) {
  std::vector<double> out;
  double tt = t0;
  for (const Segment& s : ph.trajectory) {
    tt += s.duration_s;
    if (s.kind == Segment::Kind::kHold) out.push_back(tt - T);
  }
  return out;
}

RunMetrics::RunMetrics(const Scenario& scenario, const Pose& home, double period_s)
    : sc_(scenario), home_(home), T_(period_s) {}

void RunMetrics::OnPhaseBegin(Session& session, size_t pi) {
  const Phase& ph = sc_.phases[pi];
  PlantHalf* plant = session.driver().plant();
  ControllerHalf* ctrl = session.driver().controller();
  const Vector3d p0 =
      plant ? Vector3d(Eigen::Map<const Vector3d>(plant->data()->xpos + 3 * plant->platform_body()))
            : Vector3d::Zero();
  const double t0 = session.driver().time_s();
  BeginPhase(ph, p0, ReplayCheckTimes(ph, t0, ctrl ? ctrl->taught().size() : 0, T_),
             HoldEndTimes(ph, t0, T_));
}

void RunMetrics::BeginPhase(const Phase& phase, const Vector3d& p_platform_start,
                            std::vector<double> replay_check_times_s,
                            std::vector<double> hold_end_times_s) {
  phase_ = &phase;
  p_phase_start_ = p_platform_start;
  replay_checks_ = std::move(replay_check_times_s);
  replay_idx_ = 0;
  hold_checks_ = std::move(hold_end_times_s);
  hold_idx_ = 0;
  R_phase_start_set_ = false;
  S0_set_ = false;
  W_op_ = 0;
  if (phase.op.kind == OperatorSpec::Kind::kSinusoid) {
    fit_F_.clear();
    fit_v_.clear();
    fit_a_.clear();
    fit_t_.clear();
    fit_freq_ = phase.op.frequency_hz;
    const size_t n = static_cast<size_t>(std::llround(phase.duration_s / T_)) + 1;
    fit_F_.reserve(n);
    fit_v_.reserve(n);
    fit_a_.reserve(n);
    fit_t_.reserve(n);
  }
}

void RunMetrics::Add(const TickRow& r) noexcept {
  const Phase& ph = *phase_;
  const OperatorSpec& op = ph.op;
  ++ticks_;
  const Vector3d p = r.pose_true.p_WP_W;
  const Vector3d pe = p - r.pose_target.p_WP_W;
  closure_max_ = std::max(closure_max_, r.closure_violation_m);
  fk_max_ = std::max(fk_max_, (r.pose_est.p_WP_W - p).norm());
  for (int j = 0; j < 9; ++j) peak_tau_ = std::max(peak_tau_, std::abs(r.tau_cmd_Nm[j]));
  sat_ticks_ += (r.controller_flags & control::kFlagSaturated) != 0;
  fault_ticks_ += (r.controller_flags & control::kFlagFault) != 0;
  if (ticks_ > 11) {  // skip the first 11 ticks: the start transient of the constraint solver
    peak_lin_ = std::max(peak_lin_, r.A_WP_W.head<3>().norm());
    peak_ang_ = std::max(peak_ang_, r.A_WP_W.tail<3>().norm());
  }
  const Vector3d z = r.pose_true.R_WB.col(2);
  tilt_max_ = std::max(tilt_max_, std::acos(std::min(1.0, z.z())) * kRadToDeg);
  const Eigen::Quaterniond qt(r.pose_true.R_WB);
  torsion_max_ = std::max(torsion_max_, std::abs(2 * std::atan2(qt.z(), qt.w())) * kRadToDeg);
  const Vector3d off = p - home_.p_WP_W;
  horiz_max_ = std::max(horiz_max_, off.head<2>().norm());
  vert_max_ = std::max(vert_max_, std::abs(off.z()));
  if (ph.mode == control::ControlMode::kTask) {
    track_max_ = std::max(track_max_, pe.norm());
    track_sum2_ += pe.squaredNorm();
    ++track_n_;
    orient_max_ =
        std::max(orient_max_, AngleBetween(r.pose_true.R_WB, r.pose_target.R_WB) * kRadToDeg);
    while (replay_idx_ < replay_checks_.size() && r.time_after_s >= replay_checks_[replay_idx_]) {
      replay_max_ = std::max(replay_max_, pe.norm());
      ++replay_idx_;
    }
    while (hold_idx_ < hold_checks_.size() && r.time_after_s >= hold_checks_[hold_idx_]) {
      hold_pos_max_ = std::max(hold_pos_max_, pe.norm());
      hold_ori_max_ =
          std::max(hold_ori_max_, AngleBetween(r.pose_true.R_WB, r.pose_target.R_WB) * kRadToDeg);
      ++hold_idx_;
    }
  } else {
    // Passivity seen from the operator port: storage = kinetic energy + the controller's spring
    // energy (gravity is compensated); it may not grow by more than the operator's work.
    const double S = r.kinetic_energy_J + r.spring_energy_J;
    if (!S0_set_) {
      S0_ = S;
      S0_set_ = true;
    }
    // Operator power: F · v + τ · ω of the handle (twist [v; ω]).
    W_op_ += (r.op_force_N.dot(r.V_WH_W.head<3>()) + r.op_torque_Nm.dot(r.V_WH_W.tail<3>())) * T_;
    passivity_excess_ = std::max(passivity_excess_, S - S0_ - W_op_);
    if (!R_phase_start_set_) {
      R_phase_start_ = r.pose_true.R_WB;
      R_phase_start_set_ = true;
    }
    if (op.kind == OperatorSpec::Kind::kNone) {
      drift_max_ = std::max(drift_max_, (p - p_phase_start_).norm());
      drift_rot_max_ =
          std::max(drift_rot_max_, AngleBetween(R_phase_start_, r.pose_true.R_WB) * kRadToDeg);
    }
    if (ph.mode == control::ControlMode::kVirtualWall) {
      const double pen =
          (p.head<2>() - sc_.controller.wall.centre_xy_m).norm() - sc_.controller.wall.radius_m;
      if (pen > 0) {
        pen_max_ = std::max(pen_max_, pen);
        wall_force_max_ = std::max(wall_force_max_, r.ft_force_N.head<2>().norm());
      }
    }
    const double tp = r.phase_time_s;
    if (op.kind == OperatorSpec::Kind::kSinusoid && tp >= op.start_s + 1.0 / op.frequency_hz &&
        tp < op.stop_s) {
      if (fit_F_.size() < fit_F_.capacity()) {  // reserved at BeginPhase: no allocation here
        fit_F_.push_back(r.ft_force_N[op.axis]);
        fit_v_.push_back(r.V_WP_W[op.axis]);
        fit_a_.push_back(r.A_WP_W[op.axis]);
        fit_t_.push_back(tp);
      }
    }
  }
  final_pos_ = pe.norm();
  final_ori_ = AngleBetween(r.pose_true.R_WB, r.pose_target.R_WB) * kRadToDeg;
}

std::map<std::string, double> RunMetrics::Finish() const {
  std::map<std::string, double> M;
  M["ticks"] = static_cast<double>(ticks_);
  M["tracking_error_max_m"] = track_max_;
  M["tracking_error_rms_m"] = track_n_ ? std::sqrt(track_sum2_ / track_n_) : 0;
  M["orientation_error_max_deg"] = orient_max_;
  M["final_position_error_m"] = final_pos_;
  M["final_orientation_error_deg"] = final_ori_;
  M["drift_max_m"] = drift_max_;
  M["wall_penetration_max_m"] = pen_max_;
  M["wall_force_max_N"] = wall_force_max_;
  M["peak_torque_Nm"] = peak_tau_;
  M["saturation_share"] = ticks_ ? static_cast<double>(sat_ticks_) / ticks_ : 0;
  M["peak_linear_accel_mps2"] = peak_lin_;
  M["peak_angular_accel_rad_per_s2"] = peak_ang_;
  M["passivity_excess_J"] = passivity_excess_ > -1e299 ? passivity_excess_ : 0;
  M["fault_ticks"] = static_cast<double>(fault_ticks_);
  M["closure_violation_max_m"] = closure_max_;
  M["fk_error_max_m"] = fk_max_;
  M["replay_error_max_m"] = replay_max_;
  M["hold_orientation_error_max_deg"] = hold_ori_max_;
  M["hold_position_error_max_m"] = hold_pos_max_;
  M["drift_rotation_max_deg"] = drift_rot_max_;
  M["max_tilt_reached_deg"] = tilt_max_;
  M["max_torsion_reached_deg"] = torsion_max_;
  M["max_horizontal_offset_m"] = horiz_max_;
  M["max_vertical_offset_m"] = vert_max_;
  if (fit_F_.size() > 100) {
    // Least squares F = m a + d v, and the phase of F relative to v at the push frequency.
    Eigen::MatrixXd A(fit_F_.size(), 2);
    Eigen::VectorXd b(fit_F_.size());
    std::complex<double> Fc = 0, vc = 0;
    for (size_t i = 0; i < fit_F_.size(); ++i) {
      A(i, 0) = fit_a_[i];
      A(i, 1) = fit_v_[i];
      b[i] = fit_F_[i];
      const std::complex<double> w = std::polar(1.0, -2 * M_PI * fit_freq_ * fit_t_[i]);
      Fc += fit_F_[i] * w;
      vc += fit_v_[i] * w;
    }
    const Eigen::Vector2d x = A.colPivHouseholderQr().solve(b);
    M["admittance_mass_kg"] = x[0];
    M["admittance_damping_Ns_per_m"] = x[1];
    M["force_velocity_phase_deg"] = std::arg(Fc / vc) * kRadToDeg;
  }
  return M;
}

}  // namespace rapr::sim
