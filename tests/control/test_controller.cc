// The controller tick: no allocation, no throw, faults on NaN, saturation policies, virtual wall.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>

#include "plugin/control/controller.h"
#include "tests/common/alloc_counter.h"
#include "tests/common/robot_test_util.h"

using namespace rapr::robot;
using namespace rapr::control;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;
using rapr::test::Rapr9;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Vector9d Ik(const Pose& x) {
  RobotKinematics kin(Rapr9());
  Vector9d q;
  REQUIRE(kin.InverseKinematics(x, &q) == IkStatus::kOk);
  return q;
}

Pose Shifted(const Vector3d& dp, const Vector3d& rot = Vector3d::Zero()) {
  Pose x = Rapr9().home;
  x.p_WP_W += dp;
  x.R_WB = rapr::test::ExpSO3(rot) * x.R_WB;
  return x;
}

// Joint angles for which some leg cannot assemble (its rod constraints have no real solution).
Vector9d NoAssembly() {
  RobotKinematics kin(Rapr9());
  Vector9d q = Ik(Rapr9().home);
  Pose x;
  for (double a = 0.1; a < 3.0; a += 0.1)
    for (double b = -3.0; b < 3.0; b += 0.1) {
      Vector9d qq = q;
      qq[0] += a;  // crank 1 of leg 1 turned, cranks 2 and 3 the other way
      qq[1] += b;
      qq[2] += b;
      if (!kin.ForwardKinematics(qq, &x)) return qq;
    }
  FAIL("no non-assembling joint vector found");
  return q;
}

}  // namespace

TEST_CASE("the tick is noexcept and allocates nothing after construction", "[controller][alloc]") {
  static_assert(noexcept(std::declval<Controller&>().StepFromJoints(
      std::declval<const Vector9d&>(), std::declval<const Vector9d&>(),
      std::declval<const Target&>(), std::declval<ControllerOutput*>())));
  static_assert(noexcept(std::declval<Controller&>().StepFromPose(
      std::declval<const Pose&>(), std::declval<const Vector6d&>(), std::declval<const Vector9d&>(),
      std::declval<const Target&>(), std::declval<ControllerOutput*>())));
  static_assert(noexcept(std::declval<Controller&>().SetMode(ControlMode::kTask)));

  ControllerConfig cfg = ControllerConfig::FromDescription(Rapr9());
  cfg.collaborative_D.diagonal().setConstant(0.5);
  cfg.wall.radius_m = 0.03;
  Controller ctl(Rapr9(), cfg);
  RobotKinematics kin(Rapr9());

  // Inputs prepared before the guard (preparing them may allocate; the tick must not).
  std::mt19937 rng(41);
  std::vector<Pose> poses;
  std::vector<Vector9d> qs;
  for (int n = 0; n < 50; ++n) {
    Pose x;
    Vector9d q;
    REQUIRE(rapr::test::RandomReachablePose(kin, rng, &x, &q, 0.6, 0.08));
    poses.push_back(x);
    qs.push_back(q);
  }
  Target target;
  target.pose = Shifted(Vector3d(0.01, -0.02, 0.01), Vector3d(0.1, 0, 0.2));
  target.twist << 0.1, 0, 0, 0, 0.2, 0;
  target.accel << 0, 1, 0, 3, 0, 0;
  Target far = target;
  far.pose.p_WP_W.x() += 0.5;  // saturates
  Target bad = target;
  bad.twist[2] = kNaN;
  Vector9d qdot = Vector9d::Constant(0.3), q_nan = qs[0], q_garbage = NoAssembly();
  q_nan[4] = kNaN;
  Vector6d twist;
  twist << 0.05, 0.02, -0.1, 0.3, -0.2, 0.1;

  ControllerOutput out;
  uint32_t seen_flags = 0;
  int ticks = 0;
  rapr::test::AllocationCounter guard;
  for (ControlMode mode :
       {ControlMode::kTask, ControlMode::kCollaborative, ControlMode::kVirtualWall}) {
    ctl.SetMode(mode);
    for (size_t n = 0; n < poses.size(); ++n) {
      ctl.StepFromJoints(qs[n], qdot, target, &out);
      seen_flags |= out.flags;
      ctl.StepFromPose(poses[n], twist, qs[n], n % 2 ? far : target, &out);
      seen_flags |= out.flags;
      ticks += 2;
    }
    ctl.StepFromJoints(q_nan, qdot, target, &out);
    seen_flags |= out.flags;
    ctl.StepFromJoints(q_garbage, qdot, target, &out);
    seen_flags |= out.flags;
    ctl.StepFromPose(poses[0], twist, qs[0], bad, &out);
    seen_flags |= out.flags;
    ticks += 3;
  }
  const uint64_t allocations = guard.count();
  INFO(ticks << " ticks");
  CHECK(allocations == 0);
  // The loop really went through the paths it claims to cover.
  CHECK((seen_flags & kFlagSaturated) != 0);
  CHECK((seen_flags & kFlagNotFinite) != 0);
  CHECK((seen_flags & kFlagFkFailed) != 0);
  CHECK((seen_flags & kFlagOutsideWall) != 0);
}

TEST_CASE("NaN inputs give zero torque and kFlagFault | kFlagNotFinite, never a throw",
          "[controller][fault]") {
  Controller ctl(Rapr9(), ControllerConfig::FromDescription(Rapr9()));
  const Pose home = Rapr9().home;
  const Vector9d q = Ik(home);
  Target target;
  target.pose = home;
  ControllerOutput out;
  auto expect_fault = [&](uint32_t cause) {
    CHECK((out.flags & kFlagFault) != 0);
    CHECK((out.flags & cause) != 0);
    CHECK(out.tau_Nm.isZero(0));
    CHECK(out.tau_Nm.allFinite());
  };
  // A healthy tick first, so that the fault really zeroes a non-zero torque.
  ctl.StepFromJoints(q, Vector9d::Zero(), target, &out);
  REQUIRE(out.flags == kFlagNone);
  REQUIRE(out.tau_Nm.norm() > 0.5);

  Vector9d qn = q;
  qn[7] = kNaN;
  ctl.StepFromJoints(qn, Vector9d::Zero(), target, &out);
  expect_fault(kFlagNotFinite);
  Vector9d qd = Vector9d::Zero();
  qd[0] = std::numeric_limits<double>::infinity();
  ctl.StepFromJoints(q, qd, target, &out);
  expect_fault(kFlagNotFinite);
  Pose pn = home;
  pn.p_WP_W.y() = kNaN;
  ctl.StepFromPose(pn, Vector6d::Zero(), q, target, &out);
  expect_fault(kFlagNotFinite);
  Vector6d tn = Vector6d::Zero();
  tn[5] = kNaN;
  ctl.StepFromPose(home, tn, q, target, &out);
  expect_fault(kFlagNotFinite);
  Target tgn = target;
  tgn.pose.R_WB(1, 1) = kNaN;
  ctl.StepFromPose(home, Vector6d::Zero(), q, tgn, &out);
  expect_fault(kFlagNotFinite);
  tgn = target;
  tgn.accel[0] = kNaN;
  ctl.StepFromJoints(q, Vector9d::Zero(), tgn, &out);
  expect_fault(kFlagNotFinite);
  // Joint angles no leg can assemble: FK fails.
  ctl.StepFromJoints(NoAssembly(), Vector9d::Zero(), target, &out);
  expect_fault(kFlagFkFailed);
  // And a healthy tick clears the flags again.
  ctl.StepFromJoints(q, Vector9d::Zero(), target, &out);
  CHECK(out.flags == kFlagNone);
}

TEST_CASE("saturation policies behave as documented and set kFlagSaturated",
          "[controller][saturation]") {
  ControllerConfig cfg = ControllerConfig::FromDescription(Rapr9());
  for (int k = 0; k < 9; ++k) cfg.torque_limit_Nm[k] = 2.0 + 0.25 * k;  // per-joint limits
  const Pose x = Shifted(Vector3d(0.01, 0.0, -0.01), Vector3d(0, 0.1, 0));
  const Vector9d q = Ik(x);
  Target near, far;
  near.pose = Shifted(Vector3d(0.012, 0.0, -0.01), Vector3d(0, 0.1, 0));
  far.pose = Shifted(Vector3d(0.05, 0.12, 0.05), Vector3d(0.3, -0.2, 0.4));

  SECTION("below the limits: untouched, no flag") {
    Controller ctl(Rapr9(), cfg);
    ControllerOutput out;
    ctl.StepFromPose(x, Vector6d::Zero(), q, near, &out);
    REQUIRE((out.flags & kFlagFault) == 0);
    CHECK((out.flags & kFlagSaturated) == 0);
    CHECK(out.tau_Nm == out.tau_unsaturated_Nm);
    CHECK(out.saturation_scale < 1);
  }
  SECTION("scale keeps the direction") {
    cfg.saturation = SaturationPolicy::kScaleUniform;
    Controller ctl(Rapr9(), cfg);
    ControllerOutput out;
    ctl.StepFromPose(x, Vector6d::Zero(), q, far, &out);
    REQUIRE((out.flags & kFlagFault) == 0);
    CHECK((out.flags & kFlagSaturated) != 0);
    double over = 0;
    for (int k = 0; k < 9; ++k)
      over = std::max(over, std::abs(out.tau_unsaturated_Nm[k]) / cfg.torque_limit_Nm[k]);
    REQUIRE(over > 1.5);
    CHECK_THAT(out.saturation_scale, WithinRel(over, 1e-12));
    CHECK((out.tau_Nm - out.tau_unsaturated_Nm / over).norm() <=
          1e-12 * out.tau_unsaturated_Nm.norm());
    double worst = 0;
    for (int k = 0; k < 9; ++k) {
      CHECK(std::abs(out.tau_Nm[k]) <= cfg.torque_limit_Nm[k] * (1 + 1e-12));
      worst = std::max(worst, std::abs(out.tau_Nm[k]) / cfg.torque_limit_Nm[k]);
    }
    CHECK_THAT(worst, WithinAbs(1.0, 1e-12));  // the worst joint sits exactly at its limit
  }
  SECTION("clip clamps each joint") {
    cfg.saturation = SaturationPolicy::kClipPerJoint;
    Controller ctl(Rapr9(), cfg);
    ControllerOutput out;
    ctl.StepFromPose(x, Vector6d::Zero(), q, far, &out);
    REQUIRE((out.flags & kFlagFault) == 0);
    CHECK((out.flags & kFlagSaturated) != 0);
    int clipped = 0;
    for (int k = 0; k < 9; ++k) {
      const double lim = cfg.torque_limit_Nm[k], raw = out.tau_unsaturated_Nm[k];
      CHECK(out.tau_Nm[k] == std::max(-lim, std::min(lim, raw)));
      clipped += std::abs(raw) > lim;
    }
    CHECK(clipped >= 1);
    CHECK(clipped < 9);  // so that "keeps the unsaturated joints" is actually exercised
  }
}

TEST_CASE("collaborative mode: gravity compensation plus the configured damping",
          "[controller][modes]") {
  ControllerConfig cfg = ControllerConfig::FromDescription(Rapr9());
  cfg.mode = ControlMode::kCollaborative;
  cfg.collaborative_D.diagonal() << 1, 2, 3, 0.01, 0.02, 0.03;
  Controller ctl(Rapr9(), cfg);
  const Pose x = Shifted(Vector3d(0.02, -0.01, 0.03), Vector3d(0.2, 0.1, -0.3));
  Vector6d t;
  t << 0.1, -0.2, 0.05, 0.5, 0.4, -0.3;
  Target target;
  target.pose = Shifted(Vector3d(0.1, 0, 0));  // ignored in collaborative mode
  target.twist.setConstant(1.0);
  ControllerOutput out;
  ctl.StepFromPose(x, t, Ik(x), target, &out);
  REQUIRE((out.flags & kFlagFault) == 0);
  CHECK(out.active_mode == ControlMode::kCollaborative);
  Vector6d u = ctl.dynamics_terms().g - cfg.collaborative_D * t;
  CHECK((out.u - u).norm() <= 1e-12 * (1 + u.norm()));
  CHECK(out.zeta.norm() == 0);
}

TEST_CASE("virtual wall: collaborative inside the cylinder, task-mode spring to it outside",
          "[controller][modes]") {
  ControllerConfig cfg = ControllerConfig::FromDescription(Rapr9());
  cfg.mode = ControlMode::kVirtualWall;
  cfg.wall.centre_xy_m << 0.01, -0.005;
  cfg.wall.radius_m = 0.04;
  Controller ctl(Rapr9(), cfg);
  const Matrix6d K = cfg.task_gains.K, D = cfg.task_gains.D;
  Vector6d t;
  t << 0.1, -0.05, 0.02, 0.2, 0.1, -0.1;
  Target target;
  target.pose = Shifted(Vector3d(-0.05, 0.05, 0.02));  // ignored: the wall defines the target
  ControllerOutput out;

  // Inside, just short of the wall: the collaborative law (D_collab = 0 by default): u = g.
  const Vector3d rot(0.1, -0.2, 0.3);
  Pose inside =
      Shifted(Vector3d(0.01 + 0.0399 * std::cos(0.7), -0.005 + 0.0399 * std::sin(0.7), 0.01), rot);
  ctl.StepFromPose(inside, t, Ik(inside), target, &out);
  REQUIRE((out.flags & kFlagFault) == 0);
  CHECK(out.active_mode == ControlMode::kCollaborative);
  CHECK((out.flags & kFlagOutsideWall) == 0);
  CHECK((out.u - ctl.dynamics_terms().g).norm() <= 1e-12);

  // Just outside: task gains, p* = the projection of p onto the cylinder, R* = R, t* = 0.
  for (double r : {0.0401, 0.06}) {
    Pose outside =
        Shifted(Vector3d(0.01 + r * std::cos(0.7), -0.005 + r * std::sin(0.7), 0.01), rot);
    ctl.StepFromPose(outside, t, Ik(outside), target, &out);
    REQUIRE((out.flags & kFlagFault) == 0);
    CHECK(out.active_mode == ControlMode::kTask);
    CHECK((out.flags & kFlagOutsideWall) != 0);
    Vector3d p_star(0.01 + 0.04 * std::cos(0.7), -0.005 + 0.04 * std::sin(0.7), outside.p_WP_W.z());
    Vector6d zeta = Vector6d::Zero();
    zeta.head<3>() = p_star - outside.p_WP_W;
    CHECK((out.zeta - zeta).norm() <= 1e-12);
    CHECK_THAT(out.eta, WithinAbs(1.0, 1e-12));
    const auto& dyn = ctl.dynamics_terms();
    // zeta's rotational part is zero, so K~ zeta = K zeta exactly.
    Vector6d u = dyn.g - D * t + K * zeta;
    CHECK((out.u - u).norm() <= 1e-10 * (1 + u.norm()));
    // The spring pulls back towards the axis: the horizontal force points inwards.
    Eigen::Vector2d radial(std::cos(0.7), std::sin(0.7));
    CHECK((out.u - dyn.g + D * t).head<2>().dot(radial) < 0);
  }
}

TEST_CASE("friction compensation: off by default, tau_f added to (18) when on, smooth at rest",
          "[controller][friction]") {
  const RobotDescription& d = Rapr9();
  ControllerConfig off = ControllerConfig::FromDescription(d);
  REQUIRE_FALSE(off.friction.enabled);  // the paper's law is the default
  for (int k = 0; k < 9; ++k) {
    CHECK(off.friction.coulomb_Nm[k] == JointFriction(d, k / 3, k % 3).coulomb_Nm);
    CHECK(off.friction.viscous_Nms_per_rad[k] ==
          JointFriction(d, k / 3, k % 3).viscous_Nms_per_rad);
  }
  ControllerConfig on = off;
  on.friction.enabled = true;
  on.friction.smoothing_rad_per_s = 0.02;
  for (int k = 0; k < 9; ++k) {  // per-joint values, as a fitted file has them
    on.friction.coulomb_Nm[k] = 0.04 + 0.01 * k;
    on.friction.viscous_Nms_per_rad[k] = 0.01 + 0.003 * k;
  }
  Controller c_off(d, off), c_on(d, on);
  const Pose x = Shifted(Vector3d(0.01, -0.02, 0.01), Vector3d(0.1, 0, 0.2));
  const Vector9d q = Ik(x);
  Vector6d twist;
  twist << 0.05, 0.02, -0.1, 0.3, -0.2, 0.1;
  Target target;
  target.pose = Shifted(Vector3d(0.0, -0.01, 0.02));
  target.twist << 0.1, 0, 0.05, 0, 0.4, 0;
  for (ControlMode mode : {ControlMode::kTask, ControlMode::kCollaborative}) {
    c_off.SetMode(mode);
    c_on.SetMode(mode);
    ControllerOutput a, b;
    c_off.StepFromPose(x, twist, q, target, &a);
    c_on.StepFromPose(x, twist, q, target, &b);
    REQUIRE(a.flags == kFlagNone);
    REQUIRE(b.flags == kFlagNone);
    CHECK(a.tau_friction_Nm.norm() == 0);
    // Task: the target's joint velocity (feedforward); collaborative: the measured one.
    const Vector6d& t = mode == ControlMode::kTask ? target.twist : twist;
    const Vector9d qd = c_on.kinematic_state().J * t;
    Vector9d expect;
    for (int k = 0; k < 9; ++k)
      expect[k] = on.friction.coulomb_Nm[k] * std::tanh(qd[k] / 0.02) +
                  on.friction.viscous_Nms_per_rad[k] * qd[k];
    INFO("mode " << ToString(mode));
    CHECK((b.tau_friction_Nm - expect).norm() < 1e-12);
    CHECK((b.tau_unsaturated_Nm - a.tau_unsaturated_Nm - expect).norm() < 1e-12);
    CHECK(expect.norm() > 0.05);     // the compensation is not negligible here
    CHECK((b.u - a.u).norm() == 0);  // the task-space law is untouched
  }
  // Measured velocity in task mode too, when asked.
  ControllerConfig meas = on;
  meas.friction.velocity = FrictionVelocity::kMeasured;
  Controller c_meas(d, meas);
  ControllerOutput m;
  c_meas.StepFromPose(x, twist, q, target, &m);
  CHECK((m.tau_friction_Nm - FrictionTorque(meas.friction, c_meas.kinematic_state().J * twist))
            .norm() < 1e-15);
  // Smooth through zero: continuous, odd, below the Coulomb level, slope F_c / v_s + F_v at 0.
  Vector9d v = Vector9d::Zero();
  CHECK(FrictionTorque(on.friction, v).norm() == 0);
  v.setConstant(1e-6);
  const Vector9d small = FrictionTorque(on.friction, v);
  for (int k = 0; k < 9; ++k) {
    CHECK_THAT(
        small[k] / 1e-6,
        WithinRel(on.friction.coulomb_Nm[k] / 0.02 + on.friction.viscous_Nms_per_rad[k], 1e-6));
    CHECK(FrictionTorque(on.friction, -v)[k] == -small[k]);
  }
  v.setConstant(0.5);  // well above v_s: Coulomb + viscous
  const Vector9d big = FrictionTorque(on.friction, v);
  for (int k = 0; k < 9; ++k)
    CHECK_THAT(
        big[k],
        WithinRel(on.friction.coulomb_Nm[k] + 0.5 * on.friction.viscous_Nms_per_rad[k], 1e-9));
  // Bad coefficients are refused.
  ControllerConfig bad = on;
  bad.friction.coulomb_Nm[3] = -0.1;
  CHECK_THROWS_AS(Controller(d, bad), std::invalid_argument);
  bad = on;
  bad.friction.smoothing_rad_per_s = 0;
  CHECK_THROWS_AS(Controller(d, bad), std::invalid_argument);
  bad = on;
  bad.friction.viscous_Nms_per_rad[0] = kNaN;
  CHECK_THROWS_AS(Controller(d, bad), std::invalid_argument);
}

TEST_CASE("the tick with a payload and friction compensation allocates nothing",
          "[controller][alloc][friction]") {
  RobotDescription d = Rapr9();
  d.payload.present = true;
  d.payload.mass_kg = 0.3;
  d.payload.com_B_m = Vector3d(0.02, 0.015, 0.035);
  d.payload.inertia_about_com_B_kgm2 = Vector3d(1.6e-4, 1.6e-4, 1.3e-4).asDiagonal();
  ControllerConfig cfg = ControllerConfig::FromDescription(d);
  cfg.friction.enabled = true;
  cfg.dynamics.include_link_inertia = true;
  Controller ctl(d, cfg);
  const Vector9d q = Ik(Shifted(Vector3d(0.01, 0, 0.02), Vector3d(0.2, 0.1, 0)));
  Vector9d qdot = Vector9d::Constant(0.2);
  Target target;
  target.pose = Rapr9().home;
  target.twist << 0.1, 0, 0, 0, 0.2, 0;
  ControllerOutput out;
  rapr::test::AllocationCounter guard;
  for (ControlMode mode : {ControlMode::kTask, ControlMode::kCollaborative}) {
    ctl.SetMode(mode);
    for (int n = 0; n < 100; ++n) {
      qdot[n % 9] = -qdot[n % 9];
      ctl.StepFromJoints(q, qdot, target, &out);
    }
  }
  CHECK(guard.count() == 0);
  CHECK(out.flags == kFlagNone);
  CHECK(out.tau_friction_Nm.norm() > 0);
}

TEST_CASE("the tick's C t* (C not formed) gives the u of the matrix form M a* + C t* + g + ...",
          "[controller][dynamics]") {
  // StepFromJoints evaluates C t* without forming C (RobotDynamics::CoriolisTimes); StepFromPose
  // at the pose and twist it estimated also forms J_dot and C: u must be (17) written with that C,
  // with and without a payload, the links' inertia on and off.
  for (bool payload : {false, true})
    for (bool inertia : {false, true}) {
      RobotDescription d = Rapr9();
      if (payload) {
        d.payload.present = true;
        d.payload.mass_kg = 0.3;
        d.payload.com_B_m = Vector3d(0.02, 0.015, 0.035);
        d.payload.inertia_about_com_B_kgm2 = Vector3d(1.6e-4, 1.2e-4, 0.9e-4).asDiagonal();
      }
      ControllerConfig cfg = ControllerConfig::FromDescription(d);
      cfg.dynamics.include_link_inertia = inertia;
      Controller ctl(d, cfg);
      RobotKinematics kin(d);
      std::mt19937 rng(payload * 2 + inertia + 51);
      for (int n = 0; n < 20; ++n) {
        Pose x;
        Vector9d q;
        REQUIRE(rapr::test::RandomReachablePose(kin, rng, &x, &q, 0.4, 0.05));
        KinematicState st;
        kin.Evaluate(x, q, &st);
        const Vector9d qdot = st.J * rapr::test::RandomTwist(rng);
        Target target;
        target.pose = rapr::test::RandomPoseNear(x, rng, 0.05, 0.05, 0.005);
        target.twist = rapr::test::RandomTwist(rng, 0.2, 1.0);
        target.accel = rapr::test::RandomTwist(rng, 1.0, 3.0);
        ControllerOutput tick, ref;
        ctl.StepFromJoints(q, qdot, target, &tick);
        REQUIRE((tick.flags & kFlagFault) == 0);
        CHECK(std::isnan(ctl.dynamics_terms().C(0, 0)));  // not formed by the tick (header)
        ctl.StepFromPose(tick.pose, tick.twist, q, target, &ref);
        REQUIRE((ref.flags & kFlagFault) == 0);
        const DynamicsTerms& dyn = ctl.dynamics_terms();
        REQUIRE(dyn.C.allFinite());
        const Vector6d u = dyn.M * target.accel + dyn.C * target.twist + dyn.g +
                           cfg.task_gains.D * (target.twist - tick.twist) +
                           ctl.impedance().Ktilde * ref.zeta;
        INFO("payload " << payload << " inertia " << inertia << " sample " << n);
        CHECK((tick.u - u).norm() <= 1e-12 * (1 + u.norm()));
        CHECK((ref.u - u).norm() <= 1e-12 * (1 + u.norm()));
        CHECK((dyn.C * target.twist).norm() > 1e-4);  // C t* matters at this tolerance
        CHECK((tick.tau_unsaturated_Nm - ref.tau_unsaturated_Nm).norm() <=
              1e-12 * (1 + ref.tau_unsaturated_Nm.norm()));
      }
    }
}
