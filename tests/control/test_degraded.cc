// The degraded mode of the controller: the distribution (18) with actuators out of service, the
// 8-encoder FK, the conditioning check that refuses a whole leg out.
#include <catch2/catch.hpp>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <vector>

#include "plugin/control/controller.h"
#include "tests/common/alloc_counter.h"
#include "tests/common/robot_test_util.h"

using namespace rapr::robot;
using namespace rapr::control;
using rapr::test::Rapr9;

namespace {

// The paper's problem with the extra constraints, solved directly: minimise
// (tau - tau0)^T W (tau - tau0) subject to J^T tau = u and tau_k = 0 for the joints not in
// `active` (KKT system with dynamic matrices; independent of the masked implementation).
Vector9d KktReference(const Matrix96d& J, const Matrix9d& W, const Vector6d& u,
                      const Vector9d& tau0, uint32_t active) {
  int off = 0;
  for (int k = 0; k < 9; ++k) off += (active >> k) & 1u ? 0 : 1;
  const int n = 9 + 6 + off;
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
  K.topLeftCorner(9, 9) = 2 * W;
  K.block(0, 9, 9, 6) = J;
  K.block(9, 0, 6, 9) = J.transpose();
  b.head(9) = 2 * W * tau0;
  b.segment(9, 6) = u;
  int c = 15;
  for (int k = 0; k < 9; ++k)
    if (!((active >> k) & 1u)) {
      K(k, c) = K(c, k) = 1;
      ++c;
    }
  const Eigen::VectorXd x = K.fullPivLu().solve(b);
  return x.head(9);
}

// The "row removed" form: J_a (active rows only) in eq. (18) with W_aa.
Vector9d RowsRemoved(const Matrix96d& J, const Matrix9d& W, const Vector6d& u, const Vector9d& tau0,
                     uint32_t active) {
  std::vector<int> a;
  for (int k = 0; k < 9; ++k)
    if ((active >> k) & 1u) a.push_back(k);
  const int m = static_cast<int>(a.size());
  Eigen::MatrixXd Ja(m, 6), Waa(m, m);
  Eigen::VectorXd t0(m);
  for (int i = 0; i < m; ++i) {
    Ja.row(i) = J.row(a[i]);
    t0[i] = tau0[a[i]];
    for (int j = 0; j < m; ++j) Waa(i, j) = W(a[i], a[j]);
  }
  const Eigen::MatrixXd Wi = Waa.inverse();
  const Eigen::MatrixXd pinv = Wi * Ja * (Ja.transpose() * Wi * Ja).inverse();
  const Eigen::VectorXd ta =
      pinv * u + (Eigen::MatrixXd::Identity(m, m) - pinv * Ja.transpose()) * t0;
  Vector9d tau = Vector9d::Zero();
  for (int i = 0; i < m; ++i) tau[a[i]] = ta[i];
  return tau;
}

}  // namespace

TEST_CASE("DistributeMasked is the distribution (18) with the dropped joints' torque forced to 0",
          "[distribution][degraded]") {
  RobotKinematics kin(Rapr9());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-5, 5);
  const std::vector<uint32_t> masks = {0x1FF & ~(1u << 0), 0x1FF & ~(1u << 4), 0x1FF & ~(1u << 8),
                                       0x1FF & ~((1u << 1) | (1u << 5))};
  int checked = 0;
  for (int trial = 0; trial < 20; ++trial) {
    Pose x;
    Vector9d q;
    REQUIRE(rapr::test::RandomReachablePose(kin, rng, &x, &q, 0.5, 0.06));
    KinematicState st;
    kin.Evaluate(x, q, &st);
    REQUIRE(st.valid);
    Vector6d u;
    Vector9d tau0;
    for (int k = 0; k < 6; ++k) u[k] = uni(rng);
    for (int k = 0; k < 9; ++k) tau0[k] = uni(rng);
    for (int wk = 0; wk < 3; ++wk) {
      Matrix9d W = Matrix9d::Identity();
      if (wk == 1) W.diagonal() << 1, 2, 3, 0.5, 1, 4, 2, 1, 0.7;
      if (wk == 2) W = rapr::test::RandomSpd<9>(rng, 2.0);
      TorqueDistribution dist;
      REQUIRE(dist.SetWeight(W));
      // The full mask is the plain (18).
      Vector9d tau_full, tau_mask;
      REQUIRE(dist.Distribute(st.J, u, tau0, &tau_full));
      REQUIRE(dist.DistributeMasked(st.J, 0x1FF, u, tau0, &tau_mask));
      CHECK((tau_full - tau_mask).norm() < 1e-12 * (1 + tau_full.norm()));
      for (uint32_t m : masks) {
        Vector9d tau;
        REQUIRE(dist.DistributeMasked(st.J, m, u, tau0, &tau));
        const Vector9d ref = KktReference(st.J, W, u, tau0, m);
        const Vector9d rows = RowsRemoved(st.J, W, u, tau0, m);
        INFO("trial " << trial << " weight " << wk << " mask 0x" << std::hex << m);
        CHECK((tau - ref).norm() < 1e-8 * (1 + ref.norm()));
        // The row-removed (18) of the 8 remaining joints: the same for a diagonal W (a full W
        // couples the fixed tau_k = 0 into the norm: DistributeMasked's tau0').
        if (wk < 2) CHECK((tau - rows).norm() < 1e-8 * (1 + rows.norm()));
        CHECK((st.J.transpose() * tau - u).norm() < 1e-9 * (1 + u.norm()));
        for (int k = 0; k < 9; ++k)
          if (!((m >> k) & 1u)) CHECK(tau[k] == 0.0);
        // Not the unmasked answer: the constraint changes the solution.
        CHECK((tau - tau_full).norm() > 1e-6);
        ++checked;
      }
    }
  }
  CHECK(checked == 20 * 3 * 4);
}

TEST_CASE("one actuator out keeps the platform controllable, a whole leg out does not",
          "[controller][degraded]") {
  ControllerConfig cfg = ControllerConfig::FromDescription(Rapr9());
  Controller ctl(Rapr9(), cfg);
  RobotKinematics kin(Rapr9());
  std::mt19937 rng(3);
  double worst_one = 1, best_leg = 0;
  for (int trial = 0; trial < 30; ++trial) {
    Pose x;
    Vector9d q;
    REQUIRE(rapr::test::RandomReachablePose(kin, rng, &x, &q, 0.5, 0.06));
    Target t;
    t.pose = x;
    ControllerOutput out;
    ctl.SetMasks(0x1FF, 0x1FF);
    ctl.StepFromJoints(q, Vector9d::Zero(), t, &out);
    REQUIRE((out.flags & kFlagFault) == 0);
    for (int k = 0; k < 9; ++k)
      worst_one = std::min(worst_one, ctl.ConditioningRatio(0x1FF & ~(1u << k)));
    for (int leg = 0; leg < 3; ++leg)
      best_leg = std::max(best_leg, ctl.ConditioningRatio(0x1FF & ~(7u << (3 * leg))));
  }
  INFO("worst one-joint ratio " << worst_one << ", best one-leg ratio " << best_leg);
  CHECK(worst_one > cfg.degraded.min_conditioning_ratio);
  CHECK(best_leg < 1e-9);

  // A leg's actuators out: the controller refuses (zero torque, kFlagDegradedSingular).
  Vector9d q;
  REQUIRE(kin.InverseKinematics(Rapr9().home, &q) == IkStatus::kOk);
  Target t;
  t.pose = Rapr9().home;
  t.pose.p_WP_W.z() += 0.01;
  ControllerOutput out;
  ctl.SetMasks(0x1FF & ~(7u << 3), 0x1FF);
  ctl.StepFromJoints(q, Vector9d::Zero(), t, &out);
  CHECK((out.flags & kFlagDegradedSingular) != 0);
  CHECK(out.tau_Nm.isZero());
  // One actuator out: a torque, zero on that joint, giving the wrench the law asks for.
  ctl.SetMasks(0x1FF & ~(1u << 4), 0x1FF);
  ctl.StepFromJoints(q, Vector9d::Zero(), t, &out);
  CHECK((out.flags & kFlagFault) == 0);
  CHECK((out.flags & kFlagDegraded) != 0);
  CHECK(out.tau_Nm[4] == 0.0);
  CHECK(out.tau_Nm.norm() > 0.1);
  CHECK((ctl.kinematic_state().J.transpose() * out.tau_unsaturated_Nm - out.u).norm() < 1e-9);
}

TEST_CASE("with one encoder dropped the pose comes from the other eight",
          "[controller][degraded]") {
  ControllerConfig cfg = ControllerConfig::FromDescription(Rapr9());
  Controller ctl(Rapr9(), cfg);
  RobotKinematics kin(Rapr9());
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    Pose x0, x1;
    Vector9d q0, q1;
    REQUIRE(rapr::test::RandomReachablePose(kin, rng, &x0, &q0, 0.5, 0.06));
    // The next "tick": the platform moved 1 mm and 0.3 degrees.
    x1 = x0;
    x1.p_WP_W += Vector3d(0.0006, -0.0005, 0.0006);
    x1.R_WB = rapr::test::ExpSO3(Vector3d(0.003, -0.002, 0.004)) * x0.R_WB;
    if (kin.InverseKinematics(x1, &q1) != IkStatus::kOk) continue;
    Target t;
    t.pose = x0;
    ControllerOutput out;
    ctl.ResetDegraded();
    ctl.StepFromJoints(q0, Vector9d::Zero(), t, &out);  // the full FK: the last good pose
    REQUIRE((out.flags & kFlagFault) == 0);
    const int bad = trial % 9;
    ctl.SetMasks(0x1FF, 0x1FF & ~(1u << bad));
    Vector9d q = q1;
    q[bad] += 0.3;  // a frozen/jumped reading: ignored
    // Joint velocities of a known twist; the dropped joint's is garbage.
    Vector6d tw;
    tw << 0.01, -0.02, 0.005, 0.1, 0.05, -0.2;
    KinematicState st1;
    kin.Evaluate(x1, q1, &st1);
    Vector9d qdot = st1.J * tw;
    qdot[bad] = 5;
    ctl.StepFromJoints(q, qdot, t, &out);
    INFO("trial " << trial << " dropped joint " << bad);
    REQUIRE((out.flags & kFlagFault) == 0);
    CHECK((out.flags & kFlagDegraded) != 0);
    CHECK((out.pose.p_WP_W - x1.p_WP_W).norm() < 1e-9);
    CHECK((out.pose.R_WB - x1.R_WB).norm() < 1e-9);
    CHECK((out.twist - tw).norm() < 1e-8);
    // The full FK with the bad reading is far off (what the drop avoids).
    Pose wrong;
    if (kin.ForwardKinematics(q, &wrong)) CHECK((wrong.p_WP_W - x1.p_WP_W).norm() > 1e-3);
  }
  // Without a last pose (no full-FK tick since ResetDegraded) there is nothing to start from.
  ctl.ResetDegraded();
  ctl.SetMasks(0x1FF, 0x1FF & ~1u);
  Vector9d q;
  REQUIRE(kin.InverseKinematics(Rapr9().home, &q) == IkStatus::kOk);
  Target t;
  t.pose = Rapr9().home;
  ControllerOutput out;
  ctl.StepFromJoints(q, Vector9d::Zero(), t, &out);
  CHECK((out.flags & kFlagFault) != 0);
}

TEST_CASE("the degraded tick allocates nothing", "[controller][degraded][alloc]") {
  static_assert(noexcept(std::declval<Controller&>().SetMasks(0, 0)));
  static_assert(noexcept(std::declval<Controller&>().ConditioningRatio(0)));
  ControllerConfig cfg = ControllerConfig::FromDescription(Rapr9());
  cfg.W.diagonal() << 1, 2, 3, 1, 2, 3, 1, 2, 3;
  Controller ctl(Rapr9(), cfg);
  ControllerConfig full = cfg;
  full.W = Matrix9d::Identity() + 0.1 * Matrix9d::Ones();
  Controller ctl_full(Rapr9(), full);
  RobotKinematics kin(Rapr9());
  Vector9d q;
  REQUIRE(kin.InverseKinematics(Rapr9().home, &q) == IkStatus::kOk);
  Target t;
  t.pose = Rapr9().home;
  t.pose.p_WP_W.x() += 0.01;
  ControllerOutput out;
  uint32_t seen = 0;
  rapr::test::AllocationCounter guard;
  for (Controller* c : {&ctl, &ctl_full}) {
    c->StepFromJoints(q, Vector9d::Zero(), t, &out);
    for (int k = 0; k < 9; ++k) {
      c->SetMasks(0x1FF & ~(1u << k), 0x1FF & ~(1u << k));
      c->StepFromJoints(q, Vector9d::Zero(), t, &out);
      seen |= out.flags;
      c->SetMasks(0x1FF & ~(1u << k), 0x1FF);
      c->StepFromJoints(q, Vector9d::Zero(), t, &out);
      seen |= out.flags;
    }
    c->SetMasks(0x1FF & ~7u, 0x1FF & ~7u);
    c->StepFromJoints(q, Vector9d::Zero(), t, &out);
    seen |= out.flags;
  }
  CHECK(guard.count() == 0);
  CHECK((seen & kFlagDegraded) != 0);
  CHECK((seen & kFlagDegradedSingular) != 0);
}
