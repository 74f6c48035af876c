#include "hil/sim/operator.h"

#include <cmath>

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

Vector3d HandRotation(const OperatorSpec& op, double t, Vector3d* omega) {
  Vector3d from = Vector3d::Zero();
  double t0 = 0;
  omega->setZero();
  for (size_t i = 0; i < op.hand_path.size() && i < op.hand_rotation_rad.size(); ++i) {
    const double dur = op.hand_path[i].second;
    const Vector3d& to = op.hand_rotation_rad[i];
    if (t < t0 + dur) {
      double s, ds, dds;
      Quintic((t - t0) / dur, &s, &ds, &dds);
      *omega = (ds / dur) * (to - from);
      return from + s * (to - from);
    }
    from = to;
    t0 += dur;
  }
  return from;
}

void ApplyOperatorWrench(const mjModel* m, mjData* d, const OperatorSpec& op, int handle_body,
                         const Vector3d& handle_start, const Eigen::Matrix3d& R_grip, double tp,
                         Vector3d* force_N, Vector3d* torque_Nm) noexcept {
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
    // The grip: the hand holds the handle's orientation like a wrist (a hand turns it along its
    // path).
    Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> Rh(d->xmat + 9 * handle_body);
    Vector3d w_hand = Vector3d::Zero();
    Eigen::Matrix3d R_target = R_grip;
    if (op.kind == OperatorSpec::Kind::kHand) {
      const Vector3d phi = HandRotation(op, tp - op.start_s, &w_hand);
      if (phi.norm() > 0) R_target = Eigen::AngleAxisd(phi.norm(), phi.normalized()) * R_grip;
    }
    Eigen::AngleAxisd aa(Eigen::Matrix3d(R_target * Rh.transpose()));
    Tq = op.wrist_stiffness_Nm_per_rad * aa.angle() * aa.axis() -
         op.wrist_damping_Nms_per_rad * (Vector3d(v6[0], v6[1], v6[2]) - w_hand);
  }
  if (handle_body >= 0)
    for (int c = 0; c < 3; ++c) {
      d->xfrc_applied[6 * handle_body + c] = F[c];
      d->xfrc_applied[6 * handle_body + 3 + c] = Tq[c];
    }
  *force_N = F;
  *torque_Nm = Tq;
}

}  // namespace rapr::sim
