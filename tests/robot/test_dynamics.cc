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
