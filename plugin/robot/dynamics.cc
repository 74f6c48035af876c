#include "plugin/robot/dynamics.h"

namespace rapr::robot {

RobotDynamics::RobotDynamics(const RobotDescription& description) : d_(description) {
  // The links' potential V = -sum m gravity . COM with the COMs of LinkPotentialGradient; the
  // mass share that moves with each crank tip P_k and with S, per leg.
  const LinksDescription& Lk = d_.links;
  const Vector3d& grav = d_.gravity_W_mps2;
  for (int i = 0; i < kNumLegs; ++i) {
    const LegDescription& L = d_.legs[i];
    double share_q[3], share_s;
    // Cranks: COM = A + f (P - A).
    for (int k = 0; k < 3; ++k) share_q[k] = Lk.crank_mass_kg[k] * Lk.crank_com_fraction[k];
    // Distal link: COM = (1 - f) B + f S (B = P_0).
    const double md = Lk.distal_link_mass_kg, fd = Lk.distal_link_com_fraction_from_u_joint;
    share_q[0] += md * (1 - fd);
    share_s = md * fd;
    // Rods: COM = (1 - f) C_j + f E_j with C_j = P_{j+1} and E_j = (1 - lambda) B + lambda S.
    for (int j = 0; j < 2; ++j) {
      const double m = Lk.rod_mass_kg[j], f = Lk.rod_com_fraction_from_crank[j];
      const double lambda = L.rod_attachment_m[j] / L.distal_link_length_m;
      share_q[j + 1] += m * (1 - f);
      share_q[0] += m * f * (1 - lambda);
      share_s += m * f * lambda;
    }
    for (int k = 0; k < 3; ++k) link_weight_q_W_N_[i][k] = -share_q[k] * grav;
    link_weight_s_W_N_[i] = -share_s * grav;
  }
}

void RobotDynamics::LinkPotentialGradient(const KinematicState& st, Vector9d* dV_dq,
                                          Vector9d* dV_ds) const noexcept {
  // dV/dq_k = -share_k gravity . dP_k/dq_k with dP_k/dq_k = a_k x (P_k - A_k) (tip_rate), and
  // dV/ds = -share_s gravity: the constructor's weights (PotentialEnergy is the reference form;
  // tests/robot/test_dynamics.cc checks g against its gradient).
  for (int i = 0; i < kNumLegs; ++i) {
    const LegState& ls = st.legs[i];
    for (int k = 0; k < 3; ++k)
      (*dV_dq)[3 * i + k] = link_weight_q_W_N_[i][k].dot(ls.tip_rate_W_m[k]);
    dV_ds->segment<3>(3 * i) = link_weight_s_W_N_[i];
  }
}

void RobotDynamics::Compute(const KinematicState& st, const Vector6d& t, const Matrix96d& Jdot,
                            const DynamicsOptions& options, DynamicsTerms* out) const noexcept {
  const double Im = d_.actuation.joint_side_inertia_kgm2;
  const Matrix3d& R = st.pose.R_WB;
  const Matrix3d I_W = R * d_.platform.inertia_about_com_B_kgm2 * R.transpose();
  const Vector3d w = t.tail<3>();
  InertiaGravity(st, I_W, options, out);
  out->C = Im * TransposeTimes(st.J, Jdot);
  out->C.bottomRightCorner<3, 3>().noalias() += Skew(w) * I_W;
  if (d_.payload.present) AddPayloadCoriolis(st, t, out);  // the paper's form extended (header)
}

void RobotDynamics::ComputeInertiaGravity(const KinematicState& st, const DynamicsOptions& options,
                                          DynamicsTerms* out) const noexcept {
  const Matrix3d& R = st.pose.R_WB;
  const Matrix3d I_W = R * d_.platform.inertia_about_com_B_kgm2 * R.transpose();
  InertiaGravity(st, I_W, options, out);
}

void RobotDynamics::InertiaGravity(const KinematicState& st, const Matrix3d& I_W,
                                   const DynamicsOptions& options,
                                   DynamicsTerms* out) const noexcept {
  const double Im = d_.actuation.joint_side_inertia_kgm2;
  out->M.setZero();
  out->M.topLeftCorner<3, 3>() = d_.platform.mass_kg * Matrix3d::Identity();
  out->M.bottomRightCorner<3, 3>() = I_W;
  out->M += Im * st.JtJ;  // J^T J is the kinematic state's (formed once per tick)
  if (options.include_link_inertia) out->M += LinkInertia(st);
  out->g.setZero();
  out->g.head<3>() = -d_.platform.mass_kg * d_.gravity_W_mps2;
  if (d_.payload.present) AddPayloadInertiaGravity(st, out);  // the paper's form extended
  out->g_links.setZero();
  if (options.include_link_gravity) {
    Vector9d dV_dq, dV_ds;
    LinkPotentialGradient(st, &dV_dq, &dV_ds);
    // J^T dV/dq + J_p^T dV/ds, with J_p^T's block i = [I3; [r_i]x] (eq. 5) applied as
    // [sum dV/ds_i; sum r_i x dV/ds_i] (no 9x6 product with J_p's identity blocks).
    out->g_links.noalias() = st.J.transpose() * dV_dq;
    for (int i = 0; i < kNumLegs; ++i) {
      const Vector3d f = dV_ds.segment<3>(3 * i);
      const Vector3d r = st.legs[i].s_W_m - st.pose.p_WP_W;  // R u_i
      out->g_links.head<3>() += f;
      out->g_links.tail<3>() += r.cross(f);
    }
    out->g += out->g_links;
  }
}

Vector6d RobotDynamics::CoriolisTimes(const KinematicState& st, const Vector6d& t,
                                      const Vector6d& v, const Vector9d& Jdot_v) const noexcept {
  // The paper's C x_dot* evaluated without forming C (Compute forms it): each term of C applied
  // to v from the right, I_W v_w = R (I_p (R^T v_w)) by three 3-vector products.
  const Matrix3d& R = st.pose.R_WB;
  const Vector3d w = t.tail<3>();
  const Vector3d v_w = v.tail<3>();
  Vector6d Cv;
  for (int r = 0; r < 6; ++r) Cv[r] = st.J.col(r).dot(Jdot_v);  // J^T (J_dot v), 9-columns
  Cv *= d_.actuation.joint_side_inertia_kgm2;
  const Vector3d vw_B = R.transpose() * v_w;
  const Vector3d Ip_vw_B = d_.platform.inertia_about_com_B_kgm2 * vw_B;
  const Vector3d I_W_vw = R * Ip_vw_B;
  Cv.tail<3>() += w.cross(I_W_vw);
  if (d_.payload.present) {
    // C_l v = [-m [w x c]x v_w; (-m [c]x [w x c]x + [w]x I_c) v_w] (header comment).
    const PayloadDescription& L = d_.payload;
    const double m = L.mass_kg;
    const Vector3d c = R * L.com_B_m;
    const Vector3d cd_x_vw = w.cross(c).cross(v_w);  // [c_dot]x v_w
    const Vector3d Ic_vw = R * (L.inertia_about_com_B_kgm2 * vw_B);
    Cv.head<3>() -= m * cd_x_vw;
    Cv.tail<3>() += w.cross(Ic_vw) - m * c.cross(cd_x_vw);
  }
  return Cv;
}

void RobotDynamics::AddPayloadInertiaGravity(const KinematicState& st,
                                             DynamicsTerms* out) const noexcept {
  const PayloadDescription& L = d_.payload;
  const Matrix3d& R = st.pose.R_WB;
  const double m = L.mass_kg;
  const Vector3d c = R * L.com_B_m;  // P -> payload COM, base frame
  const Matrix3d Ic = R * L.inertia_about_com_B_kgm2 * R.transpose();
  const Matrix3d Sc = Skew(c);
  out->M.topLeftCorner<3, 3>().diagonal().array() += m;
  out->M.topRightCorner<3, 3>() -= m * Sc;
  out->M.bottomLeftCorner<3, 3>() += m * Sc;
  out->M.bottomRightCorner<3, 3>() += Ic - m * Sc * Sc;
  const Vector3d f = -m * d_.gravity_W_mps2;
  out->g.head<3>() += f;
  out->g.tail<3>() += c.cross(f);
}

void RobotDynamics::AddPayloadCoriolis(const KinematicState& st, const Vector6d& t,
                                       DynamicsTerms* out) const noexcept {
  const PayloadDescription& L = d_.payload;
  const Matrix3d& R = st.pose.R_WB;
  const double m = L.mass_kg;
  const Vector3d c = R * L.com_B_m;
  const Matrix3d Ic = R * L.inertia_about_com_B_kgm2 * R.transpose();
  const Vector3d w = t.tail<3>();
  const Matrix3d Sc = Skew(c);
  const Matrix3d Scd = Skew(w.cross(c));  // [c_dot]x
  out->C.topRightCorner<3, 3>() -= m * Scd;
  out->C.bottomRightCorner<3, 3>() += Skew(w) * Ic - m * Sc * Scd;
}

Matrix6d RobotDynamics::LinkInertia(const KinematicState& st) const noexcept {
  using Mat36 = Eigen::Matrix<double, 3, 6>;
  const LinksDescription& Lk = d_.links;
  Matrix6d M = Matrix6d::Zero();
  for (int i = 0; i < kNumLegs; ++i) {
    const LegDescription& L = d_.legs[i];
    const LegState& ls = st.legs[i];
    const Eigen::Matrix<double, 3, 6> Ji = st.J.middleRows<3>(3 * i);
    const Mat36 Jp = st.Jp.middleRows<3>(3 * i);
    Mat36 tip[3];  // d(tip_k)/dt = t_k q_dot_k
    for (int k = 0; k < 3; ++k) {
      tip[k] = ls.tip_rate_W_m[k] * Ji.row(k);
      // Crank: rotation about its axis (inertia about the axis includes the COM offset).
      M += Lk.crank_inertia_about_axis_kgm2[k] * Ji.row(k).transpose() * Ji.row(k);
    }
    const Mat36 ddot = (Jp - tip[0]) / L.distal_link_length_m;  // perpendicular to d
    {
      double f = Lk.distal_link_com_fraction_from_u_joint;
      Mat36 vc = (1 - f) * tip[0] + f * Jp;
      M += Lk.distal_link_mass_kg * vc.transpose() * vc;
      M += Lk.distal_link_inertia_perp_com_kgm2 * ddot.transpose() * ddot;  // |w_perp| = |d_dot|
    }
    for (int j = 0; j < 2; ++j) {
      Mat36 edot = tip[0] + L.rod_attachment_m[j] * ddot;
      Mat36 udot = (edot - tip[j + 1]) / L.rod_length_m[j];
      double f = Lk.rod_com_fraction_from_crank[j];
      Mat36 vc = (1 - f) * tip[j + 1] + f * edot;
      M += Lk.rod_mass_kg[j] * vc.transpose() * vc;
      M += Lk.rod_inertia_perp_com_kgm2[j] * udot.transpose() * udot;
    }
  }
  return M;
}

double RobotDynamics::PotentialEnergy(const KinematicState& st,
                                      const DynamicsOptions& options) const noexcept {
  const Vector3d& grav = d_.gravity_W_mps2;
  double V = -d_.platform.mass_kg * grav.dot(st.pose.p_WP_W);
  if (d_.payload.present)
    V -= d_.payload.mass_kg * grav.dot(st.pose.p_WP_W + st.pose.R_WB * d_.payload.com_B_m);
  if (!options.include_link_gravity) return V;
  const LinksDescription& Lk = d_.links;
  for (int i = 0; i < kNumLegs; ++i) {
    const LegDescription& L = d_.legs[i];
    const LegState& ls = st.legs[i];
    for (int k = 0; k < 3; ++k) {
      const Vector3d& A = L.joints[k].pivot_W_m;
      Vector3d c = A + Lk.crank_com_fraction[k] * (ls.tip_W_m[k] - A);
      V -= Lk.crank_mass_kg[k] * grav.dot(c);
    }
    double f = Lk.distal_link_com_fraction_from_u_joint;
    V -= Lk.distal_link_mass_kg * grav.dot((1 - f) * ls.tip_W_m[0] + f * ls.s_W_m);
    for (int j = 0; j < 2; ++j) {
      double fr = Lk.rod_com_fraction_from_crank[j];
      V -= Lk.rod_mass_kg[j] * grav.dot((1 - fr) * ls.tip_W_m[j + 1] + fr * ls.e_W_m[j]);
    }
  }
  return V;
}

}  // namespace rapr::robot
