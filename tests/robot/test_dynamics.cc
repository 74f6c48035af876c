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

TEST_CASE("the links' inertia option: 1/2 t^T M_links t is the links' kinetic energy by finite differences",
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
      Vector3d vc = rate((1 - f) * P.tip_W_m[0] + f * P.s_W_m, (1 - f) * Q.tip_W_m[0] + f * Q.s_W_m);
      ke += 0.5 * Lk.distal_link_mass_kg * vc.squaredNorm();
      ke += 0.5 * Lk.distal_link_inertia_perp_com_kgm2 * rate(P.d_W, Q.d_W).squaredNorm();
      for (int j = 0; j < 2; ++j) {
        double fr = Lk.rod_com_fraction_from_crank[j];
        Vector3d vr = rate((1 - fr) * P.tip_W_m[j + 1] + fr * P.e_W_m[j],
                           (1 - fr) * Q.tip_W_m[j + 1] + fr * Q.e_W_m[j]);
        ke += 0.5 * Lk.rod_mass_kg[j] * vr.squaredNorm();
        ke += 0.5 * Lk.rod_inertia_perp_com_kgm2[j] * rate(P.rod_dir_W[j], Q.rod_dir_W[j]).squaredNorm();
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
