// Dynamics (11)-(16): M symmetric positive definite, M_dot - 2C skew-symmetric, g the gradient of
// the potential energy.
#include <catch2/catch.hpp>

#include <Eigen/Eigenvalues>
#include <random>

#include "plugin/robot/dynamics.h"
#include "tests/common/robot_test_util.h"

using namespace rapr::robot;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;
using rapr::test::Move;
using rapr::test::Rapr9;

namespace {

struct Model {
  RobotKinematics kin{Rapr9()};
  RobotDynamics dyn{Rapr9()};
  KinematicState State(const Pose& x) const {
    Vector9d q;
    REQUIRE(kin.InverseKinematics(x, &q) == IkStatus::kOk);
    KinematicState st;
    kin.Evaluate(x, q, &st);
    REQUIRE(st.valid);
    return st;
  }
  DynamicsTerms Terms(const Pose& x, const Vector6d& t, bool links = true) const {
    KinematicState st = State(x);
    Matrix96d Jdot;
    kin.JacobianDerivative(st, t, &Jdot);
    DynamicsTerms out;
    DynamicsOptions o;
    o.include_link_gravity = links;
    dyn.Compute(st, t, Jdot, o, &out);
    return out;
  }
};

}  // namespace

TEST_CASE("M is symmetric positive definite and holds the platform mass and inertia",
          "[dynamics]") {
  Model m;
  std::mt19937 rng(3);
  for (int n = 0; n < 60; ++n) {
    Pose x;
    Vector9d q;
    REQUIRE(rapr::test::RandomReachablePose(m.kin, rng, &x, &q));
    DynamicsTerms d = m.Terms(x, rapr::test::RandomTwist(rng));
    CHECK((d.M - d.M.transpose()).norm() <= 1e-12 * d.M.norm());
    Eigen::SelfAdjointEigenSolver<Matrix6d> es(d.M);
    CHECK(es.eigenvalues().minCoeff() > 0);
    // M - I_m J^T J is the bare platform: blockdiag(m_p I3, R I_p R^T).
    KinematicState st = m.State(x);
    Matrix6d Mp = d.M - Rapr9().actuation.joint_side_inertia_kgm2 * st.J.transpose() * st.J;
    Matrix6d ref = Matrix6d::Zero();
    ref.topLeftCorner<3, 3>() = Rapr9().platform.mass_kg * Matrix3d::Identity();
    ref.bottomRightCorner<3, 3>() =
        x.R_WB * Rapr9().platform.inertia_about_com_B_kgm2 * x.R_WB.transpose();
    CHECK((Mp - ref).norm() <= 1e-12 * d.M.norm());
  }
}

TEST_CASE("M_dot - 2C is skew-symmetric (M_dot by central differences along the twist)",
          "[dynamics]") {
  Model m;
  std::mt19937 rng(5);
  const double h = 1e-6;
  for (int n = 0; n < 60; ++n) {
    Pose x;
    Vector9d q;
    REQUIRE(rapr::test::RandomReachablePose(m.kin, rng, &x, &q));
    Vector6d t = rapr::test::RandomTwist(rng);
    DynamicsTerms d = m.Terms(x, t);
    Matrix6d Mdot = (m.Terms(Move(x, t, h), t).M - m.Terms(Move(x, t, -h), t).M) / (2 * h);
    Matrix6d S = Mdot - 2 * d.C;
    INFO("sample " << n << "\nM_dot - 2C =\n" << S);
    CHECK((S + S.transpose()).norm() <= 1e-6 * (1 + d.C.norm()));
    // Not trivially so: C is not zero.
    CHECK(d.C.norm() > 1e-3);
  }
}

TEST_CASE("g is the gradient of the potential energy along any twist", "[dynamics]") {
  Model m;
  std::mt19937 rng(9);
  const double h = 1e-6;
  for (bool links : {true, false}) {
    DynamicsOptions o;
    o.include_link_gravity = links;
    for (int n = 0; n < 40; ++n) {
      Pose x;
      Vector9d q;
      REQUIRE(rapr::test::RandomReachablePose(m.kin, rng, &x, &q));
      Vector6d t = rapr::test::RandomTwist(rng);
      DynamicsTerms d = m.Terms(x, t, links);
      double dV = (m.dyn.PotentialEnergy(m.State(Move(x, t, h)), o) -
                   m.dyn.PotentialEnergy(m.State(Move(x, t, -h)), o)) /
                  (2 * h);
      INFO("links " << links << " sample " << n);
      CHECK_THAT(d.g.dot(t), WithinAbs(dV, 1e-7));
      if (!links) {
        CHECK(d.g_links.norm() == 0);
        CHECK_THAT(d.g[2],
                   WithinRel(-Rapr9().platform.mass_kg * Rapr9().gravity_W_mps2.z(), 1e-12));
        CHECK(d.g.tail<3>().norm() == 0);
      } else {
        CHECK(d.g_links.norm() > 0);
      }
    }
  }
}

TEST_CASE(
    "the links' inertia option: 1/2 t^T M_links t is the links' kinetic energy by finite "
    "differences",
    "[dynamics]") {
  Model m;
  const RobotDescription& d = Rapr9();
  const LinksDescription& Lk = d.links;
  std::mt19937 rng(7);
  int checked = 0;
  for (int n = 0; n < 40 && checked < 20; ++n) {
    Pose x;
    Vector9d q;
    if (!rapr::test::RandomReachablePose(m.kin, rng, &x, &q)) continue;
    Vector6d t = rapr::test::RandomTwist(rng);
    const double h = 1e-6;
    KinematicState sp = m.State(Move(x, t, h)), sm = m.State(Move(x, t, -h)), s0 = m.State(x);
    auto rate = [&](const Vector3d& a, const Vector3d& b) { return Vector3d((a - b) / (2 * h)); };
    double ke = 0;
    for (int i = 0; i < 3; ++i) {
      const LegDescription& L = d.legs[i];
      const LegState &P = sp.legs[i], &Q = sm.legs[i];
      for (int k = 0; k < 3; ++k) {
        double qd = (sp.q_rad[3 * i + k] - sm.q_rad[3 * i + k]) / (2 * h);
        ke += 0.5 * Lk.crank_inertia_about_axis_kgm2[k] * qd * qd;
      }
      double f = Lk.distal_link_com_fraction_from_u_joint;
      Vector3d vc =
          rate((1 - f) * P.tip_W_m[0] + f * P.s_W_m, (1 - f) * Q.tip_W_m[0] + f * Q.s_W_m);
      ke += 0.5 * Lk.distal_link_mass_kg * vc.squaredNorm();
      ke += 0.5 * Lk.distal_link_inertia_perp_com_kgm2 * rate(P.d_W, Q.d_W).squaredNorm();
      for (int j = 0; j < 2; ++j) {
        double fr = Lk.rod_com_fraction_from_crank[j];
        Vector3d vr = rate((1 - fr) * P.tip_W_m[j + 1] + fr * P.e_W_m[j],
                           (1 - fr) * Q.tip_W_m[j + 1] + fr * Q.e_W_m[j]);
        ke += 0.5 * Lk.rod_mass_kg[j] * vr.squaredNorm();
        ke += 0.5 * Lk.rod_inertia_perp_com_kgm2[j] *
              rate(P.rod_dir_W[j], Q.rod_dir_W[j]).squaredNorm();
      }
      (void)L;
    }
    Matrix6d Ml = m.dyn.LinkInertia(s0);
    CHECK_THAT(0.5 * t.dot(Ml * t), WithinRel(ke, 1e-5));
    CHECK((Ml - Ml.transpose()).norm() < 1e-12);
    // And Compute adds exactly this to M when asked.
    DynamicsOptions o;
    o.include_link_inertia = true;
    DynamicsTerms with, without;
    Matrix96d Jdot = Matrix96d::Zero();
    m.dyn.Compute(s0, t, Jdot, o, &with);
    o.include_link_inertia = false;
    m.dyn.Compute(s0, t, Jdot, o, &without);
    CHECK((with.M - without.M - Ml).norm() < 1e-12);
    ++checked;
  }
  CHECK(checked >= 10);
}

namespace {

// Rapr9 with the as-built tool: 0.3 kg, COM 25 mm off-axis and 35 mm up, a non-diagonal inertia.
RobotDescription WithPayload() {
  RobotDescription d = Rapr9();
  d.payload.present = true;
  d.payload.mass_kg = 0.3;
  d.payload.com_B_m = Vector3d(0.02, 0.015, 0.035);
  const Matrix3d Rl = rapr::test::ExpSO3(Vector3d(0.3, -0.2, 0.5));
  d.payload.inertia_about_com_B_kgm2 =
      Rl * Vector3d(1.6e-4, 1.2e-4, 0.9e-4).asDiagonal() * Rl.transpose();
  return d;
}

// A rigid body as six point masses (m/6 at COM +- a_k e_k along the principal axes) with the
// body's mass, COM and inertia about the COM.
std::vector<std::pair<double, Vector3d>> PointMasses(double m, const Vector3d& com,
                                                     const Matrix3d& I) {
  Eigen::SelfAdjointEigenSolver<Matrix3d> es(I);
  const Vector3d J = es.eigenvalues();
  std::vector<std::pair<double, Vector3d>> pts;
  for (int k = 0; k < 3; ++k) {
    // sum m_i x_k^2 = (J_j + J_l - J_k) / 2 = 2 (m/6) a_k^2.
    const double a = std::sqrt(3.0 * (J.sum() - 2 * J[k]) / (2.0 * m));
    for (double s : {-1.0, 1.0}) pts.emplace_back(m / 6, com + s * a * es.eigenvectors().col(k));
  }
  return pts;
}

// The reference trajectory: p(t), R(t) smooth (polynomial translation, rotation vector).
Pose TrajectoryAt(const Pose& home, double t) {
  Pose x;
  x.p_WP_W = home.p_WP_W +
             Vector3d(0.03 * t - 0.2 * t * t, -0.05 * t + 0.1 * t * t * t, 0.02 * t + 0.15 * t * t);
  x.R_WB = rapr::test::ExpSO3(
               Vector3d(0.4 * t + 0.9 * t * t, -0.7 * t + 0.3 * t * t, 1.1 * t - 0.5 * t * t * t)) *
           home.R_WB;
  return x;
}

Vector3d Vee(const Matrix3d& S) { return Vector3d(S(2, 1), S(0, 2), S(1, 0)); }

// Twist [p_dot; w] by central differences of the trajectory.
Vector6d TwistAt(const Pose& home, double t, double h) {
  const Pose a = TrajectoryAt(home, t + h), b = TrajectoryAt(home, t - h),
             x = TrajectoryAt(home, t);
  Vector6d tw;
  tw.head<3>() = (a.p_WP_W - b.p_WP_W) / (2 * h);
  const Matrix3d W = (a.R_WB - b.R_WB) / (2 * h) * x.R_WB.transpose();
  tw.tail<3>() = Vee(0.5 * (W - W.transpose()));
  return tw;
}

}  // namespace

TEST_CASE("dynamics without a payload are the paper's M, C, g bit for bit", "[dynamics][payload]") {
  Model m;
  const RobotDescription& d = Rapr9();
  REQUIRE_FALSE(d.payload.present);
  std::mt19937 rng(21);
  for (int n = 0; n < 30; ++n) {
    Pose x;
    Vector9d q;
    REQUIRE(rapr::test::RandomReachablePose(m.kin, rng, &x, &q));
    const Vector6d t = rapr::test::RandomTwist(rng);
    KinematicState st = m.State(x);
    Matrix96d Jdot;
    m.kin.JacobianDerivative(st, t, &Jdot);
    DynamicsOptions o;
    DynamicsTerms out;
    m.dyn.Compute(st, t, Jdot, o, &out);
    // Eq. (16) as written (the same operations as the model's paper path).
    const Matrix3d I_W = x.R_WB * d.platform.inertia_about_com_B_kgm2 * x.R_WB.transpose();
    Matrix6d M = Matrix6d::Zero();
    M.topLeftCorner<3, 3>() = d.platform.mass_kg * Matrix3d::Identity();
    M.bottomRightCorner<3, 3>() = I_W;
    M += d.actuation.joint_side_inertia_kgm2 * st.JtJ;
    Matrix6d C = d.actuation.joint_side_inertia_kgm2 * TransposeTimes(st.J, Jdot);
    C.bottomRightCorner<3, 3>().noalias() += Skew(t.tail<3>()) * I_W;
    Vector6d g = Vector6d::Zero();
    g.head<3>() = -d.platform.mass_kg * d.gravity_W_mps2;
    g += out.g_links;
    CHECK((out.M.array() == M.array()).all());
    CHECK((out.C.array() == C.array()).all());
    CHECK((out.g.array() == g.array()).all());
  }
}

TEST_CASE("payload: M t_dot + C t + g equals the wrench of point masses by finite differences",
          "[dynamics][payload]") {
  // Rigid-body check with nothing but the platform and the payload: no joint-side inertia, no
  // links. Reference: the platform and the payload as six point masses each; their wrench at P is
  // sum m_i (x_i_ddot - gravity) and sum (x_i - p) x m_i (x_i_ddot - gravity), x_i_ddot by second
  // differences of x_i(t) = p(t) + R(t) r_i.
  RobotDescription d = WithPayload();
  d.actuation.joint_side_inertia_kgm2 = 0;
  RobotKinematics kin(d);
  RobotDynamics dyn(d);
  auto pts = PointMasses(d.payload.mass_kg, d.payload.com_B_m, d.payload.inertia_about_com_B_kgm2);
  for (auto& p :
       PointMasses(d.platform.mass_kg, Vector3d::Zero(), d.platform.inertia_about_com_B_kgm2))
    pts.push_back(p);
  const double h = 1e-4;
  int checked = 0;
  for (double t : {0.05, 0.13, 0.21, 0.3, 0.37}) {
    const Pose x = TrajectoryAt(d.home, t);
    Vector9d q;
    if (kin.InverseKinematics(x, &q) != IkStatus::kOk) continue;
    KinematicState st;
    kin.Evaluate(x, q, &st);
    REQUIRE(st.valid);
    const Vector6d tw = TwistAt(d.home, t, h);
    const Vector6d twd = (TwistAt(d.home, t + h, h) - TwistAt(d.home, t - h, h)) / (2 * h);
    Matrix96d Jdot;
    kin.JacobianDerivative(st, tw, &Jdot);
    DynamicsOptions o;
    o.include_link_gravity = false;
    DynamicsTerms out;
    dyn.Compute(st, tw, Jdot, o, &out);
    const Vector6d model = out.M * twd + out.C * tw + out.g;
    Vector6d ref = Vector6d::Zero();
    for (const auto& [mi, r] : pts) {
      auto pos = [&](double s) {
        const Pose y = TrajectoryAt(d.home, s);
        return Vector3d(y.p_WP_W + y.R_WB * r);
      };
      const Vector3d a = (pos(t + h) - 2 * pos(t) + pos(t - h)) / (h * h);
      const Vector3d f = mi * (a - d.gravity_W_mps2);
      ref.head<3>() += f;
      ref.tail<3>() += (pos(t) - x.p_WP_W).cross(f);
    }
    INFO("t " << t << "\nmodel " << model.transpose() << "\nref   " << ref.transpose());
    CHECK((model - ref).norm() <= 1e-5 * ref.norm());
    // The payload matters here: without it the wrench is off by far more than the tolerance.
    RobotDescription bare = d;
    bare.payload.present = false;
    DynamicsTerms out0;
    RobotDynamics(bare).Compute(st, tw, Jdot, o, &out0);
    CHECK((out0.M * twd + out0.C * tw + out0.g - ref).norm() > 0.1 * ref.norm());
    ++checked;
  }
  CHECK(checked >= 4);
}

TEST_CASE("payload: M symmetric positive definite, M_dot - 2C skew, g the gradient of V",
          "[dynamics][payload]") {
  const RobotDescription d = WithPayload();
  RobotKinematics kin(d);
  RobotDynamics dyn(d);
  auto terms = [&](const Pose& x, const Vector6d& t, KinematicState* st_out = nullptr) {
    Vector9d q;
    REQUIRE(kin.InverseKinematics(x, &q) == IkStatus::kOk);
    KinematicState st;
    kin.Evaluate(x, q, &st);
    Matrix96d Jdot;
    kin.JacobianDerivative(st, t, &Jdot);
    DynamicsTerms out;
    dyn.Compute(st, t, Jdot, DynamicsOptions{}, &out);
    if (st_out) *st_out = st;
    return out;
  };
  std::mt19937 rng(23);
  const double h = 1e-6;
  for (int n = 0; n < 30; ++n) {
    Pose x;
    Vector9d q;
    REQUIRE(rapr::test::RandomReachablePose(kin, rng, &x, &q));
    const Vector6d t = rapr::test::RandomTwist(rng);
    KinematicState st;
    DynamicsTerms dd = terms(x, t, &st);
    CHECK((dd.M - dd.M.transpose()).norm() <= 1e-12 * dd.M.norm());
    CHECK(Eigen::SelfAdjointEigenSolver<Matrix6d>(dd.M).eigenvalues().minCoeff() > 0);
    const Matrix6d Mdot = (terms(Move(x, t, h), t).M - terms(Move(x, t, -h), t).M) / (2 * h);
    const Matrix6d S = Mdot - 2 * dd.C;
    CHECK((S + S.transpose()).norm() <= 1e-6 * (1 + dd.C.norm()));
    KinematicState sp, sm;
    terms(Move(x, t, h), t, &sp);
    terms(Move(x, t, -h), t, &sm);
    const double dV =
        (dyn.PotentialEnergy(sp, DynamicsOptions{}) - dyn.PotentialEnergy(sm, DynamicsOptions{})) /
        (2 * h);
    CHECK_THAT(dd.g.dot(t), WithinAbs(dV, 1e-7));
  }
}

TEST_CASE("C t* without forming C (the controller's path) equals the matrix form C * t*",
          "[dynamics][payload]") {
  // The impedance law (17) uses C only as C(x, t) t*: the tick evaluates J_dot(t) t* leg by leg
  // (RobotKinematics::JacobianDerivativeTimes) and C t* from it (RobotDynamics::CoriolisTimes).
  // Both against the matrices JacobianDerivative and Compute form, with and without the payload,
  // the links' inertia and gravity on and off (M, g of ComputeInertiaGravity bitwise Compute's).
  for (bool payload : {false, true}) {
    const RobotDescription d = payload ? WithPayload() : Rapr9();
    REQUIRE(d.payload.present == payload);
    RobotKinematics kin(d);
    RobotDynamics dyn(d);
    std::mt19937 rng(payload ? 41 : 43);
    for (int n = 0; n < 40; ++n) {
      Pose x;
      Vector9d q;
      REQUIRE(rapr::test::RandomReachablePose(kin, rng, &x, &q));
      KinematicState st;
      kin.Evaluate(x, q, &st);
      REQUIRE(st.valid);
      const Vector6d t = rapr::test::RandomTwist(rng);
      const Vector6d ts = rapr::test::RandomTwist(rng, 0.5, 2.0);
      Matrix96d Jdot;
      kin.JacobianDerivative(st, t, &Jdot);
      Vector9d Jdot_ts;
      kin.JacobianDerivativeTimes(st, t, ts, &Jdot_ts);
      const Vector9d Jdot_ts_ref = Jdot * ts;
      INFO("payload " << payload << " sample " << n);
      for (int k = 0; k < 9; ++k)
        CHECK_THAT(Jdot_ts[k], WithinAbs(Jdot_ts_ref[k], 1e-12 * (1 + Jdot_ts_ref.norm())));
      CHECK(Jdot_ts_ref.norm() > 1e-3);  // a non-trivial J_dot t*
      for (bool inertia : {false, true})
        for (bool gravity : {false, true}) {
          DynamicsOptions o;
          o.include_link_inertia = inertia;
          o.include_link_gravity = gravity;
          DynamicsTerms full, part;
          dyn.Compute(st, t, Jdot, o, &full);
          part.C.setConstant(7.0);  // not touched by ComputeInertiaGravity
          dyn.ComputeInertiaGravity(st, o, &part);
          CHECK((part.M.array() == full.M.array()).all());
          CHECK((part.g.array() == full.g.array()).all());
          CHECK((part.g_links.array() == full.g_links.array()).all());
          CHECK((part.C.array() == 7.0).all());
          const Vector6d Cts = dyn.CoriolisTimes(st, t, ts, Jdot_ts);
          const Vector6d Cts_ref = full.C * ts;
          INFO("inertia " << inertia << " gravity " << gravity);
          for (int k = 0; k < 6; ++k)
            CHECK_THAT(Cts[k], WithinAbs(Cts_ref[k], 1e-12 * (1 + Cts_ref.norm())));
        }
      // The payload's part of C t* is there (and checked above): without it, C t* differs.
      if (payload) {
        RobotDescription bare = d;
        bare.payload.present = false;
        const Vector6d Cts = dyn.CoriolisTimes(st, t, ts, Jdot_ts);
        const Vector6d Cts0 = RobotDynamics(bare).CoriolisTimes(st, t, ts, Jdot_ts);
        CHECK((Cts - Cts0).norm() > 1e-6);
      }
    }
  }
}
