#include "hil/fit/dynamics_regressor.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace rapr::fit {

using robot::Matrix36d;
using robot::Matrix3d;
using robot::Matrix96d;
using robot::Skew;
using robot::Vector3d;
using robot::Vector6d;
using robot::Vector9d;

namespace {

// Symmetric basis of the inertia tensor in the order xx yy zz xy xz yz.
Matrix3d InertiaBasis(int c) {
  Matrix3d E = Matrix3d::Zero();
  static const int r[6] = {0, 1, 2, 0, 0, 1}, s[6] = {0, 1, 2, 1, 2, 2};
  E(r[c], s[c]) = 1;
  E(s[c], r[c]) = 1;
  return E;
}

Matrix3d Shift(double m, const Vector3d& c) {
  return m * (c.squaredNorm() * Matrix3d::Identity() - c * c.transpose());
}

void RequireEqualLegs(const robot::RobotDescription& d) {
  for (int i = 1; i < 3; ++i) {
    const auto& a = d.legs[0];
    const auto& b = d.legs[i];
    bool same = std::abs(a.distal_link_length_m - b.distal_link_length_m) < 1e-12;
    for (int j = 0; j < 2; ++j)
      same = same && std::abs(a.rod_length_m[j] - b.rod_length_m[j]) < 1e-12 &&
             std::abs(a.rod_attachment_m[j] - b.rod_attachment_m[j]) < 1e-12;
    for (int k = 0; k < 3; ++k)
      same = same && std::abs(a.joints[k].crank_at_zero_W_m.norm() -
                              b.joints[k].crank_at_zero_W_m.norm()) < 1e-9;
    if (!same)
      throw std::invalid_argument(d.source_file +
                                  ": the fit needs the three legs' link lengths equal (the links' "
                                  "inertial values are shared by the legs)");
  }
}

bool PhysicalInertia(const Matrix3d& I) {
  Eigen::SelfAdjointEigenSolver<Matrix3d> es(I);
  const Vector3d e = es.eigenvalues();
  return e[0] > 0 && e[0] + e[1] >= e[2] * (1 - 1e-12);
}

std::string Fmt(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

}  // namespace

std::vector<std::string> DynamicsParameterNames(const robot::RobotDescription& d) {
  std::vector<std::string> n(kNumDynamicsParameters);
  n[kPlatformMass] = "platform.mass_kg";
  const char* xyz[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a)
    n[kPlatformFirstMoment + a] = std::string("platform.first_moment_") + xyz[a] + "_kgm";
  const char* ij[6] = {"xx", "yy", "zz", "xy", "xz", "yz"};
  for (int c = 0; c < 6; ++c)
    n[kPlatformInertia + c] = std::string("platform.inertia_P_") + ij[c] + "_kgm2";
  n[kJointSideInertia] = "actuation.joint_side_inertia_kgm2";
  for (int k = 0; k < 3; ++k) {
    n[kCrankInertia + k] = "links.crank" + std::to_string(k + 1) + ".inertia_about_axis_kgm2";
    n[kCrankFirstMoment + k] =
        "links.crank" + std::to_string(k + 1) + ".mass_times_com_fraction_kg";
  }
  n[kDistalM0] = "links.distal.m0_kg";
  n[kDistalM0 + 1] = "links.distal.m1_kgm";
  n[kDistalM0 + 2] = "links.distal.m2_kgm2";
  for (int j = 0; j < 2; ++j) {
    const std::string r = "links.rod" + std::to_string(j + 2);
    n[kRodM0 + 3 * j] = r + ".m0_kg";
    n[kRodM0 + 3 * j + 1] = r + ".m1_kgm";
    n[kRodM0 + 3 * j + 2] = r + ".m2_kgm2";
  }
  const auto names = robot::JointNames(d);
  for (int k = 0; k < 9; ++k) {
    n[kCoulomb + k] = "friction." + names[k] + ".coulomb_Nm";
    n[kViscous + k] = "friction." + names[k] + ".viscous_Nms_per_rad";
    n[kTorqueOffset + k] = "torque_offset." + names[k] + "_Nm";
  }
  return n;
}

Eigen::VectorXd DynamicsParametersOf(const robot::RobotDescription& d) {
  RequireEqualLegs(d);
  Eigen::VectorXd th = Eigen::VectorXd::Zero(kNumDynamicsParameters);
  double m = d.platform.mass_kg;
  Vector3d h = Vector3d::Zero();
  Matrix3d I = d.platform.inertia_about_com_B_kgm2;
  if (d.payload.present) {
    m += d.payload.mass_kg;
    h = d.payload.mass_kg * d.payload.com_B_m;
    I += d.payload.inertia_about_com_B_kgm2 + Shift(d.payload.mass_kg, d.payload.com_B_m);
  }
  th[kPlatformMass] = m;
  th.segment<3>(kPlatformFirstMoment) = h;
  th.segment<6>(kPlatformInertia) << I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2);
  th[kJointSideInertia] = d.actuation.joint_side_inertia_kgm2;
  const auto& L = d.links;
  for (int k = 0; k < 3; ++k) {
    th[kCrankInertia + k] = L.crank_inertia_about_axis_kgm2[k];
    th[kCrankFirstMoment + k] = L.crank_mass_kg[k] * L.crank_com_fraction[k];
  }
  {
    const double md = L.distal_link_mass_kg,
                 a = L.distal_link_com_fraction_from_u_joint * d.legs[0].distal_link_length_m;
    th[kDistalM0] = md;
    th[kDistalM0 + 1] = md * a;
    th[kDistalM0 + 2] = L.distal_link_inertia_perp_com_kgm2 + md * a * a;
  }
  for (int j = 0; j < 2; ++j) {
    const double mr = L.rod_mass_kg[j],
                 a = L.rod_com_fraction_from_crank[j] * d.legs[0].rod_length_m[j];
    th[kRodM0 + 3 * j] = mr;
    th[kRodM0 + 3 * j + 1] = mr * a;
    th[kRodM0 + 3 * j + 2] = L.rod_inertia_perp_com_kgm2[j] + mr * a * a;
  }
  for (int k = 0; k < 9; ++k) {
    const auto f = robot::JointFriction(d, k / 3, k % 3);
    th[kCoulomb + k] = f.coulomb_Nm;
    th[kViscous + k] = f.viscous_Nms_per_rad;
  }
  return th;
}

robot::RobotDescription DescriptionFromParameters(const robot::RobotDescription& base,
                                                  const Eigen::VectorXd& th,
                                                  std::vector<std::string>* warnings) {
  RequireEqualLegs(base);
  if (th.size() != kNumDynamicsParameters)
    throw std::invalid_argument("DescriptionFromParameters: theta has the wrong size");
  auto warn = [&](const std::string& w) {
    if (warnings) warnings->push_back(w);
  };
  robot::RobotDescription d = base;
  // Platform + payload: the nominal platform stays; the rest is the payload.
  {
    const double m = th[kPlatformMass];
    const Vector3d h = th.segment<3>(kPlatformFirstMoment);
    const auto& v = th.segment<6>(kPlatformInertia);
    Matrix3d I;
    I << v[0], v[3], v[4], v[3], v[1], v[5], v[4], v[5], v[2];
    const double mp = base.platform.mass_kg;
    const double mpay = m - mp;
    d.payload = robot::PayloadDescription{};
    if (mpay > 1e-3 * mp) {
      const Vector3d c = h / mpay;
      const Matrix3d Ic = I - base.platform.inertia_about_com_B_kgm2 - Shift(mpay, c);
      d.payload.present = true;
      d.payload.mass_kg = mpay;
      d.payload.com_B_m = c;
      const Matrix3d I_small = 1e-6 * mpay / 0.3 * Matrix3d::Identity();
      const Matrix3d Ip =
          I - I_small - Shift(mpay, c);  // the platform's, with a point-like payload
      if (PhysicalInertia(Ic)) {
        d.payload.inertia_about_com_B_kgm2 = Ic;
      } else if (PhysicalInertia(Ip)) {
        // Same rigid body about P (exact): the inertia the payload cannot carry goes to the
        // platform.
        d.payload.inertia_about_com_B_kgm2 = I_small;
        d.platform.inertia_about_com_B_kgm2 = Ip;
      } else {
        d.payload.inertia_about_com_B_kgm2 = I_small;
        warn(
            "the fitted inertia about P is not physical with the fitted mass and COM: the payload "
            "is "
            "written as a small sphere and the platform's nominal inertia kept");
      }
    } else if (m > 0) {
      d.platform.mass_kg = m;
      if (h.norm() > 1e-6 * m)
        warn("the fitted first moment (" + Fmt(h.norm()) +
             " kg m) cannot be written without a payload heavier than the platform: dropped");
      const Matrix3d Ip = I - Shift(m, h / m);
      if (PhysicalInertia(Ip))
        d.platform.inertia_about_com_B_kgm2 = Ip;
      else
        warn("the fitted platform inertia is not physical: the nominal one is kept");
    } else {
      warn("fitted platform mass " + Fmt(m) + " kg is not positive: nominal kept");
    }
  }
  if (th[kJointSideInertia] > 0)
    d.actuation.joint_side_inertia_kgm2 = th[kJointSideInertia];
  else
    warn("fitted joint-side inertia is not positive: nominal kept");
  auto& L = d.links;
  // Cranks: only m f and I_A are identifiable. Keep the nominal COM fraction where the pair is then
  // physical (I_A > m (f l)^2 with m = m f / f), else lower f until it is (the mass follows).
  for (int k = 0; k < 3; ++k) {
    const double len = base.legs[0].joints[k].crank_at_zero_W_m.norm();
    const double mf = th[kCrankFirstMoment + k], Ia = th[kCrankInertia + k];
    if (!(mf > 0) || !(Ia > 0)) {
      warn("crank " + std::to_string(k + 1) + ": fitted m f = " + Fmt(mf) +
           " kg, I_A = " + Fmt(Ia) + " kg m^2 are not both positive: nominal kept");
      continue;
    }
    const double f = std::min({L.crank_com_fraction[k] > 0 ? L.crank_com_fraction[k] : 0.5,
                               0.9 * Ia / (mf * len * len), 1.0});
    L.crank_com_fraction[k] = f;
    L.crank_mass_kg[k] = mf / f;
    L.crank_inertia_about_axis_kgm2[k] = Ia;
  }
  auto bar = [&](const std::string& what, double m0, double m1, double m2, double len, double* mass,
                 double* frac, double* perp) {
    const double f = m0 > 0 ? m1 / (m0 * len) : -1;
    const double ip = m0 > 0 ? m2 - m1 * m1 / m0 : -1;
    if (m0 > 0 && f >= 0 && f <= 1 && ip > 0) {
      *mass = m0;
      *frac = f;
      *perp = ip;
    } else {
      warn(what + ": fitted moments (m0 " + Fmt(m0) + ", m1 " + Fmt(m1) + ", m2 " + Fmt(m2) +
           ") are not a physical bar: nominal kept");
    }
  };
  bar("distal link", th[kDistalM0], th[kDistalM0 + 1], th[kDistalM0 + 2],
      base.legs[0].distal_link_length_m, &L.distal_link_mass_kg,
      &L.distal_link_com_fraction_from_u_joint, &L.distal_link_inertia_perp_com_kgm2);
  for (int j = 0; j < 2; ++j)
    bar("rod " + std::to_string(j + 2), th[kRodM0 + 3 * j], th[kRodM0 + 3 * j + 1],
        th[kRodM0 + 3 * j + 2], base.legs[0].rod_length_m[j], &L.rod_mass_kg[j],
        &L.rod_com_fraction_from_crank[j], &L.rod_inertia_perp_com_kgm2[j]);
  for (int k = 0; k < 9; ++k) {
    auto& J = d.legs[k / 3].joints[k % 3];
    double fc = th[kCoulomb + k], fv = th[kViscous + k];
    if (fc < 0 || fv < 0) warn(J.name + ": negative fitted friction clipped to 0");
    J.coulomb_friction_Nm = std::max(0.0, fc);
    J.viscous_friction_Nms_per_rad = std::max(0.0, fv);
  }
  return d;
}

DynamicsRegressor::DynamicsRegressor(const robot::RobotDescription& geometry, double v_s)
    : kin_(geometry), v_s_(v_s) {
  RequireEqualLegs(geometry);
  if (!(v_s > 0))
    throw std::invalid_argument("DynamicsRegressor: smooth-sign velocity must be > 0");
}

void DynamicsRegressor::Fill(const robot::KinematicState& st, const Vector6d& t,
                             const Vector6d& tdot, const Vector9d& qd, const Vector9d& qdd,
                             RegressorRow* Yp) const noexcept {
  RegressorRow& Y = *Yp;
  Y.setZero();
  const auto& D = kin_.description();
  const Vector3d g = D.gravity_W_mps2;
  const Matrix3d& R = st.pose.R_WB;
  const Vector3d pdd = tdot.head<3>();
  const Vector3d a = pdd - g;
  const Vector3d w = t.tail<3>(), wd = tdot.tail<3>();
  // Platform (+ payload) about P.
  Y.block<3, 1>(0, kPlatformMass) = a;
  Y.block<3, 3>(0, kPlatformFirstMoment) = (Skew(wd) + Skew(w) * Skew(w)) * R;
  Y.block<3, 3>(3, kPlatformFirstMoment) = -Skew(a) * R;
  for (int c = 0; c < 6; ++c) {
    const Matrix3d IW = R * InertiaBasis(c) * R.transpose();
    Y.block<3, 1>(3, kPlatformInertia + c) = IW * wd + w.cross(IW * w);
  }
  // Joint-side terms and cranks.
  for (int k = 0; k < 9; ++k) {
    const Vector6d Jk = st.J.row(k).transpose();
    const int c = k % 3;
    Y.col(kJointSideInertia) += Jk * qdd[k];
    Y.col(kCoulomb + k) = Jk * std::tanh(qd[k] / v_s_);
    Y.col(kViscous + k) = Jk * qd[k];
    Y.col(kTorqueOffset + k) = Jk;
    Y.col(kCrankInertia + c) += Jk * qdd[k];
    Y.col(kCrankFirstMoment + c) += Jk * (-g.dot(st.legs[k / 3].tip_rate_W_m[c]));
  }
  // Bars.
  for (int i = 0; i < 3; ++i) {
    const auto& L = D.legs[i];
    const auto& ls = st.legs[i];
    Matrix36d Jtip[3];
    Vector3d tipdd[3];
    for (int k = 0; k < 3; ++k) {
      const Vector3d& tk = ls.tip_rate_W_m[k];
      Jtip[k] = tk * st.J.row(3 * i + k);
      tipdd[k] =
          tk * qdd[3 * i + k] + L.joints[k].axis_W.cross(tk) * (qd[3 * i + k] * qd[3 * i + k]);
    }
    const Vector3d r = R * D.platform.u_B_m[i];
    const Vector3d Sdd = pdd + wd.cross(r) + w.cross(w.cross(r));
    const Matrix36d JS = st.Jp.middleRows<3>(3 * i);
    const double ld = L.distal_link_length_m;
    const Matrix36d Jd = (JS - Jtip[0]) / ld;
    const Vector3d ddd = (Sdd - tipdd[0]) / ld;
    auto add_bar = [&](int col, const Matrix36d& JX, const Vector3d& Xdd, const Matrix36d& Ju,
                       const Vector3d& udd) {
      const Vector3d Xg = Xdd - g;
      Y.col(col) += JX.transpose() * Xg;
      Y.col(col + 1) += JX.transpose() * udd + Ju.transpose() * Xg;
      Y.col(col + 2) += Ju.transpose() * udd;
    };
    add_bar(kDistalM0, Jtip[0], tipdd[0], Jd, ddd);
    for (int j = 0; j < 2; ++j) {
      const Matrix36d JE = Jtip[0] + L.rod_attachment_m[j] * Jd;
      const Vector3d Edd = tipdd[0] + L.rod_attachment_m[j] * ddd;
      const double rho = L.rod_length_m[j];
      add_bar(kRodM0 + 3 * j, Jtip[j + 1], tipdd[j + 1], (JE - Jtip[j + 1]) / rho,
              (Edd - tipdd[j + 1]) / rho);
    }
  }
}

bool DynamicsRegressor::Evaluate(const Vector9d& q, const Vector9d& qd, const Vector9d& qdd,
                                 RegressorRow* Y, robot::KinematicState* state_out) const noexcept {
  robot::Pose pose;
  if (!q.allFinite() || !qd.allFinite() || !qdd.allFinite()) return false;
  if (!kin_.ForwardKinematics(q, &pose)) return false;
  robot::KinematicState local;
  robot::KinematicState& st = state_out ? *state_out : local;
  kin_.Evaluate(pose, q, &st);
  if (!st.valid) return false;
  const Vector6d t = kin_.TwistFromJointVelocity(st, qd);
  Matrix96d Jdot;
  kin_.JacobianDerivative(st, t, &Jdot);
  const Vector6d tdot = kin_.TwistFromJointVelocity(st, qdd - Jdot * t);
  if (!t.allFinite() || !tdot.allFinite()) return false;
  Fill(st, t, tdot, qd, qdd, Y);
  return true;
}

bool DynamicsRegressor::EvaluateAtPose(const robot::Pose& pose, const Vector6d& t,
                                       const Vector6d& tdot, RegressorRow* Y, Vector9d* q,
                                       Vector9d* qd, Vector9d* qdd,
                                       robot::KinematicState* state_out) const noexcept {
  if (kin_.InverseKinematics(pose, q) != robot::IkStatus::kOk) return false;
  robot::KinematicState local;
  robot::KinematicState& st = state_out ? *state_out : local;
  kin_.Evaluate(pose, *q, &st);
  if (!st.valid) return false;
  Matrix96d Jdot;
  kin_.JacobianDerivative(st, t, &Jdot);
  *qd = st.J * t;
  *qdd = st.J * tdot + Jdot * t;
  Fill(st, t, tdot, *qd, *qdd, Y);
  return true;
}

}  // namespace rapr::fit
