//
// Regression: WorkspaceAnalyzer::Check() accepted poses (in_workspace = true) at which a leg's IK
// solution is in the other assembly mode (sign det J_li != fk_assembly_mode_sign_unitless). The FK
// of eqs. (2)-(3), which uses the file's assembly mode, then returns a different pose (several cm,
// tens of degrees away), so Controller::StepFromJoints would estimate a wrong pose there.
#include <catch2/catch.hpp>

#include <random>

#include "plugin/robot/kinematics.h"
#include "plugin/robot/workspace.h"
#include "tests/common/robot_test_util.h"

using namespace rapr::robot;
using rapr::test::Rapr9;

namespace {
Vector3d DetJl(const RobotKinematics& kin, const Pose& x, const Vector9d& q) {
  KinematicState st;
  kin.Evaluate(x, q, &st);
  return Vector3d(st.legs[0].Jl.determinant(), st.legs[1].Jl.determinant(),
                  st.legs[2].Jl.determinant());
}
}  // namespace

TEST_CASE("every pose the workspace analyzer accepts is in the built assembly mode and round-trips",
          "[kinematics][workspace]") {
  RobotKinematics kin(Rapr9());
  WorkspaceAnalyzer wa(kin);
  std::mt19937 rng(101);
  int accepted = 0, other_mode = 0;
  for (int n = 0; n < 400; ++n) {
    Pose x = rapr::test::RandomPoseNear(kin.description().home, rng, 1.6, 1.4, 0.12);
    Vector9d q;
    if (kin.InverseKinematics(x, &q) != IkStatus::kOk) continue;
    const bool mode_ok = rapr::test::InBuiltAssemblyMode(kin, x, q);
    other_mode += !mode_ok;
    if (!wa.Check(x).in_workspace) continue;
    ++accepted;
    INFO("sample " << n << " p = " << x.p_WP_W.transpose()
                   << " q_wxyz = " << x.quaternion_wxyz().transpose()
                   << " det J_l = " << DetJl(kin, x, q).transpose());
    CHECK(mode_ok);
    Pose y;
    REQUIRE(kin.ForwardKinematics(q, &y));
    CHECK((y.p_WP_W - x.p_WP_W).norm() <= 1e-9);
    CHECK(rapr::test::RotationDistance(x.R_WB, y.R_WB) <= 1e-9);
  }
  INFO(accepted << " poses accepted, " << other_mode << " IK solutions in the other assembly mode");
  CHECK(accepted >= 50);
}

TEST_CASE("regression: an accepted pose with leg 2 in the other assembly mode", "[workspace]") {
  RobotKinematics kin(Rapr9());
  WorkspaceAnalyzer wa(kin);
  const Pose x = Pose::FromQuaternion(Vector3d(0.0071921, -0.0962181, 0.584295),
                                      Eigen::Vector4d(0.829452, 0.267455, 0.221475, 0.437522));
  Vector9d q;
  REQUIRE(kin.InverseKinematics(x, &q) == IkStatus::kOk);
  const Vector3d det = DetJl(kin, x, q);
  INFO("det J_l per leg = " << det.transpose());
  CHECK(det[1] < 0);  // leg 2 (index 1) beyond its leg singularity; fk_assembly_mode_sign = +1
  Pose y;
  REQUIRE(kin.ForwardKinematics(q, &y));
  const double dp = (y.p_WP_W - x.p_WP_W).norm();
  INFO("FK(IK(x)) is " << dp << " m away");
  // Expected: either the analyzer rejects the pose, or FK reproduces it.
  CHECK((!wa.Check(x).in_workspace || dp <= 1e-9));
}
