// The parity test of the encoder consistency monitor (ControllerSide::Monitor, the formulas of
// control::DegradedConfig): 9 encoders for 6 DoF leave a 3-dimensional parity space. Over one
// window, dq = q(now) - q(old) and Jm = (J(now) + J(old)) / 2 (the trapezoid: dq = integral of
// J(x) t dt ~ Jm dx); the least-squares motion dx = (Jm^T Jm)^-1 Jm^T dq and the parity residual
// r = dq - Jm dx = (I - Jm (Jm^T Jm)^-1 Jm^T) dq. Header-only, noexcept, no allocation.
// Computed once per tick: Jm^T Jm as its 21 distinct dot products (robot::Gram), a fixed-size
// Cholesky factor (cholesky6.h) and one solve, reused for r and the linearisation term. Tested
// against the straightforward Eigen form (Eigen::LLT, the solve written twice) in
// tests/tick/test_tick.cc.
#pragma once

#include <cmath>

#include "plugin/robot/types.h"
#include "plugin/tick/cholesky6.h"

namespace rapr::tick {

struct EncoderParity {
  /// Evaluates the window (J_now, J_old, dq = q(now) - q(old), rad). Returns false when Jm^T Jm is
  /// not positive definite (the other members are then meaningless). Sets:
  ///  - residual_rad = |r|;
  ///  - threshold_rad = threshold0_rad + relative * |dq| + |(J_now - J_old) dx|: the floor, a
  ///    share of the motion and the linearisation's own error (how differently the two ends' J
  ///    map the fitted motion dx; near a leg's singular configuration J changes within the window
  ///    and this term, not a fault, dominates the residual).
  bool Evaluate(const robot::Matrix96d& J_now, const robot::Matrix96d& J_old,
                const robot::Vector9d& dq, double threshold0_rad, double relative) noexcept {
    Jm = (J_now + J_old) * 0.5;
    if (!chol.Factor(robot::Gram(Jm))) return false;
    robot::Vector6d rhs;
    rhs.noalias() = Jm.transpose() * dq;
    const robot::Vector6d dx = chol.Solve(rhs);
    r = dq;
    r.noalias() -= Jm * dx;
    residual_rad = r.norm();
    robot::Vector9d lin;
    lin.noalias() = (J_now - J_old) * dx;
    threshold_rad = threshold0_rad + relative * dq.norm() + lin.norm();
    return true;
  }

  /// Isolation, after a successful Evaluate(): a fault f in joint m gives r = P e_m f
  /// (P = I - Jm (Jm^T Jm)^-1 Jm^T, symmetric, idempotent); the joint whose P e_m explains most of
  /// r has the largest |r_m| / sqrt(P_mm). Joints with P_mm <= 1e-9 (the others cannot check them)
  /// are skipped; -1 when none is left.
  int Isolate() const noexcept {
    int best = -1;
    double best_score = -1;
    for (int m = 0; m < 9; ++m) {
      const robot::Vector6d Jr = Jm.row(m).transpose();
      const double Pmm = 1.0 - Jr.dot(chol.Solve(Jr));
      if (!(Pmm > 1e-9)) continue;
      const double score = std::abs(r[m]) / std::sqrt(Pmm);
      if (score > best_score) {
        best_score = score;
        best = m;
      }
    }
    return best;
  }

  robot::Matrix96d Jm;  ///< (J_now + J_old) / 2
  robot::Vector9d r;    ///< the parity residual, rad
  Cholesky6 chol;       ///< of Jm^T Jm
  double residual_rad = 0, threshold_rad = 0;
};

}  // namespace rapr::tick
