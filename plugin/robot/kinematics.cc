#include "plugin/robot/kinematics.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>

#include "plugin/robot/sincos.h"

namespace rapr::robot {

const char* ToString(IkStatus s) noexcept {
  switch (s) {
    case IkStatus::kOk:
      return "ok";
    case IkStatus::kUnreachable:
      return "unreachable";
    case IkStatus::kOutsideLimits:
      return "outside joint limits";
    case IkStatus::kNotFinite:
      return "not finite";
  }
  return "?";
}

namespace {
// Eq. (3): the frame of a triangle a b c: x towards a (from `centre`), z its normal (a b c
// counter-clockwise), y = z x x.
Matrix3d TriangleFrame(const Vector3d& a, const Vector3d& b, const Vector3d& c,
                       const Vector3d& centre) {
  Matrix3d F;
  Vector3d z = (b - a).cross(c - a).normalized();
  Vector3d x = (a - centre);
  x = (x - z * z.dot(x)).normalized();
  F.col(0) = x;
  F.col(1) = z.cross(x);
  F.col(2) = z;
  return F;
}

// X = K^-1 B for a lower-triangular 3x3 K (K_li, eq. 6), by forward substitution (fixed size, no
// temporaries: Eigen's triangularView solve takes its blocked dynamic-size path here). The three
// pivots' reciprocals first, then products (issue 13: the substitution is a chain, and a division
// takes ~3x a product's latency; a row of 6 took three divisions).
template <typename Rhs, typename Dst>
void SolveLower3(const Matrix3d& K, const Rhs& B, Dst&& X) {
  const double inv0 = 1.0 / K(0, 0), inv1 = 1.0 / K(1, 1), inv2 = 1.0 / K(2, 2);
  X.row(0) = B.row(0) * inv0;
  X.row(1) = (B.row(1) - K(1, 0) * X.row(0)) * inv1;
  X.row(2) = (B.row(2) - K(2, 0) * X.row(0) - K(2, 1) * X.row(1)) * inv2;
}
}  // namespace

RobotKinematics::RobotKinematics(const RobotDescription& description) : d_(description) {
  for (int i = 0; i < kNumLegs; ++i) {
    const LegDescription& L = d_.legs[i];
    for (int k = 0; k < 3; ++k) {
      const CrankJoint& j = L.joints[k];
      axis_x_c0_[i][k] = j.axis_W.cross(j.crank_at_zero_W_m);
    }
    inv_distal_length_[i] = 1.0 / L.distal_link_length_m;
    for (int j = 0; j < 2; ++j) {
      lambda_[i][j] = L.rod_attachment_m[j] / L.distal_link_length_m;
      inv_rod_length_[i][j] = 1.0 / L.rod_length_m[j];
      inv_two_e_[i][j] = 1.0 / (2 * L.rod_attachment_m[j]);
    }
  }
  const auto& u = d_.platform.u_B_m;
  u_bar_B_m_.setZero();
  for (int i = 0; i < 3; ++i) u_bar_B_m_ += u[i] / 3.0;
  frame_u_T_ = TriangleFrame(u[0], u[1], u[2], u_bar_B_m_).transpose();
}

void RobotKinematics::CrankTips(int leg, const Vector3d& q, Tips* tips) const noexcept {
  for (int k = 0; k < 3; ++k) (*tips)[k] = CrankTip(leg, k, q[k]);
}

// Inline (private, used in this file only): the nine tips of a tick stay in AllCrankTips's loop.
inline Vector3d RobotKinematics::TipFrom(int leg, int k, double sin_q,
                                         double cos_q) const noexcept {
  const CrankJoint& j = d_.legs[leg].joints[k];
  return j.pivot_W_m + cos_q * j.crank_at_zero_W_m + sin_q * axis_x_c0_[leg][k];
}

Vector3d RobotKinematics::CrankTip(int leg, int k, double q) const noexcept {
  double s, c;
  SinCos(q, &s, &c);  // bitwise AllCrankTips's SinCos9 (sincos.h)
  return TipFrom(leg, k, s, c);
}

void RobotKinematics::AllCrankTips(const Vector9d& q, std::array<Tips, 3>* tips) const noexcept {
  // Issue 13: the nine sines and cosines two at a time (sincos.h), the same tips as CrankTip's.
  double s[9], c[9];
  SinCos9(q.data(), s, c);
  for (int i = 0; i < kNumLegs; ++i)
    for (int k = 0; k < 3; ++k) (*tips)[i][k] = TipFrom(i, k, s[3 * i + k], c[3 * i + k]);
}

bool RobotKinematics::WrapIntoLimits(int leg, int k, double* q) const noexcept {
  const CrankJoint& j = d_.legs[leg].joints[k];
  double x = std::fmod(*q - j.limit_lower_rad, 2 * M_PI);
  if (x < 0) x += 2 * M_PI;
  *q = j.limit_lower_rad + x;
  return *q <= j.limit_upper_rad + 1e-12;
}

namespace {
// Solves alpha cos q + beta sin q = c on the branch `sign`; false when there is no real solution.
bool SolveCrank(double alpha, double beta, double c, int sign, double* q) {
  double r = std::hypot(alpha, beta);
  if (!(r > 0)) return false;
  double ratio = c / r;
  if (ratio > 1.0 || ratio < -1.0) {
    // Tolerate round-off at the boundary of the reachable set.
    if (std::abs(ratio) > 1.0 + 1e-12) return false;
    ratio = ratio > 0 ? 1.0 : -1.0;
  }
  *q = std::atan2(beta, alpha) + sign * std::acos(ratio);
  return true;
}
}  // namespace

IkStatus RobotKinematics::LegInverse(int leg, const Vector3d& s, Vector3d* q) const noexcept {
  if (!s.allFinite()) return IkStatus::kNotFinite;
  const LegDescription& L = d_.legs[leg];
  bool in_limits = true;
  auto solve = [&](int k, const Vector3d& target, double length, double* qk) {
    const CrankJoint& j = L.joints[k];
    Vector3d w = target - j.pivot_W_m;
    double alpha = w.dot(j.crank_at_zero_W_m);
    double beta = w.dot(axis_x_c0_[leg][k]);
    double c = 0.5 * (w.squaredNorm() + j.crank_at_zero_W_m.squaredNorm() - length * length);
    if (!SolveCrank(alpha, beta, c, j.ik_branch_sign, qk)) return false;
    in_limits &= WrapIntoLimits(leg, k, qk);
    return true;
  };
  if (!solve(0, s, L.distal_link_length_m, &(*q)[0])) return IkStatus::kUnreachable;
  Vector3d B = CrankTip(leg, 0, (*q)[0]);
  Vector3d d = (s - B) / L.distal_link_length_m;
  for (int j = 0; j < 2; ++j) {
    Vector3d E = B + L.rod_attachment_m[j] * d;
    if (!solve(j + 1, E, L.rod_length_m[j], &(*q)[j + 1])) return IkStatus::kUnreachable;
  }
  return in_limits ? IkStatus::kOk : IkStatus::kOutsideLimits;
}

bool RobotKinematics::LegForward(int leg, const Vector3d& q, Vector3d* s) const noexcept {
  if (!q.allFinite()) return false;
  Tips tips;
  CrankTips(leg, q, &tips);
  return LegForwardFromTips(leg, tips, s);
}

bool RobotKinematics::LegForwardFromTips(int leg, const Tips& tips, Vector3d* s) const noexcept {
  const LegDescription& L = d_.legs[leg];
  const Vector3d& B = tips[0];
  Vector3d b[2];
  double h[2];
  for (int j = 0; j < 2; ++j) {
    b[j] = B - tips[j + 1];
    double e = L.rod_attachment_m[j];
    h[j] = (L.rod_length_m[j] * L.rod_length_m[j] - b[j].squaredNorm() - e * e) *
           inv_two_e_[leg][j];
  }
  // d . b_j = h_j for j = 2, 3 and |d| = 1: a line meeting the unit sphere.
  Vector3d n = b[0].cross(b[1]);
  double n2 = n.squaredNorm();
  if (!(n2 > 1e-18)) return false;
  // x0 = a b_2 + b b_3 with G [a; b] = h, G the 2x2 Gram matrix of b_2, b_3 (det G = |n|^2 > 0),
  // by Cramer's rule with one reciprocal (issue 13: Eigen's inverse() of a 2x2 went through its
  // generic determinant code).
  const double g00 = b[0].dot(b[0]), g01 = b[0].dot(b[1]), g11 = b[1].dot(b[1]);
  const double inv_det = 1.0 / (g00 * g11 - g01 * g01);
  const double a0 = (g11 * h[0] - g01 * h[1]) * inv_det, a1 = (g00 * h[1] - g01 * h[0]) * inv_det;
  Vector3d x0 = a0 * b[0] + a1 * b[1];
  double rem = 1.0 - x0.squaredNorm();
  if (rem < -1e-12) return false;
  double t = L.fk_assembly_mode_sign * std::sqrt(std::max(rem, 0.0) / n2);
  Vector3d d = x0 + t * n;
  *s = B + L.distal_link_length_m * d;
  return s->allFinite();
}

IkStatus RobotKinematics::InverseKinematics(const Pose& pose, Vector9d* q) const noexcept {
  if (!pose.p_WP_W.allFinite() || !pose.R_WB.allFinite()) return IkStatus::kNotFinite;
  IkStatus worst = IkStatus::kOk;
  for (int i = 0; i < kNumLegs; ++i) {
    Vector3d s = pose.p_WP_W + pose.R_WB * d_.platform.u_B_m[i];
    Vector3d qi;
    IkStatus st = LegInverse(i, s, &qi);
    if (st == IkStatus::kUnreachable || st == IkStatus::kNotFinite) return st;
    if (st != IkStatus::kOk) worst = st;
    q->segment<3>(3 * i) = qi;
  }
  return worst;
}

bool RobotKinematics::ForwardKinematics(const Vector9d& q, Pose* pose,
                                        double* fit_residual_m) const noexcept {
  if (!q.allFinite()) return false;
  // The tips as EvaluateFromJoints takes them (SinCos9), so that the two agree bit for bit.
  std::array<Tips, 3> tips;
  AllCrankTips(q, &tips);
  std::array<Vector3d, 3> s;
  for (int i = 0; i < kNumLegs; ++i)
    if (!LegForwardFromTips(i, tips[i], &s[i])) return false;
  return PoseFromCentres(s, pose, fit_residual_m);
}

bool RobotKinematics::PoseFromCentres(const std::array<Vector3d, 3>& s, Pose* pose,
                                      double* fit_residual_m) const noexcept {
  // Eqs. (2)-(3): the platform frame from the triangle S_1 S_2 S_3: origin at the centroid's image,
  // x towards S_1, z normal to the triangle (S_i counter-clockwise), y = z x x; the same frame
  // built from the u_i (constant, F_u^T kept from the constructor) gives R = F_s F_u^T. Exact when
  // the S_i are consistent (closed form, no SVD).
  const Vector3d s_bar = (s[0] + s[1] + s[2]) * (1.0 / 3);
  pose->R_WB = TriangleFrame(s[0], s[1], s[2], s_bar) * frame_u_T_;
  pose->p_WP_W = s_bar - pose->R_WB * u_bar_B_m_;
  if (fit_residual_m) {
    double sum = 0;
    for (int i = 0; i < 3; ++i)
      sum += (pose->p_WP_W + pose->R_WB * d_.platform.u_B_m[i] - s[i]).squaredNorm();
    *fit_residual_m = std::sqrt(sum / 3.0);
  }
  return pose->p_WP_W.allFinite() && pose->R_WB.allFinite();
}

void RobotKinematics::EvaluateLeg(int i, const Vector3d& s, const Tips& tips,
                                  LegState* ls) const noexcept {
  const LegDescription& L = d_.legs[i];
  ls->s_W_m = s;
  for (int k = 0; k < 3; ++k) {
    ls->tip_W_m[k] = tips[k];
    ls->tip_rate_W_m[k] = L.joints[k].axis_W.cross(ls->tip_W_m[k] - L.joints[k].pivot_W_m);
  }
  const Vector3d& B = ls->tip_W_m[0];
  ls->d_W = (s - B).normalized();
  ls->Jl.row(0) = ls->d_W.transpose();
  ls->Kl.setZero();
  ls->Kl(0, 0) = ls->d_W.dot(ls->tip_rate_W_m[0]);
  for (int j = 0; j < 2; ++j) {
    const double lambda = lambda_[i][j];
    ls->e_W_m[j] = B + L.rod_attachment_m[j] * ls->d_W;
    ls->rod_dir_W[j] = (ls->e_W_m[j] - ls->tip_W_m[j + 1]).normalized();
    const Vector3d& u = ls->rod_dir_W[j];
    ls->Jl.row(j + 1) = lambda * u.transpose();
    ls->Kl(j + 1, 0) = -(1 - lambda) * u.dot(ls->tip_rate_W_m[0]);
    ls->Kl(j + 1, j + 1) = u.dot(ls->tip_rate_W_m[j + 1]);
  }
}

void RobotKinematics::Evaluate(const Pose& pose, const Vector9d& q,
                               KinematicState* st) const noexcept {
  std::array<Tips, 3> tips;
  AllCrankTips(q, &tips);
  EvaluateWithTips(pose, q, tips, st);
}

bool RobotKinematics::EvaluateFromJoints(const Vector9d& q, KinematicState* st,
                                         double* fit_residual_m) const noexcept {
  if (!q.allFinite()) return false;
  std::array<Tips, 3> tips;
  AllCrankTips(q, &tips);
  std::array<Vector3d, 3> s;
  for (int i = 0; i < kNumLegs; ++i)
    if (!LegForwardFromTips(i, tips[i], &s[i])) return false;
  Pose pose;
  if (!PoseFromCentres(s, &pose, fit_residual_m)) return false;
  EvaluateWithTips(pose, q, tips, st);
  return true;
}

void RobotKinematics::EvaluateWithTips(const Pose& pose, const Vector9d& q,
                                       const std::array<Tips, 3>& tips,
                                       KinematicState* st) const noexcept {
  st->pose = pose;
  st->q_rad = q;
  st->valid = true;
  for (int i = 0; i < kNumLegs; ++i) {
    const Vector3d r = pose.R_WB * d_.platform.u_B_m[i];
    LegState& ls = st->legs[i];
    EvaluateLeg(i, pose.p_WP_W + r, tips[i], &ls);
    // J_p block i = [I3, -[r]x] (eq. 5), so J_l J_p = [J_l, -J_l [r]x].
    const Matrix3d Sr = Skew(r);
    st->Jp.block<3, 3>(3 * i, 0).setIdentity();
    st->Jp.block<3, 3>(3 * i, 3) = -Sr;
    Matrix36d JlJp;
    JlJp.leftCols<3>() = ls.Jl;
    JlJp.rightCols<3>().noalias() = -ls.Jl.lazyProduct(Sr);
    const Matrix3d& K = ls.Kl;
    double scale = K.cwiseAbs().maxCoeff();
    double det = K(0, 0) * K(1, 1) * K(2, 2);  // lower triangular
    if (!(std::abs(det) > 1e-12 * scale * scale * scale)) {
      st->valid = false;
      st->J.middleRows<3>(3 * i).setZero();
      continue;
    }
    // K is lower triangular: forward substitution, leg by leg (J is block-row structured).
    SolveLower3(K, JlJp, st->J.middleRows<3>(3 * i));
  }
  st->JtJ = Gram(st->J);
  // J finite <=> the trace of J^T J (the sum of J's squared entries) finite: one check instead of
  // 54 (a NaN or Inf entry makes the sum NaN or Inf; entries above ~1e154 would overflow it,
  // which no assembled leg's J reaches).
  st->valid = st->valid && std::isfinite(st->JtJ.trace());
}

void RobotKinematics::JacobianDerivative(const KinematicState& st, const Vector6d& twist,
                                         Matrix96d* Jdot) const noexcept {
  const Vector3d w = twist.tail<3>();
  for (int i = 0; i < kNumLegs; ++i) {
    const LegDescription& L = d_.legs[i];
    const LegState& ls = st.legs[i];
    const Vector3d r = ls.s_W_m - st.pose.p_WP_W;  // R u_i
    const Eigen::Matrix<double, 3, 6> Ji = st.J.middleRows<3>(3 * i);
    const Vector3d sdot = twist.head<3>() + w.cross(r);  // J_p t = v - [r]x w = v + w x r
    const Vector3d qdot = Ji * twist;
    Vector3d tipdot[3], ratedot[3];
    for (int k = 0; k < 3; ++k) {
      tipdot[k] = ls.tip_rate_W_m[k] * qdot[k];
      ratedot[k] = L.joints[k].axis_W.cross(tipdot[k]);
    }
    const Vector3d ddot = (sdot - tipdot[0]) * inv_distal_length_[i];
    Matrix3d Jl_dot, Kl_dot = Matrix3d::Zero();
    Jl_dot.row(0) = ddot.transpose();
    Kl_dot(0, 0) = ddot.dot(ls.tip_rate_W_m[0]) + ls.d_W.dot(ratedot[0]);
    for (int j = 0; j < 2; ++j) {
      const double lambda = lambda_[i][j];
      Vector3d edot = tipdot[0] + L.rod_attachment_m[j] * ddot;
      Vector3d udot = (edot - tipdot[j + 1]) * inv_rod_length_[i][j];
      const Vector3d& u = ls.rod_dir_W[j];
      Jl_dot.row(j + 1) = lambda * udot.transpose();
      Kl_dot(j + 1, 0) = -(1 - lambda) * (udot.dot(ls.tip_rate_W_m[0]) + u.dot(ratedot[0]));
      Kl_dot(j + 1, j + 1) = udot.dot(ls.tip_rate_W_m[j + 1]) + u.dot(ratedot[j + 1]);
    }
    const Matrix3d Jp_dot_w = -Skew(w.cross(r));  // right half of J_p_dot; the left half is 0
    // J_l_dot J_p + J_l J_p_dot - K_dot J_i with J_p = [I, -[r]x], J_p_dot = [0, -[w x r]x].
    Eigen::Matrix<double, 3, 6> rhs;
    rhs.leftCols<3>() = Jl_dot;
    rhs.rightCols<3>().noalias() = -Jl_dot.lazyProduct(Skew(r));
    rhs.rightCols<3>().noalias() += ls.Jl.lazyProduct(Jp_dot_w);
    rhs.noalias() -= Kl_dot.lazyProduct(Ji);
    SolveLower3(ls.Kl, rhs, Jdot->middleRows<3>(3 * i));
  }
}

void RobotKinematics::JacobianDerivativeTimes(const KinematicState& st, const Vector6d& twist,
                                              const Vector6d& v,
                                              Vector9d* Jdot_v) const noexcept {
  // JacobianDerivative's J_l_dot and K_l_dot (same expressions), then, instead of the 3x6 rhs,
  // its product with v: J_l_dot (J_p v) + J_l (J_p_dot v) - K_dot (J_i v), with
  // J_p v = v_lin + v_ang x r and J_p_dot v = [0, -[w x r]x] v = v_ang x (w x r).
  const Vector3d w = twist.tail<3>();
  const Vector3d v_lin = v.head<3>(), v_ang = v.tail<3>();
  // J t and J v for the three legs at once (9x6 times 6, contiguous columns).
  Vector9d qdot_all, J_v_all;
  qdot_all.noalias() = st.J * twist;
  J_v_all.noalias() = st.J * v;
  for (int i = 0; i < kNumLegs; ++i) {
    const LegDescription& L = d_.legs[i];
    const LegState& ls = st.legs[i];
    const Vector3d r = ls.s_W_m - st.pose.p_WP_W;  // R u_i
    const Vector3d w_x_r = w.cross(r);
    const Vector3d sdot = twist.head<3>() + w_x_r;
    const Vector3d qdot = qdot_all.segment<3>(3 * i);
    const Vector3d Jp_v = v_lin + v_ang.cross(r);
    const Vector3d Jpdot_v = v_ang.cross(w_x_r);
    const Vector3d J_v = J_v_all.segment<3>(3 * i);
    Vector3d tipdot[3], ratedot[3];
    for (int k = 0; k < 3; ++k) {
      tipdot[k] = ls.tip_rate_W_m[k] * qdot[k];
      ratedot[k] = L.joints[k].axis_W.cross(tipdot[k]);
    }
    const Vector3d ddot = (sdot - tipdot[0]) * inv_distal_length_[i];
    const double Kd00 = ddot.dot(ls.tip_rate_W_m[0]) + ls.d_W.dot(ratedot[0]);
    Vector3d rhs;
    rhs[0] = ddot.dot(Jp_v) + ls.d_W.dot(Jpdot_v) - Kd00 * J_v[0];
    for (int j = 0; j < 2; ++j) {
      const double lambda = lambda_[i][j];
      Vector3d edot = tipdot[0] + L.rod_attachment_m[j] * ddot;
      Vector3d udot = (edot - tipdot[j + 1]) * inv_rod_length_[i][j];
      const Vector3d& u = ls.rod_dir_W[j];
      const double Kd_j0 = -(1 - lambda) * (udot.dot(ls.tip_rate_W_m[0]) + u.dot(ratedot[0]));
      const double Kd_jj = udot.dot(ls.tip_rate_W_m[j + 1]) + u.dot(ratedot[j + 1]);
      // Row j + 1 of J_l is lambda u^T, of J_l_dot lambda udot^T.
      rhs[j + 1] = lambda * (udot.dot(Jp_v) + u.dot(Jpdot_v)) - Kd_j0 * J_v[0] -
                   Kd_jj * J_v[j + 1];
    }
    SolveLower3(ls.Kl, rhs, Jdot_v->segment<3>(3 * i));
  }
}

Vector6d RobotKinematics::TwistFromJointVelocity(const KinematicState& st,
                                                 const Vector9d& qdot) const noexcept {
  const Vector6d rhs = st.J.transpose() * qdot;
  Eigen::LLT<Matrix6d> llt(st.JtJ);
  if (llt.info() == Eigen::Success) return llt.solve(rhs);
  return st.JtJ.ldlt().solve(rhs);
}

Matrix9d RobotKinematics::BlockJl(const KinematicState& st) noexcept {
  Matrix9d M = Matrix9d::Zero();
  for (int i = 0; i < 3; ++i) M.block<3, 3>(3 * i, 3 * i) = st.legs[i].Jl;
  return M;
}
Matrix9d RobotKinematics::BlockKl(const KinematicState& st) noexcept {
  Matrix9d M = Matrix9d::Zero();
  for (int i = 0; i < 3; ++i) M.block<3, 3>(3 * i, 3 * i) = st.legs[i].Kl;
  return M;
}

}  // namespace rapr::robot
