// Kinematics: IK/FK round trips, the Jacobians against central finite differences, the README's
// home-pose check values and the eq. (10) singularity case.
#include <catch2/catch.hpp>

#include <Eigen/SVD>
#include <cmath>
#include <random>

#include "plugin/control/controller.h"
#include "plugin/robot/dynamics.h"
#include "plugin/robot/kinematics.h"
#include "plugin/robot/workspace.h"
#include "tests/common/robot_test_util.h"

using namespace rapr::robot;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;
using rapr::test::Move;
using rapr::test::Rapr9;

namespace {

constexpr int kSamples = 60;

KinematicState Evaluated(const RobotKinematics& kin, const Pose& x) {
  Vector9d q;
  REQUIRE(kin.InverseKinematics(x, &q) == IkStatus::kOk);
  KinematicState st;
  kin.Evaluate(x, q, &st);
  REQUIRE(st.valid);
  return st;
}

// Crank tip from the description, written independently of RobotKinematics::CrankTip.
Vector3d Tip(const CrankJoint& j, double q) {
  return j.pivot_W_m + std::cos(q) * j.crank_at_zero_W_m +
         std::sin(q) * j.axis_W.cross(j.crank_at_zero_W_m);
}

// The leg's three loop-closure constraints f(q, s) = 0 as the README states them:
// f1 = (|S - B|^2 - l_d^2) / 2,  f_j = (|E_j - C_j|^2 - rho_j^2) / 2,  E_j = B + e_j (S - B) / l_d.
// (E_j is written with the distal direction (S - B)/l_d, which is exact when f1 = 0.)
Vector3d Constraints(const LegDescription& L, const Vector3d& q, const Vector3d& s) {
  Vector3d B = Tip(L.joints[0], q[0]);
  Vector3d f;
  f[0] = 0.5 * ((s - B).squaredNorm() - L.distal_link_length_m * L.distal_link_length_m);
  for (int j = 0; j < 2; ++j) {
    Vector3d E = B + L.rod_attachment_m[j] * (s - B) / L.distal_link_length_m;
    Vector3d C = Tip(L.joints[j + 1], q[j + 1]);
    f[j + 1] = 0.5 * ((E - C).squaredNorm() - L.rod_length_m[j] * L.rod_length_m[j]);
  }
  return f;
}

}  // namespace

TEST_CASE("README home-pose check values", "[kinematics][check_values]") {
  const RobotDescription& d = Rapr9();
  RobotKinematics kin(d);
  const Pose& home = d.home;
  REQUIRE(home.p_WP_W.isApprox(Vector3d(0, 0, 0.52)));
  REQUIRE(home.R_WB.isApprox(Matrix3d::Identity()));
  Vector9d q;
  REQUIRE(kin.InverseKinematics(home, &q) == IkStatus::kOk);
  const double q_ref[3] = {0.712692956, 0.305255738, 0.374129915};
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) {
      INFO("leg " << i << " joint " << k);
      CHECK_THAT(q[3 * i + k], WithinAbs(q_ref[k], 5.01e-10));
    }

  // g with the links' masses, and tau holding the pose (at rest, W = I, tau0 = 0): the controller
  // in task mode with the target at the pose outputs u = g.
  auto cfg = rapr::control::ControllerConfig::FromDescription(d);
  REQUIRE(cfg.dynamics.include_link_gravity);
  rapr::control::Controller ctl(d, cfg);
  rapr::control::Target target;
  target.pose = home;
  rapr::control::ControllerOutput out;
  ctl.StepFromPose(home, Vector6d::Zero(), q, target, &out);
  REQUIRE((out.flags & rapr::control::kFlagFault) == 0);
  const double g_ref[6] = {0, 0, 19.061224808, 0, 0, 0.000589434};
  for (int k = 0; k < 6; ++k) {
    INFO("g[" << k << "]");
    CHECK_THAT(ctl.dynamics_terms().g[k], WithinAbs(g_ref[k], 5.01e-10));
    CHECK_THAT(out.u[k], WithinAbs(g_ref[k], 5.01e-10));
  }
  const double tau_ref[3] = {0.561418816, 0.667311237, 0.649061171};
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) {
      INFO("tau leg " << i << " joint " << k);
      CHECK_THAT(out.tau_Nm[3 * i + k], WithinAbs(tau_ref[k], 5.01e-10));
    }
  CHECK((out.flags & rapr::control::kFlagSaturated) == 0);

  // cond(J) = 23.05, from the analyzer and from an SVD here.
  WorkspaceAnalyzer wa(kin);
  WorkspaceReport wr = wa.Check(home);
  CHECK_THAT(wr.singularity.cond_J, WithinAbs(23.05, 0.005));
  Eigen::JacobiSVD<Matrix96d> svd(ctl.kinematic_state().J);
  CHECK_THAT(svd.singularValues()[0] / svd.singularValues()[5], WithinAbs(23.05, 0.005));
  CHECK_THAT(wr.singularity.cond_J,
             WithinRel(svd.singularValues()[0] / svd.singularValues()[5], 1e-9));
  // README prints 0 deg; the analyzer's acos-based angle carries ~1e-6 deg of round-off at 0.
  for (int i = 0; i < 3; ++i) CHECK_THAT(wr.spherical_joint_angle_deg[i], WithinAbs(0.0, 1e-4));
  CHECK(wr.in_workspace);
}

TEST_CASE("IK and FK are inverse to each other at random reachable poses", "[kinematics]") {
  RobotKinematics kin(Rapr9());
  std::mt19937 rng(20240611);
  for (int n = 0; n < 200; ++n) {
    Pose x;
    Vector9d q;
    REQUIRE(rapr::test::RandomReachablePose(kin, rng, &x, &q));
    INFO("sample " << n << " p = " << x.p_WP_W.transpose());
    // pose -> q -> pose
    Pose y;
    double residual = -1;
    REQUIRE(kin.ForwardKinematics(q, &y, &residual));
    CHECK((y.p_WP_W - x.p_WP_W).norm() <= 1e-9);
    CHECK(rapr::test::RotationDistance(x.R_WB, y.R_WB) <= 1e-9);
    CHECK(residual <= 1e-9);
    // q -> pose -> q
    Vector9d q2;
    REQUIRE(kin.InverseKinematics(y, &q2) == IkStatus::kOk);
    CHECK((q2 - q).cwiseAbs().maxCoeff() <= 1e-9);
    // each leg: S -> q -> S
    for (int i = 0; i < 3; ++i) {
      Vector3d s = x.p_WP_W + x.R_WB * kin.description().platform.u_B_m[i], s2;
      REQUIRE(kin.LegForward(i, q.segment<3>(3 * i), &s2));
      CHECK((s2 - s).norm() <= 1e-9);
    }
  }
}

TEST_CASE("J_p of eq. (5) against central differences along a twist", "[kinematics][jacobian]") {
  RobotKinematics kin(Rapr9());
  std::mt19937 rng(7);
  const double h = 1e-6;
  for (int n = 0; n < kSamples; ++n) {
    Pose x;
    Vector9d q;
    REQUIRE(rapr::test::RandomReachablePose(kin, rng, &x, &q));
    KinematicState st = Evaluated(kin, x);
    Vector6d t = rapr::test::RandomTwist(rng);
    Pose xp = Move(x, t, h), xm = Move(x, t, -h);
    Vector9d sdot_fd;
    for (int i = 0; i < 3; ++i) {
      const Vector3d& u = kin.description().platform.u_B_m[i];
      sdot_fd.segment<3>(3 * i) = ((xp.p_WP_W + xp.R_WB * u) - (xm.p_WP_W + xm.R_WB * u)) / (2 * h);
    }
    Vector9d sdot = st.Jp * t;
    CHECK((sdot - sdot_fd).norm() <= 1e-8 * (1 + sdot.norm()));
  }
}

TEST_CASE("J_li and K_li of eq. (6) are the README's rows of the constraint gradients",
          "[kinematics][jacobian]") {
  // J_li s_dot = K_li q_dot comes from differentiating f(q, s) = 0: with the README's row scaling
  // D = diag(1/l_d, 1/rho_2, 1/rho_3): J_li = D df/ds, K_li = -D df/dq.
  const RobotDescription& d = Rapr9();
  RobotKinematics kin(d);
  std::mt19937 rng(11);
  const double h = 1e-6;
  for (int n = 0; n < kSamples; ++n) {
    Pose x;
    Vector9d q;
    REQUIRE(rapr::test::RandomReachablePose(kin, rng, &x, &q));
    KinematicState st = Evaluated(kin, x);
    for (int i = 0; i < 3; ++i) {
      const LegDescription& L = d.legs[i];
      const Vector3d qi = q.segment<3>(3 * i);
      const Vector3d s = st.legs[i].s_W_m;
      REQUIRE(Constraints(L, qi, s).norm() <= 1e-12);
      Matrix3d dfds, dfdq;
      for (int c = 0; c < 3; ++c) {
        Vector3d e = Vector3d::Unit(c);
        dfds.col(c) = (Constraints(L, qi, s + h * e) - Constraints(L, qi, s - h * e)) / (2 * h);
        dfdq.col(c) = (Constraints(L, qi + h * e, s) - Constraints(L, qi - h * e, s)) / (2 * h);
      }
      Vector3d D(1 / L.distal_link_length_m, 1 / L.rod_length_m[0], 1 / L.rod_length_m[1]);
      Matrix3d Jl_fd = D.asDiagonal() * dfds, Kl_fd = -(D.asDiagonal() * dfdq);
      INFO("sample " << n << " leg " << i << "\nJl =\n"
                     << st.legs[i].Jl << "\nfd =\n"
                     << Jl_fd << "\nKl =\n"
                     << st.legs[i].Kl << "\nfd =\n"
                     << Kl_fd);
      CHECK((st.legs[i].Jl - Jl_fd).norm() <= 1e-8);
      CHECK((st.legs[i].Kl - Kl_fd).norm() <= 1e-8);
      // And the velocity relation itself, with q_dot from the leg IK along a random s_dot.
      Vector3d sdot = rapr::test::RandomUnit(rng), qp, qm;
      REQUIRE(kin.LegInverse(i, s + h * sdot, &qp) == IkStatus::kOk);
      REQUIRE(kin.LegInverse(i, s - h * sdot, &qm) == IkStatus::kOk);
      Vector3d qdot_fd = (qp - qm) / (2 * h);
      CHECK((st.legs[i].Jl * sdot - st.legs[i].Kl * qdot_fd).norm() <= 1e-7 * (1 + qdot_fd.norm()));
    }
  }
}

TEST_CASE("J = K_l^-1 J_l J_p against central differences of the IK", "[kinematics][jacobian]") {
  RobotKinematics kin(Rapr9());
  std::mt19937 rng(13);
  const double h = 1e-6;
  for (int n = 0; n < kSamples; ++n) {
    Pose x;
    Vector9d q;
    REQUIRE(rapr::test::RandomReachablePose(kin, rng, &x, &q));
    KinematicState st = Evaluated(kin, x);
    Vector6d t = rapr::test::RandomTwist(rng);
    Vector9d qp, qm;
    REQUIRE(kin.InverseKinematics(Move(x, t, h), &qp) == IkStatus::kOk);
    REQUIRE(kin.InverseKinematics(Move(x, t, -h), &qm) == IkStatus::kOk);
    Vector9d qdot_fd = (qp - qm) / (2 * h), qdot = st.J * t;
    INFO("sample " << n << "\nJ t  = " << qdot.transpose() << "\nfd   = " << qdot_fd.transpose());
    CHECK((qdot - qdot_fd).norm() <= 1e-7 * (1 + qdot.norm()));
  }
}

TEST_CASE("J_dot against central differences of J along a constant twist",
          "[kinematics][jacobian]") {
  RobotKinematics kin(Rapr9());
  std::mt19937 rng(17);
  const double h = 1e-5;
  for (int n = 0; n < kSamples; ++n) {
    Pose x;
    Vector9d q;
    REQUIRE(rapr::test::RandomReachablePose(kin, rng, &x, &q));
    KinematicState st = Evaluated(kin, x);
    Vector6d t = rapr::test::RandomTwist(rng);
    Matrix96d Jdot;
    kin.JacobianDerivative(st, t, &Jdot);
    Matrix96d Jdot_fd =
        (Evaluated(kin, Move(x, t, h)).J - Evaluated(kin, Move(x, t, -h)).J) / (2 * h);
    INFO("sample " << n << "\nJdot =\n" << Jdot << "\nfd =\n" << Jdot_fd);
    CHECK((Jdot - Jdot_fd).norm() <= 1e-6 * (1 + Jdot.norm()));
  }
}

TEST_CASE("eq. (10): a singular leg 3 leaves J_l J_p at rank 6 unless z is in ker J_l3",
          "[kinematics][singularity]") {
  RobotKinematics kin(Rapr9());
  WorkspaceAnalyzer wa(kin);
  const Pose home = kin.description().home;
  auto det3 = [&](const Pose& x, bool* ok) {
    Vector9d q;
    *ok = kin.InverseKinematics(x, &q) == IkStatus::kOk;
    if (!*ok) return 0.0;
    KinematicState st;
    kin.Evaluate(x, q, &st);
    return st.legs[2].Jl.determinant();
  };
  REQUIRE(std::abs(Evaluated(kin, home).legs[2].Jl.determinant()) > 1e-3);

  // Search straight paths from home (tilt about horizontal axes, combined with a shift) for the
  // first sign change of det J_l3 with the IK valid all along, then bisect.
  auto path = [&](int dir, double s) {
    double az = dir * (2 * M_PI / 24);
    Vector6d t;
    t << 0.15 * std::cos(az + 1.0), 0.15 * std::sin(az + 1.0), -0.1 * (dir % 3),  // m per unit s
        std::cos(az), std::sin(az), 0.3 * ((dir % 5) - 2);                        // rad per unit s
    return Move(home, t, s);
  };
  bool found = false;
  Pose singular;
  for (int dir = 0; dir < 72 && !found; ++dir) {
    bool ok0;
    double s0 = 0, d0 = det3(path(dir, 0), &ok0);
    for (double s = 0.01; s <= 2.5; s += 0.01) {
      bool ok;
      double d = det3(path(dir, s), &ok);
      if (!ok) break;
      if (std::signbit(d) != std::signbit(d0)) {
        double a = s0, b = s;
        for (int it = 0; it < 200 && b - a > 1e-15; ++it) {
          double m = 0.5 * (a + b);
          bool okm;
          double dm = det3(path(dir, m), &okm);
          REQUIRE(okm);
          (std::signbit(dm) == std::signbit(d0) ? a : b) = m;
        }
        singular = path(dir, 0.5 * (a + b));
        found = true;
        break;
      }
      s0 = s;
      d0 = d;
    }
  }
  REQUIRE(found);
  KinematicState st = Evaluated(kin, singular);
  const Matrix3d& Jl3 = st.legs[2].Jl;
  Eigen::JacobiSVD<Matrix3d> svd3(Jl3, Eigen::ComputeFullV);
  INFO("singular pose p = " << singular.p_WP_W.transpose()
                            << "\nsv(J_l3) = " << svd3.singularValues().transpose());
  REQUIRE(svd3.singularValues()[2] <= 1e-9 * svd3.singularValues()[0]);

  const Vector3d k = svd3.matrixV().col(2);
  const Vector3d z = singular.R_WB.col(2);
  const double alignment = std::abs(k.dot(z));

  SingularityReport sr = wa.Singularity(st);
  CHECK(sr.legs[2].Jl_singular);
  CHECK_FALSE(sr.legs[0].Jl_singular);
  CHECK_FALSE(sr.legs[1].Jl_singular);
  CHECK_THAT(sr.legs[2].kernel_alignment_with_normal, WithinAbs(alignment, 1e-6));

  // Independent rank check of J_l J_p.
  Matrix96d JlJp = RobotKinematics::BlockJl(st) * st.Jp;
  Eigen::JacobiSVD<Matrix96d> svd(JlJp);
  INFO("alignment |k.z| = " << alignment << "  sv(J_l J_p) = " << svd.singularValues().transpose());
  REQUIRE(alignment < 0.99);  // z is not in ker J_l3 at this pose ...
  CHECK(svd.singularValues()[5] > 1e-3 * svd.singularValues()[0]);  // ... so rank 6
  CHECK(sr.rank_JlJp == 6);
  for (int c = 0; c < 6; ++c) CHECK_THAT(sr.sv_JlJp[c], WithinRel(svd.singularValues()[c], 1e-9));

  // Eq. (10) quantitatively: with legs 1 and 2 holding S_1, S_2, the only platform motion left is
  // a rotation about S_1S_2, which moves S_3 along +-z; J_l3 sees it as |J_l3 z|. So the smallest
  // singular value of J_l J_p is bounded by the one of this motion's twist, and vanishes with J_l3
  // z.
  const Vector3d s1 = st.legs[0].s_W_m, s2 = st.legs[1].s_W_m;
  Vector3d axis = (s2 - s1).normalized();
  Vector6d t_hinge;
  t_hinge.tail<3>() = axis;
  t_hinge.head<3>() = axis.cross(singular.p_WP_W - s1);  // v_P = w x (p - s1)
  Vector9d sdot = st.Jp * t_hinge;
  CHECK(sdot.head<6>().norm() <= 1e-12);
  Vector3d s3dot = sdot.tail<3>();
  CHECK_THAT(std::abs(s3dot.normalized().dot(z)), WithinAbs(1.0, 1e-9));
  Vector9d r = JlJp * t_hinge;
  CHECK_THAT(r.norm(), WithinRel((Jl3 * s3dot).norm(), 1e-9));
  CHECK(svd.singularValues()[5] <= r.norm() / t_hinge.norm() + 1e-12);
  // |J_l3 z|^2 = sum_k sigma_k^2 (v_k . z)^2 >= sigma_2^2 (1 - |k . z|^2) since sigma_3 = 0.
  CHECK((Jl3 * z).norm() >=
        (1 - 1e-9) * std::sqrt(1 - alignment * alignment) * svd3.singularValues()[1]);
}

TEST_CASE("eq. (10), converse: with z in ker J_l3, J_l J_p loses rank",
          "[kinematics][singularity]") {
  // Gauss-Newton (minimum-norm steps, finite-difference Jacobian) on the six pose coordinates to
  // reach J_l3 z = 0 (z = R e_z), starting from poses tilted towards leg 3's links.
  RobotKinematics kin(Rapr9());
  WorkspaceAnalyzer wa(kin);
  auto residual = [&](const Pose& x, Vector3d* r) {
    Vector9d q;
    if (kin.InverseKinematics(x, &q) != IkStatus::kOk) return false;
    KinematicState st;
    kin.Evaluate(x, q, &st);
    *r = st.legs[2].Jl * x.R_WB.col(2);
    return true;
  };
  bool found = false;
  Pose x;
  for (int start = 0; start < 48 && !found; ++start) {
    const double az = 2 * M_PI * (start % 12) / 12, tilt = 0.6 + 0.3 * (start / 12);
    x = Move(kin.description().home,
             (Vector6d() << 0, 0, 0, std::cos(az), std::sin(az), 0).finished(), tilt);
    Vector3d r;
    if (!residual(x, &r)) continue;
    for (int it = 0; it < 60; ++it) {
      Eigen::Matrix<double, 3, 6> A;
      bool ok = true;
      for (int c = 0; c < 6 && ok; ++c) {
        Vector3d rp, rm;
        ok = residual(Move(x, Vector6d::Unit(c), 1e-7), &rp) &&
             residual(Move(x, Vector6d::Unit(c), -1e-7), &rm);
        A.col(c) = (rp - rm) / 2e-7;
      }
      if (!ok) break;
      Vector6d step = -A.transpose() * (A * A.transpose()).ldlt().solve(r);
      if (step.norm() > 0.1) step *= 0.1 / step.norm();
      Pose y = Move(x, step, 1.0);
      Vector3d ry;
      if (!residual(y, &ry)) break;
      x = y;
      r = ry;
      if (r.norm() < 1e-13) {
        found = true;
        break;
      }
    }
  }
  REQUIRE(found);
  Vector9d q;
  REQUIRE(kin.InverseKinematics(x, &q) == IkStatus::kOk);
  KinematicState st;
  kin.Evaluate(x, q, &st);
  Eigen::JacobiSVD<Matrix3d> svd3(st.legs[2].Jl);
  Matrix96d JlJp = RobotKinematics::BlockJl(st) * st.Jp;
  Eigen::JacobiSVD<Matrix96d> svd(JlJp);
  INFO("pose p = " << x.p_WP_W.transpose() << " z = " << x.R_WB.col(2).transpose()
                   << "\nsv(J_l3) = " << svd3.singularValues().transpose()
                   << "\nsv(J_l J_p) = " << svd.singularValues().transpose());
  CHECK(svd3.singularValues()[2] <= 1e-10 * svd3.singularValues()[0]);
  CHECK(svd.singularValues()[5] <= 1e-10 * svd.singularValues()[0]);
  SingularityReport sr = wa.Singularity(st);
  CHECK(sr.rank_JlJp == 5);
  CHECK(sr.legs[2].Jl_singular);
  CHECK_THAT(sr.legs[2].kernel_alignment_with_normal, WithinAbs(1.0, 1e-6));
}

TEST_CASE("EvaluateFromJoints is bitwise FK followed by Evaluate, J^T J is J's Gram matrix",
          "[kinematics]") {
  RobotKinematics kin(Rapr9());
  std::mt19937 rng(4711);
  for (int n = 0; n < 100; ++n) {
    Pose x;
    Vector9d q;
    REQUIRE(rapr::test::RandomReachablePose(kin, rng, &x, &q));
    Pose y;
    double res_a = -1, res_b = -2;
    REQUIRE(kin.ForwardKinematics(q, &y, &res_a));
    KinematicState a, b;
    kin.Evaluate(y, q, &a);
    REQUIRE(kin.EvaluateFromJoints(q, &b, &res_b));
    INFO("sample " << n);
    CHECK(res_a == res_b);
    CHECK(a.pose.p_WP_W == b.pose.p_WP_W);
    CHECK(a.pose.R_WB == b.pose.R_WB);
    CHECK(a.J == b.J);
    CHECK(a.Jp == b.Jp);
    CHECK(a.JtJ == b.JtJ);
    CHECK(a.valid == b.valid);
    for (int i = 0; i < 3; ++i) {
      CHECK(a.legs[i].Jl == b.legs[i].Jl);
      CHECK(a.legs[i].Kl == b.legs[i].Kl);
      CHECK(a.legs[i].s_W_m == b.legs[i].s_W_m);
    }
    // J^T J, and J against K_l^-1 J_l J_p assembled from the full block matrices.
    const Matrix6d JtJ = b.J.transpose() * b.J;
    CHECK((b.JtJ - JtJ).norm() <= 1e-13 * JtJ.norm());
    CHECK(b.JtJ == b.JtJ.transpose());
    const Matrix96d J_full =
        RobotKinematics::BlockKl(b).inverse() * RobotKinematics::BlockJl(b) * b.Jp;
    CHECK((b.J - J_full).norm() <= 1e-10 * (1 + J_full.norm()));
    // The twist by least squares through the factorised J^T J.
    const Vector6d t = rapr::test::RandomTwist(rng);
    const Vector9d qdot = b.J * t;
    CHECK((kin.TwistFromJointVelocity(b, qdot) - t).norm() <= 1e-10 * (1 + t.norm()));
  }
  // Non-finite angles: no FK.
  KinematicState st;
  Vector9d q = Vector9d::Zero();
  q[4] = std::nan("");
  CHECK_FALSE(kin.EvaluateFromJoints(q, &st));
}

TEST_CASE("TransposeTimes and Gram are A^T B and A^T A", "[kinematics]") {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-2, 2);
  Matrix96d A, B;
  for (int c = 0; c < 6; ++c)
    for (int r = 0; r < 9; ++r) {
      A(r, c) = u(rng);
      B(r, c) = u(rng);
    }
  const Matrix6d AtB = A.transpose() * B, AtA = A.transpose() * A;
  CHECK((TransposeTimes(A, B) - AtB).norm() <= 1e-13 * AtB.norm());
  CHECK((Gram(A) - AtA).norm() <= 1e-13 * AtA.norm());
  CHECK(Gram(A) == Gram(A).transpose());
}
