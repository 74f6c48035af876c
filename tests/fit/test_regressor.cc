// The analytic regressor against the robot model: statics (g), the inertia at rest (M + the links'
// inertia), the platform's full dynamics (M t_dot + C t + g), the power balance d(T + V)/dt =
// t^T Y theta for the links' velocity terms, Evaluate == EvaluateAtPose, and theta <-> robot file.
#include <catch2/catch.hpp>

#include <random>

#include "hil/fit/dynamics_regressor.h"
#include "plugin/robot/dynamics.h"
#include "tests/common/robot_test_util.h"
#include "tests/fit/synthetic.h"

using namespace rapr;
using fit::RegressorRow;
using robot::Matrix96d;
using robot::Vector6d;
using robot::Vector9d;

namespace {
const robot::RobotDescription& AsBuilt() {
  static const auto d = robot::LoadRobotDescription(std::string(RAPR_SOURCE_DIR) +
                                                    "/scenes/robot/asbuilt/rapr9_asbuilt.yaml");
  return d;
}
Eigen::VectorXd WithoutFriction(Eigen::VectorXd th) {
  th.segment<27>(fit::kCoulomb).setZero();
  return th;
}
}  // namespace

TEST_CASE("regressor: Y theta equals the model's g at rest and (M + M_links) t_dot + g from rest",
          "[regressor]") {
  const auto& D = test::Rapr9();
  fit::DynamicsRegressor reg(D, 0.02);
  robot::RobotDynamics dyn(D);
  const Eigen::VectorXd th = WithoutFriction(fit::DynamicsParametersOf(D));
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 10; ++trial) {
    const test::Motion m = test::MotionAt(D.home, 0.7 * trial, 1.0);
    Vector6d tdot;
    for (int k = 0; k < 6; ++k) tdot[k] = (k < 3 ? 5 : 50) * u(rng);
    RegressorRow Y;
    Vector9d q, qd, qdd;
    robot::KinematicState st;
    REQUIRE(reg.EvaluateAtPose(m.pose, Vector6d::Zero(), Vector6d::Zero(), &Y, &q, &qd, &qdd, &st));
    robot::DynamicsTerms terms;
    dyn.Compute(st, Vector6d::Zero(), Matrix96d::Zero(), robot::DynamicsOptions{}, &terms);
    CHECK((Y * th - terms.g).norm() < 1e-10 * terms.g.norm());
    REQUIRE(reg.EvaluateAtPose(m.pose, Vector6d::Zero(), tdot, &Y, &q, &qd, &qdd, &st));
    const Vector6d expect = (terms.M + dyn.LinkInertia(st)) * tdot + terms.g;
    INFO("trial " << trial << " |diff| " << (Y * th - expect).norm());
    CHECK((Y * th - expect).norm() < 1e-9 * expect.norm());
  }
}

namespace {

// Y theta (friction and the link inertias off) against the model's M t_dot + C t + g with the
// links' gravity off, at ten poses and twists of test::MotionAt starting at phase `phase0`.
void CheckPlatformPartAgainstModel(const robot::RobotDescription& D, double phase0) {
  fit::DynamicsRegressor reg(D, 0.02);
  robot::RobotDynamics dyn(D);
  Eigen::VectorXd th = WithoutFriction(fit::DynamicsParametersOf(D));
  th.segment(fit::kCrankInertia, fit::kCoulomb - fit::kCrankInertia).setZero();
  robot::DynamicsOptions no_links;
  no_links.include_link_gravity = false;
  for (int trial = 0; trial < 10; ++trial) {
    const test::Motion m = test::MotionAt(D.home, 0.37 * trial + phase0, 2.0);
    RegressorRow Y;
    Vector9d q, qd, qdd;
    robot::KinematicState st;
    REQUIRE(reg.EvaluateAtPose(m.pose, m.twist, m.twist_rate, &Y, &q, &qd, &qdd, &st));
    Matrix96d Jdot;
    reg.kinematics().JacobianDerivative(st, m.twist, &Jdot);
    robot::DynamicsTerms terms;
    dyn.Compute(st, m.twist, Jdot, no_links, &terms);
    const Vector6d expect = terms.M * m.twist_rate + terms.C * m.twist + terms.g;
    INFO("trial " << trial << " |diff| " << (Y * th - expect).norm());
    CHECK((Y * th - expect).norm() < 1e-9 * expect.norm());
  }
}

}  // namespace

TEST_CASE("regressor: the platform part equals M t_dot + C t + g of the model (links off)",
          "[regressor]") {
  CheckPlatformPartAgainstModel(test::Rapr9(), 0.0);
}

TEST_CASE("regressor: with a payload, Y theta equals the model's M t_dot + C t + g (links off)",
          "[regressor][payload]") {
  // The model's payload terms (plugin/robot/dynamics.h, the paper's form extended) against the
  // regressor's rigid body about P, derived independently (mass, first moment, inertia about P).
  const auto& D = AsBuilt();
  REQUIRE(D.payload.present);
  CheckPlatformPartAgainstModel(D, 0.05);
}

TEST_CASE("regressor: power balance d(T + V)/dt = t^T Y theta with the links (velocity terms)",
          "[regressor]") {
  const auto& D = AsBuilt();  // payload: the first moment's terms too
  fit::DynamicsRegressor reg(D, 0.02);
  robot::RobotDynamics dyn(D);
  const Eigen::VectorXd th = WithoutFriction(fit::DynamicsParametersOf(D));
  // The energy of the model with the payload as part of the platform body: T from theta's rigid
  // body about P, V from its COM; the links from the model's LinkInertia / PotentialEnergy.
  auto energy = [&](const test::Motion& m) {
    Vector9d q;
    REQUIRE(reg.kinematics().InverseKinematics(m.pose, &q) == robot::IkStatus::kOk);
    robot::KinematicState st;
    reg.kinematics().Evaluate(m.pose, q, &st);
    const double mass = th[fit::kPlatformMass];
    const robot::Vector3d h = th.segment<3>(fit::kPlatformFirstMoment);
    const auto& v = th.segment<6>(fit::kPlatformInertia);
    robot::Matrix3d I;
    I << v[0], v[3], v[4], v[3], v[1], v[5], v[4], v[5], v[2];
    const robot::Matrix3d& R = m.pose.R_WB;
    const robot::Vector3d pd = m.twist.head<3>(), w = m.twist.tail<3>();
    double T = 0.5 * mass * pd.squaredNorm() + pd.dot(w.cross(R * h)) +
               0.5 * w.dot(R * I * R.transpose() * w);
    const Vector9d qd = st.J * m.twist;
    T += 0.5 * D.actuation.joint_side_inertia_kgm2 * qd.squaredNorm();
    T += 0.5 * m.twist.dot(dyn.LinkInertia(st) * m.twist);
    robot::DynamicsOptions links;
    double V =
        dyn.PotentialEnergy(st, links) + D.platform.mass_kg * D.gravity_W_mps2.dot(m.pose.p_WP_W);
    if (D.payload.present)  // the model's V has the payload too: taken out, theta's body has it
      V += D.payload.mass_kg * D.gravity_W_mps2.dot(m.pose.p_WP_W + R * D.payload.com_B_m);
    V -= mass * D.gravity_W_mps2.dot(m.pose.p_WP_W + R * h / mass);
    return T + V;
  };
  const double hs = 1e-5;
  for (int trial = 0; trial < 8; ++trial) {
    const double t = 0.61 * trial + 0.1;
    const test::Motion m = test::MotionAt(D.home, t, 2.0);
    RegressorRow Y;
    Vector9d q, qd, qdd;
    REQUIRE(reg.EvaluateAtPose(m.pose, m.twist, m.twist_rate, &Y, &q, &qd, &qdd));
    const double power = m.twist.dot(Y * th);
    const double dEdt = (energy(test::MotionAt(D.home, t + hs, 2.0)) -
                         energy(test::MotionAt(D.home, t - hs, 2.0))) /
                        (2 * hs);
    INFO("trial " << trial << " power " << power << " dE/dt " << dEdt);
    CHECK(power == Approx(dEdt).epsilon(1e-6).margin(1e-6));
  }
}

TEST_CASE("regressor: Evaluate from (q, q_dot, q_ddot) equals EvaluateAtPose", "[regressor]") {
  const auto& D = test::Rapr9();
  fit::DynamicsRegressor reg(D, 0.02);
  for (int trial = 0; trial < 5; ++trial) {
    const test::Motion m = test::MotionAt(D.home, 1.3 * trial, 1.5);
    RegressorRow Y1, Y2;
    Vector9d q, qd, qdd;
    REQUIRE(reg.EvaluateAtPose(m.pose, m.twist, m.twist_rate, &Y1, &q, &qd, &qdd));
    REQUIRE(reg.Evaluate(q, qd, qdd, &Y2));
    CHECK((Y1 - Y2).norm() < 1e-8 * Y1.norm());
  }
  Vector9d bad = Vector9d::Zero();
  bad[3] = std::nan("");
  RegressorRow Y;
  CHECK_FALSE(reg.Evaluate(bad, Vector9d::Zero(), Vector9d::Zero(), &Y));
}

TEST_CASE("theta of the as-built file goes back into a robot file and out again", "[regressor]") {
  const auto& nominal = test::Rapr9();
  const Eigen::VectorXd th = fit::DynamicsParametersOf(AsBuilt());
  std::vector<std::string> warnings;
  const auto d = fit::DescriptionFromParameters(nominal, th, &warnings);
  CHECK(warnings.empty());
  REQUIRE(d.payload.present);
  CHECK(d.payload.mass_kg == Approx(0.3));
  CHECK(d.payload.com_B_m.isApprox(AsBuilt().payload.com_B_m, 1e-12));
  const Eigen::VectorXd back = fit::DynamicsParametersOf(d);
  CHECK((back - th).norm() < 1e-12 * th.norm());
  // The written file loads and gives the same theta.
  const auto e = robot::ParseRobotDescription(robot::WriteRobotDescription(d), "written");
  CHECK((fit::DynamicsParametersOf(e) - th).norm() < 1e-12 * th.norm());
  // A non-physical theta keeps the nominal values and says so.
  Eigen::VectorXd bad = th;
  bad[fit::kDistalM0 + 2] = -1;
  warnings.clear();
  const auto f = fit::DescriptionFromParameters(nominal, bad, &warnings);
  CHECK(f.links.distal_link_inertia_perp_com_kgm2 ==
        nominal.links.distal_link_inertia_perp_com_kgm2);
  REQUIRE(warnings.size() == 1);
  CHECK_THAT(warnings[0], Catch::Contains("distal link"));
}
