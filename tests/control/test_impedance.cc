// The impedance law (17) with K~ of (21), and the torque distribution (18).
#include <catch2/catch.hpp>

#include <algorithm>
#include <limits>
#include <random>

#include "plugin/control/impedance.h"
#include "plugin/control/torque_distribution.h"
#include "tests/common/robot_test_util.h"

using namespace rapr::robot;
using rapr::control::ComputeImpedance;
using rapr::control::ImpedanceGains;
using rapr::control::ImpedanceOutput;
using rapr::control::KTilde;
using rapr::control::OrientationError;
using rapr::control::Target;
using rapr::control::TorqueDistribution;
using rapr::test::Move;
using rapr::test::Rapr9;
using rapr::test::RandomSpd;

namespace {

// zeta = [p* - p; mu] computed here from its definition (quaternion of R^T R*, eta >= 0).
Vector6d Zeta(const Pose& x, const Pose& xs) {
  Eigen::Quaterniond q(Matrix3d(x.R_WB.transpose() * xs.R_WB));
  if (q.w() < 0) q.coeffs() *= -1;
  Vector6d z;
  z.head<3>() = xs.p_WP_W - x.p_WP_W;
  z.tail<3>() = q.vec();
  return z;
}

}  // namespace

TEST_CASE("(t* - t)^T K~ = zeta_dot^T K by central differences", "[impedance]") {
  RobotKinematics kin(Rapr9());
  std::mt19937 rng(23);
  const double h = 1e-6;
  for (int n = 0; n < 100; ++n) {
    Pose x, xs;
    Vector9d q;
    REQUIRE(rapr::test::RandomReachablePose(kin, rng, &x, &q));
    xs = rapr::test::RandomPoseNear(x, rng, 1.2, 1.2, 0.05);  // target up to ~70 deg away
    Vector6d t = rapr::test::RandomTwist(rng), ts = rapr::test::RandomTwist(rng);
    Matrix6d K = RandomSpd<6>(rng);
    double eta;
    Vector3d mu;
    OrientationError(x.R_WB, xs.R_WB, &eta, &mu);
    CHECK(eta >= 0);
    CHECK_THAT(eta * eta + mu.squaredNorm(), Catch::Matchers::WithinAbs(1.0, 1e-12));
    CHECK((mu - Zeta(x, xs).tail<3>()).norm() <= 1e-12);
    Matrix6d Kt = KTilde(x.R_WB, eta, mu, K);
    Vector6d zdot =
        (Zeta(Move(x, t, h), Move(xs, ts, h)) - Zeta(Move(x, t, -h), Move(xs, ts, -h))) / (2 * h);
    Eigen::Matrix<double, 1, 6> lhs = (ts - t).transpose() * Kt, rhs = zdot.transpose() * K;
    INFO("sample " << n << "\nlhs " << lhs << "\nrhs " << rhs);
    CHECK((lhs - rhs).norm() <= 1e-7 * (1 + rhs.norm()));
  }
}

TEST_CASE("the impedance law (17) adds up its terms", "[impedance]") {
  RobotKinematics kin(Rapr9());
  std::mt19937 rng(29);
  for (int n = 0; n < 20; ++n) {
    Pose x;
    Vector9d q;
    REQUIRE(rapr::test::RandomReachablePose(kin, rng, &x, &q));
    Target tg;
    tg.pose = rapr::test::RandomPoseNear(x, rng, 0.5, 0.5, 0.02);
    tg.twist = rapr::test::RandomTwist(rng);
    tg.accel = rapr::test::RandomTwist(rng, 5, 20);
    Vector6d t = rapr::test::RandomTwist(rng);
    DynamicsTerms dyn;
    dyn.M = RandomSpd<6>(rng);
    dyn.C = RandomSpd<6>(rng) - RandomSpd<6>(rng);
    dyn.g = rapr::test::RandomTwist(rng, 10, 1);
    ImpedanceGains gains{RandomSpd<6>(rng), RandomSpd<6>(rng)};
    ImpedanceOutput out;
    ComputeImpedance(x, t, tg, gains, dyn, &out);
    Vector6d zeta = Zeta(x, tg.pose);
    CHECK((out.zeta - zeta).norm() <= 1e-12);
    Matrix6d T = Matrix6d::Zero();
    T.topLeftCorner<3, 3>().setIdentity();
    T.bottomRightCorner<3, 3>() =
        0.5 * x.R_WB * (out.eta * Matrix3d::Identity() + Skew(zeta.tail<3>()));
    Vector6d u =
        dyn.M * tg.accel + dyn.C * tg.twist + dyn.g + gains.D * (tg.twist - t) + T * gains.K * zeta;
    CHECK((out.u - u).norm() <= 1e-10 * (1 + u.norm()));
    CHECK((out.Ktilde - T * gains.K).norm() <= 1e-12 * (1 + gains.K.norm()));
    // The overload given C t* (the controller's, C not formed) does not read dyn.C.
    const Vector6d Ct = dyn.C * tg.twist;
    dyn.C.setConstant(std::numeric_limits<double>::quiet_NaN());
    ImpedanceOutput out_v;
    ComputeImpedance(x, t, tg, gains, dyn, Ct, &out_v);
    CHECK((out_v.u - u).norm() <= 1e-10 * (1 + u.norm()));
  }
}

TEST_CASE("torque distribution: J^T tau = u for random SPD W, J^T N_J tau0 = 0", "[distribution]") {
  RobotKinematics kin(Rapr9());
  std::mt19937 rng(31);
  for (int n = 0; n < 100; ++n) {
    Pose x;
    Vector9d q;
    REQUIRE(rapr::test::RandomReachablePose(kin, rng, &x, &q));
    KinematicState st;
    kin.Evaluate(x, q, &st);
    REQUIRE(st.valid);
    TorqueDistribution dist;
    Matrix9d W = RandomSpd<9>(rng);
    REQUIRE(dist.SetWeight(W));
    Vector6d u = rapr::test::RandomTwist(rng, 20, 2);
    std::uniform_real_distribution<double> ud(-5, 5);
    Vector9d tau0;
    for (int k = 0; k < 9; ++k) tau0[k] = ud(rng);
    Vector9d tau, tau_p;
    Matrix9d N;
    REQUIRE(dist.Distribute(st.J, u, tau0, &tau, &N));
    CHECK((st.J.transpose() * tau - u).norm() <= 1e-10);
    CHECK((st.J.transpose() * N * tau0).norm() <= 1e-10);
    CHECK((st.J.transpose() * N).norm() <= 1e-10);
    // N_J is the W-weighted projector: idempotent, rank 3, W N_J symmetric.
    CHECK((N * N - N).norm() <= 1e-10);
    const Matrix9d WN = W * N;
    CHECK((WN - WN.transpose()).norm() <= 1e-9 * (1 + WN.norm()));
    CHECK_THAT(N.trace(), Catch::Matchers::WithinAbs(3.0, 1e-9));
    // The prestress is the projection: tau - tau(tau0 = 0) = N tau0.
    REQUIRE(dist.Distribute(st.J, u, Vector9d::Zero(), &tau_p));
    CHECK((tau - tau_p - N * tau0).norm() <= 1e-10 * (1 + tau0.norm()));
    // The particular solution is the W-weighted least-norm one: any null-space change costs more.
    for (int k = 0; k < 5; ++k) {
      Vector9d dn;
      for (int c = 0; c < 9; ++c) dn[c] = ud(rng);
      Vector9d other = tau_p + N * dn;
      CHECK(other.dot(W * other) >= tau_p.dot(W * tau_p) - 1e-9);
    }
  }
  // The same with a diagonal W.
  for (int n = 0; n < 20; ++n) {
    Pose x;
    Vector9d q;
    REQUIRE(rapr::test::RandomReachablePose(kin, rng, &x, &q));
    KinematicState st;
    kin.Evaluate(x, q, &st);
    TorqueDistribution dist;
    std::uniform_real_distribution<double> uw(0.1, 10.0);
    Vector9d w;
    for (int k = 0; k < 9; ++k) w[k] = uw(rng);
    REQUIRE(dist.SetWeightDiagonal(w));
    Vector6d u = rapr::test::RandomTwist(rng, 20, 2);
    Vector9d tau0 = Vector9d::LinSpaced(-3, 4), tau, tau_p;
    REQUIRE(dist.Distribute(st.J, u, tau0, &tau));
    REQUIRE(dist.Distribute(st.J, u, Vector9d::Zero(), &tau_p));
    CHECK((st.J.transpose() * tau - u).norm() <= 1e-10);
    CHECK((st.J.transpose() * (tau - tau_p)).norm() <= 1e-10);
    // Weighted least norm: tau_p = W^-1 J lambda for some lambda, i.e. W tau_p in range(J).
    Vector9d Wt = w.asDiagonal() * tau_p;
    Vector6d lambda = (st.J.transpose() * st.J).ldlt().solve(st.J.transpose() * Wt);
    CHECK((st.J * lambda - Wt).norm() <= 1e-9 * (1 + Wt.norm()));
  }
  // A W that is not SPD is refused and the previous one kept.
  TorqueDistribution dist;
  Matrix9d bad = Matrix9d::Identity();
  bad(4, 4) = -1;
  CHECK_FALSE(dist.SetWeight(bad));
  Matrix9d asym = Matrix9d::Identity();
  asym(0, 1) = 0.5;
  CHECK_FALSE(dist.SetWeight(asym));
  CHECK(dist.weight_inverse().isApprox(Matrix9d::Identity()));
  Vector9d w = Vector9d::Ones();
  w[3] = 0;
  CHECK_FALSE(dist.SetWeightDiagonal(w));
}

// (18) written out as the paper writes it, term by term with explicit inverses:
//   (J^T)^+ = W^-1 J (J^T W^-1 J)^-1,  N_J = I9 - (J^T)^+ J^T,  tau = (J^T)^+ u + N_J tau0.
TEST_CASE("torque distribution equals (18) written out, W != I and tau0 != 0", "[distribution]") {
  RobotKinematics kin(Rapr9());
  std::mt19937 rng(37);
  std::uniform_real_distribution<double> ud(-5, 5), uw(0.1, 10.0);
  double max_unweighted_gap = 0;  // how far the unweighted projector I - J (J^T J)^-1 J^T lands
  for (int n = 0; n < 60; ++n) {
    Pose x;
    Vector9d q;
    REQUIRE(rapr::test::RandomReachablePose(kin, rng, &x, &q));
    KinematicState st;
    kin.Evaluate(x, q, &st);
    REQUIRE(st.valid);
    const Matrix96d& J = st.J;
    Vector9d tau0;
    for (int k = 0; k < 9; ++k) tau0[k] = ud(rng);
    const Vector6d u = rapr::test::RandomTwist(rng, 20, 2);
    // Half the samples with a full SPD W, half with a diagonal one.
    TorqueDistribution dist;
    Matrix9d W;
    if (n % 2 == 0) {
      W = RandomSpd<9>(rng);
      REQUIRE(dist.SetWeight(W));
    } else {
      Vector9d w;
      for (int k = 0; k < 9; ++k) w[k] = uw(rng);
      W = w.asDiagonal();
      REQUIRE(dist.SetWeightDiagonal(w));
    }
    const Matrix9d W_inv = W.inverse();
    const Matrix96d JT_pinv = W_inv * J * (J.transpose() * W_inv * J).inverse();
    const Matrix9d N18 = Matrix9d::Identity() - JT_pinv * J.transpose();
    const Vector9d tau18 = JT_pinv * u + N18 * tau0;

    Vector9d tau;
    Matrix9d N;
    REQUIRE(dist.Distribute(J, u, tau0, &tau, &N));
    INFO("sample " << n);
    CHECK((N - N18).norm() <= 1e-9 * (1 + N18.norm()));
    CHECK((tau - tau18).norm() <= 1e-9 * (1 + tau18.norm()));
    // Without N_J requested the same tau.
    Vector9d tau_only;
    REQUIRE(dist.Distribute(J, u, tau0, &tau_only));
    CHECK((tau_only - tau).norm() <= 1e-12 * (1 + tau.norm()));

    const Matrix9d N_unweighted =
        Matrix9d::Identity() - J * (J.transpose() * J).inverse() * J.transpose();
    max_unweighted_gap = std::max(max_unweighted_gap, (N_unweighted * tau0 - N18 * tau0).norm());
  }
  // The test distinguishes the two projectors: with W != I they differ by far more than the
  // tolerance above.
  CHECK(max_unweighted_gap > 1e-3);
}

TEST_CASE("torque distribution reusing the factorised J^T J equals the plain one",
          "[distribution]") {
  RobotKinematics kin(Rapr9());
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> ud(-5, 5), uw(0.1, 10.0);
  for (int n = 0; n < 30; ++n) {
    Pose x;
    Vector9d q;
    REQUIRE(rapr::test::RandomReachablePose(kin, rng, &x, &q));
    KinematicState st;
    kin.Evaluate(x, q, &st);
    REQUIRE(st.valid);
    rapr::robot::Cholesky6 chol;  // as the controller factors J^T J
    REQUIRE(chol.Factor(st.JtJ));
    Vector9d tau0;
    for (int k = 0; k < 9; ++k) tau0[k] = ud(rng);
    const Vector6d u = rapr::test::RandomTwist(rng, 20, 2);
    Vector9d w;
    for (int k = 0; k < 9; ++k) w[k] = uw(rng);
    // W = I (the factorisation is reused), diagonal W and full W (each factorises its own).
    for (int kind = 0; kind < 3; ++kind) {
      TorqueDistribution dist;
      if (kind == 1) REQUIRE(dist.SetWeightDiagonal(w));
      if (kind == 2) REQUIRE(dist.SetWeight(RandomSpd<9>(rng)));
      CHECK(dist.weight_is_identity() == (kind == 0));
      Vector9d a, b;
      REQUIRE(dist.Distribute(st.J, u, tau0, &a));
      REQUIRE(dist.Distribute(st.J, chol, u, tau0, &b));
      INFO("sample " << n << " kind " << kind);
      CHECK((a - b).norm() <= 1e-12 * (1 + a.norm()));
    }
  }
  // A failed factorisation with W = I is a failure, tau zero.
  TorqueDistribution dist;
  rapr::robot::Cholesky6 bad;
  REQUIRE_FALSE(bad.Factor(-Matrix6d::Identity()));
  REQUIRE_FALSE(bad.ok());
  Vector9d tau = Vector9d::Ones();
  CHECK_FALSE(dist.Distribute(Matrix96d::Ones(), bad, Vector6d::Ones(), Vector9d::Zero(), &tau));
  CHECK(tau.isZero(0.0));
}
