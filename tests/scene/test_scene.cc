// The generated MuJoCo scene: committed file == generator, MuJoCo 2.2 loads it assembled, MuJoCo's
// platform pose == the model's FK, closures stay stiff under a 2g motion, bad MJCF gives an error.
#include <catch2/catch.hpp>

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "plugin/control/torque_distribution.h"
#include "plugin/robot/dynamics.h"
#include "plugin/robot/kinematics.h"
#include "plugin/robot/robot_description.h"
#include "plugin/scene/mjcf_io.h"
#include "plugin/scene/motion_study.h"
#include "plugin/scene/scene_generator.h"

namespace {

using namespace rapr;
using robot::Matrix96d;
using robot::Pose;
using robot::Vector3d;
using robot::Vector6d;
using robot::Vector9d;

const std::string kSource = RAPR_SOURCE_DIR_STR;
const std::string kRobotFile = kSource + "/scenes/robot/rapr9.yaml";
const std::string kSceneFile = kSource + "/scenes/rapr9.xml";
const char* kJointNames[9] = {"q11", "q12", "q13", "q21", "q22", "q23", "q31", "q32", "q33"};

std::string ReadFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

const robot::RobotDescription& Desc() {
  static const robot::RobotDescription d = robot::LoadRobotDescription(kRobotFile);
  return d;
}

int FirstDifferentLine(const std::string& a, const std::string& b) {
  std::istringstream sa(a), sb(b);
  std::string la, lb;
  for (int line = 1;; ++line) {
    bool ga = static_cast<bool>(std::getline(sa, la)), gb = static_cast<bool>(std::getline(sb, lb));
    if (!ga && !gb) return 0;
    if (ga != gb || la != lb) return line;
  }
}

// Owns a model and its data.
struct Sim {
  mjModel* m = nullptr;
  mjData* d = nullptr;
  int qadr[9], dadr[9];
  int platform = -1;
  explicit Sim(const std::string& xml) {
    std::string err;
    m = scene::LoadMjcfString(xml, "scene", &err);
    INFO(err);
    REQUIRE(m != nullptr);
    d = mj_makeData(m);
    for (int k = 0; k < 9; ++k) {
      int j = mj_name2id(m, mjOBJ_JOINT, kJointNames[k]);
      REQUIRE(j >= 0);
      qadr[k] = m->jnt_qposadr[j];
      dadr[k] = m->jnt_dofadr[j];
    }
    platform = mj_name2id(m, mjOBJ_BODY, "platform");
    REQUIRE(platform >= 0);
  }
  ~Sim() {
    mj_deleteData(d);
    mj_deleteModel(m);
  }
  Vector9d q() const {
    Vector9d v;
    for (int k = 0; k < 9; ++k) v[k] = d->qpos[qadr[k]];
    return v;
  }
  Vector9d qdot() const {
    Vector9d v;
    for (int k = 0; k < 9; ++k) v[k] = d->qvel[dadr[k]];
    return v;
  }
  Pose platform_pose() const {
    Pose p;
    p.p_WP_W = Vector3d(d->xpos[3 * platform], d->xpos[3 * platform + 1], d->xpos[3 * platform + 2]);
    const mjtNum* q = d->xquat + 4 * platform;
    p.R_WB = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
    return p;
  }
};

// Position (m) and rotation (rad) distance between two poses.
std::pair<double, double> PoseError(const Pose& a, const Pose& b) {
  double dp = (a.p_WP_W - b.p_WP_W).norm();
  double dr = Eigen::AngleAxisd(a.R_WB.transpose() * b.R_WB).angle();
  return {dp, dr};
}

// FK of MuJoCo's nine hinge angles vs MuJoCo's platform pose.
std::pair<double, double> FkError(const robot::RobotKinematics& kin, const Sim& s) {
  Pose fk;
  REQUIRE(kin.ForwardKinematics(s.q(), &fk));
  return PoseError(fk, s.platform_pose());
}

// A desired platform state.
struct Desired {
  Pose pose;
  Vector6d twist = Vector6d::Zero();   // [v; w], base frame
  Vector6d accel = Vector6d::Zero();
};

// Quintic 0 -> 1 over T: s, s', s''.
void Quintic(double t, double T, double* s, double* sd, double* sdd) {
  double x = std::min(std::max(t / T, 0.0), 1.0);
  *s = x * x * x * (10 - 15 * x + 6 * x * x);
  *sd = (t < 0 || t > T) ? 0 : 30 * x * x * (1 - x) * (1 - x) / T;
  *sdd = (t < 0 || t > T) ? 0 : 60 * x * (1 - x) * (1 - 2 * x) / (T * T);
}

// Computed-torque feed-forward of the model (tau = T (M a + C t + g), eq. 18 with W = I) plus a stiff
// joint-space PD about the model's IK of the desired pose. Returns false when the IK fails.
struct Tracker {
  robot::RobotKinematics kin{Desc()};
  robot::RobotDynamics dyn{Desc()};
  control::TorqueDistribution dist;
  double kp_Nm_per_rad = 3000, kd_Nms_per_rad = 12;
  bool Apply(const Desired& des, Sim* s) {
    Vector9d qd;
    if (kin.InverseKinematics(des.pose, &qd) != robot::IkStatus::kOk) return false;
    robot::KinematicState st;
    kin.Evaluate(des.pose, qd, &st);
    if (!st.valid) return false;
    Matrix96d Jdot;
    kin.JacobianDerivative(st, des.twist, &Jdot);
    robot::DynamicsTerms terms;
    dyn.Compute(st, des.twist, Jdot, robot::DynamicsOptions{}, &terms);
    Vector6d u = terms.M * des.accel + terms.C * des.twist + terms.g;
    Vector9d tau_ff;
    if (!dist.Distribute(st.J, u, Vector9d::Zero(), &tau_ff)) return false;
    Vector9d qdot_d = st.J * des.twist;
    Vector9d tau = tau_ff + kp_Nm_per_rad * (qd - s->q()) + kd_Nms_per_rad * (qdot_d - s->qdot());
    for (int k = 0; k < 9; ++k) s->d->ctrl[k] = tau[k];
    return true;
  }
};

Pose Offset(const Pose& home, const Vector3d& dp, const Vector3d& axis, double angle) {
  Pose p;
  p.p_WP_W = home.p_WP_W + dp;
  p.R_WB = (angle == 0 ? Eigen::Matrix3d::Identity()
                       : Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix()) *
           home.R_WB;
  return p;
}

// Smooth (quintic) motion from a to b over T, the rotation about a fixed axis.
Desired Interpolate(const Pose& a, const Pose& b, double t, double T) {
  double s, sd, sdd;
  Quintic(t, T, &s, &sd, &sdd);
  Eigen::AngleAxisd aa(b.R_WB * a.R_WB.transpose());
  Desired des;
  Vector3d dp = b.p_WP_W - a.p_WP_W;
  des.pose.p_WP_W = a.p_WP_W + s * dp;
  des.pose.R_WB = Eigen::AngleAxisd(s * aa.angle(), aa.axis()).toRotationMatrix() * a.R_WB;
  des.twist << sd * dp, sd * aa.angle() * aa.axis();
  des.accel << sdd * dp, sdd * aa.angle() * aa.axis();
  return des;
}

}  // namespace

TEST_CASE("the committed scene equals the generator's output", "[scene]") {
  const std::string xml = scene::GenerateMjcf(Desc(), scene::SceneOptions{});
  const std::string committed = ReadFile(kSceneFile);
  INFO("scenes/rapr9.xml differs from the generator at line " << FirstDifferentLine(committed, xml)
       << "; regenerate with `rapr scene`");
  CHECK(committed == xml);
  // Deterministic, and sensitive to the robot file (the check above can fail).
  CHECK(scene::GenerateMjcf(Desc(), scene::SceneOptions{}) == xml);
  robot::RobotDescription other = Desc();
  other.links.rod_mass_kg[1] *= 1.5;
  CHECK(scene::GenerateMjcf(other, scene::SceneOptions{}) != xml);
}

TEST_CASE("the scene loads in MuJoCo assembled at home with the contract's names and values", "[scene]") {
  const auto& D = Desc();
  Sim s(scene::GenerateMjcf(D, scene::SceneOptions{}));
  const mjModel* m = s.m;
  CHECK(m->opt.timestep == Approx(0.0005));
  CHECK(m->opt.solver == mjSOL_NEWTON);
  CHECK(m->opt.jacobian == mjJAC_SPARSE);
  CHECK(m->nu == 9);
  CHECK(m->neq == 8);  // ball mount: leg 1's S is the platform's ball joint
  CHECK(m->nv == 30);
  CHECK(mj_name2id(m, mjOBJ_JOINT, "platform_ball") >= 0);
  CHECK(mj_name2id(m, mjOBJ_JOINT, "platform_free") < 0);
  robot::RobotKinematics kin(D);
  Vector9d q_home;
  REQUIRE(kin.InverseKinematics(D.home, &q_home) == robot::IkStatus::kOk);
  for (int k = 0; k < 9; ++k) {
    const auto& J = D.legs[k / 3].joints[k % 3];
    int j = mj_name2id(m, mjOBJ_JOINT, kJointNames[k]);
    INFO(kJointNames[k]);
    CHECK(m->jnt_type[j] == mjJNT_HINGE);
    CHECK(m->jnt_limited[j] == 1);
    CHECK(m->jnt_range[2 * j] == Approx(J.limit_lower_rad).margin(1e-12));
    CHECK(m->jnt_range[2 * j + 1] == Approx(J.limit_upper_rad).margin(1e-12));
    CHECK(m->qpos0[m->jnt_qposadr[j]] == Approx(q_home[k]).margin(1e-11));  // ref: qpos == q
    int dof = m->jnt_dofadr[j];
    CHECK(m->dof_armature[dof] == Approx(D.actuation.joint_side_inertia_kgm2));
    CHECK(m->dof_damping[dof] == Approx(D.friction.viscous_Nms_per_rad));
    CHECK(m->dof_frictionloss[dof] == Approx(D.friction.coulomb_Nm));
    // Actuator k drives joint k, gear 1, +- peak torque.
    CHECK(std::string(mj_id2name(m, mjOBJ_ACTUATOR, k)) == std::string("m_") + kJointNames[k]);
    CHECK(m->actuator_trntype[k] == mjTRN_JOINT);
    CHECK(m->actuator_trnid[2 * k] == j);
    CHECK(m->actuator_gear[6 * k] == 1.0);
    CHECK(m->actuator_ctrllimited[k] == 1);
    CHECK(m->actuator_ctrlrange[2 * k + 1] == Approx(D.actuation.joint_peak_torque_Nm));
    CHECK(m->actuator_ctrlrange[2 * k] == Approx(-D.actuation.joint_peak_torque_Nm));
  }
  // The nine actuated hinges are the only damped / frictional ones.
  int damped = 0;
  for (int v = 0; v < m->nv; ++v) damped += m->dof_damping[v] > 0 || m->dof_frictionloss[v] > 0;
  CHECK(damped == 9);
  for (const char* b : {"platform", "handle", "leg1_distal", "leg2_rod2", "leg3_rod3", "leg1_crank1"})
    CHECK(mj_name2id(m, mjOBJ_BODY, b) >= 0);
  for (const char* site : {"platform_com", "handle_ft"}) CHECK(mj_name2id(m, mjOBJ_SITE, site) >= 0);
  for (const char* cam : {"overview", "top"}) CHECK(mj_name2id(m, mjOBJ_CAMERA, cam) >= 0);
  // No in-step F/T sensors since issue 13 (the plant computes their reading: LeafSiteForceTorque).
  CHECK(m->nsensor == 0);
  int period = mj_name2id(m, mjOBJ_NUMERIC, "rapr_period_us");
  REQUIRE(period >= 0);
  CHECK(m->numeric_data[m->numeric_adr[period]] == 500);
  int sub = mj_name2id(m, mjOBJ_NUMERIC, "rapr_substeps");
  REQUIRE(sub >= 0);
  CHECK(m->numeric_data[m->numeric_adr[sub]] == 1);
  int qh = mj_name2id(m, mjOBJ_NUMERIC, "rapr_q_home");
  REQUIRE(qh >= 0);
  REQUIRE(m->numeric_size[qh] == 9);
  for (int k = 0; k < 9; ++k) CHECK(m->numeric_data[m->numeric_adr[qh] + k] == Approx(q_home[k]));
  int rf = mj_name2id(m, mjOBJ_TEXT, "rapr_robot_file");
  REQUIRE(rf >= 0);
  CHECK(std::string(m->text_data + m->text_adr[rf]) == "robot/rapr9.yaml");
  // Platform + handle carry exactly the YAML's platform mass; the links' masses are the YAML's.
  int platform = mj_name2id(m, mjOBJ_BODY, "platform");
  CHECK(m->body_subtreemass[platform] == Approx(D.platform.mass_kg).epsilon(1e-12));
  double links = 0;
  for (int k = 0; k < 3; ++k) links += D.links.crank_mass_kg[k];
  links += D.links.distal_link_mass_kg + D.links.rod_mass_kg[0] + D.links.rod_mass_kg[1];
  CHECK(m->body_subtreemass[0] == Approx(D.platform.mass_kg + 3 * links).epsilon(1e-12));
  // No contacts anywhere.
  for (int g = 0; g < m->ngeom; ++g) CHECK((m->geom_contype[g] | m->geom_conaffinity[g]) == 0);

  // At qpos0 the closures hold (anchor distances and MuJoCo's own equality residuals).
  mj_forward(s.m, s.d);
  CHECK(scene::MaxConnectViolation_m(s.m, s.d) < 1e-9);
  double efc_max = 0;
  int eq_rows = 0;
  for (int r = 0; r < s.d->nefc; ++r)
    if (s.d->efc_type[r] == mjCNSTR_EQUALITY) {
      efc_max = std::max(efc_max, std::abs(s.d->efc_pos[r]));
      ++eq_rows;
    }
  CHECK(eq_rows == 24);
  CHECK(efc_max < 1e-9);
  // And the platform sits at the home pose, which the model's FK of qpos0 reproduces.
  auto [dp, dr] = PoseError(s.platform_pose(), D.home);
  CHECK(dp < 1e-9);
  CHECK(dr < 1e-9);
  auto [fp, fr] = FkError(kin, s);
  CHECK(fp < 1e-9);
  CHECK(fr < 1e-9);
}

TEST_CASE("MuJoCo's platform pose equals the model's FK of the nine joint angles", "[scene]") {
  const auto& D = Desc();
  Sim s(scene::GenerateMjcf(D, scene::SceneOptions{}));
  Tracker tr;
  const Pose home = D.home;
  const std::vector<Pose> targets = {
      Offset(home, Vector3d(0.05, 0.03, 0.03), Vector3d::UnitZ(), 0),
      Offset(home, Vector3d(0, 0, 0), Vector3d::UnitX(), 25 * M_PI / 180),
      Offset(home, Vector3d(-0.04, 0.02, -0.05), Vector3d(1, 1, 0), 20 * M_PI / 180),
      Offset(home, Vector3d(0, 0, 0.02), Vector3d::UnitZ(), 40 * M_PI / 180),
      home,
  };
  double max_dp = 0, max_dr = 0, max_closure = 0, final_target_dp = 0;
  Pose from = home;
  mj_forward(s.m, s.d);
  for (const Pose& to : targets) {
    const double T = 0.6, hold = 0.3;
    for (double t = 0; t < T + hold; t += s.m->opt.timestep) {
      REQUIRE(tr.Apply(Interpolate(from, to, t, T), &s));
      mj_step(s.m, s.d);
      mj_kinematics(s.m, s.d);  // mj_step leaves xpos at the pre-integration qpos
      auto [dp, dr] = FkError(tr.kin, s);
      max_dp = std::max(max_dp, dp);
      max_dr = std::max(max_dr, dr);
      max_closure = std::max(max_closure, scene::MaxConnectViolation_m(s.m, s.d));
    }
    // The robot really went there (the comparison is not made at home only).
    final_target_dp = std::max(final_target_dp, PoseError(s.platform_pose(), to).first);
    from = to;
  }
  std::printf("[scene] FK vs MuJoCo over 5 poses: max %.4g mm, %.4g mrad; closure max %.4g mm; "
              "pose reached within %.3g mm\n",
              max_dp * 1e3, max_dr * 1e3, max_closure * 1e3, final_target_dp * 1e3);
  CHECK(final_target_dp < 2e-3);
  CHECK(max_dp < 1e-4);
  CHECK(max_dr < 1e-3);
}

using MotionResult = scene::MotionStudyResult;
MotionResult Run2gMotion(Sim& s) { return scene::Run2gMotion(Desc(), s.m, s.d); }

TEST_CASE("closure violation stays below 2 um during a 2g motion at dt = 0.5 ms", "[scene]") {
  Sim s(scene::GenerateMjcf(Desc(), scene::SceneOptions{}));
  REQUIRE(s.m->opt.timestep == Approx(0.0005));
  MotionResult r = Run2gMotion(s);
  std::printf("[scene] 2g motion: commanded peak %.3g g, measured peak %.3g g (5 ms mean), peak |tau| "
              "%.3g Nm, closure max %.4g mm, FK vs MuJoCo max %.4g mm / %.4g mrad, mj_step %.1f us\n",
              r.peak_acc_cmd_mps2 / 9.81, r.peak_acc_mps2 / 9.81, r.peak_tau_Nm, r.max_closure_m * 1e3,
              r.max_fk_dp_m * 1e3, r.max_fk_dr_rad * 1e3, r.step_us);
  REQUIRE(r.ok);
  CHECK(r.peak_acc_cmd_mps2 >= 2 * 9.81);
  CHECK(r.peak_acc_mps2 >= 2 * 9.81);   // the plant really moved at 2g
  CHECK(r.max_closure_m < 2e-6);  // issue 13: closures <= 2 um at 2 g
  CHECK(r.max_fk_dp_m < 1e-4);
  CHECK(r.max_fk_dr_rad < 1e-3);
}

// Not run by ctest (hidden tag): the solver study behind the scene's settings, reported in
// plugin/scene/README.md. Run with `test_scene "[study]"`.
TEST_CASE("solver study: closure violation and mj_step cost under the 2g motion", "[.][study]") {
  struct Variant {
    const char* name;
    double timeconst, dampratio;
    std::array<double, 5> solimp;
    int solver, jacobian;
    double tolerance = 1e-10;
    double timestep = 0.0005;
  };
  const std::vector<Variant> variants = {
      {"MuJoCo defaults (0.02 1 / 0.9 0.95 0.001), Newton, sparse", 0.02, 1, {0.9, 0.95, 0.001, 0.5, 2}, mjSOL_NEWTON, mjJAC_SPARSE},
      {"solref 0.005 1, solimp 0.99 0.999, Newton, sparse", 0.005, 1, {0.99, 0.999, 0.001, 0.5, 2}, mjSOL_NEWTON, mjJAC_SPARSE},
      {"chosen: solref 0.001 1, solimp 0.99 0.999, Newton, sparse", 0.001, 1, {0.99, 0.999, 0.001, 0.5, 2}, mjSOL_NEWTON, mjJAC_SPARSE},
      {"chosen but tolerance 1e-8", 0.001, 1, {0.99, 0.999, 0.001, 0.5, 2}, mjSOL_NEWTON, mjJAC_SPARSE, 1e-8},
      {"solref 0.001 1, solimp 0.99 0.999, Newton, dense", 0.001, 1, {0.99, 0.999, 0.001, 0.5, 2}, mjSOL_NEWTON, mjJAC_DENSE},
      {"solref 0.001 1, solimp 0.99 0.999, CG, sparse", 0.001, 1, {0.99, 0.999, 0.001, 0.5, 2}, mjSOL_CG, mjJAC_SPARSE},
      {"solref 0.001 1, solimp 0.99 0.999, PGS, dense", 0.001, 1, {0.99, 0.999, 0.001, 0.5, 2}, mjSOL_PGS, mjJAC_DENSE},
      // refsafe: at dt = 1 ms MuJoCo raises timeconst to 2 dt, so these two rows should be identical.
      {"dt 1 ms, solref 0.001 1 (refsafe -> 0.002)", 0.001, 1, {0.99, 0.999, 0.001, 0.5, 2}, mjSOL_NEWTON, mjJAC_SPARSE, 1e-10, 0.001},
      {"dt 1 ms, solref 0.002 1", 0.002, 1, {0.99, 0.999, 0.001, 0.5, 2}, mjSOL_NEWTON, mjJAC_SPARSE, 1e-10, 0.001},
  };
  for (const Variant& v : variants) {
    scene::SceneOptions o;
    o.closure_timeconst_s = v.timeconst;
    o.closure_dampratio = v.dampratio;
    o.closure_solimp = v.solimp;
    o.timestep_s = v.timestep;
    Sim s(scene::GenerateMjcf(Desc(), o));
    s.m->opt.solver = v.solver;
    s.m->opt.jacobian = v.jacobian;
    s.m->opt.tolerance = v.tolerance;
    MotionResult best;
    for (int rep = 0; rep < 3; ++rep) {  // the machine is shared: keep the fastest of three runs
      MotionResult r = Run2gMotion(s);
      if (rep == 0 || r.step_us < best.step_us) best = r;
    }
    std::printf("[study] %-60s closure max %8.4f mm  FK %8.4f mm %7.4f mrad  mj_step %6.1f us  %4.1f iter  %s\n", v.name,
                best.max_closure_m * 1e3, best.max_fk_dp_m * 1e3, best.max_fk_dr_rad * 1e3, best.step_us,
                best.mean_solver_iter, best.ok ? "" : "(FAILED: NaN or IK failure)");
  }
  SUCCEED();
}

TEST_CASE("ball-mounted and freejoint platforms: same forced dynamics, both assembled", "[scene]") {
  // The formulation before issue 13 stays selectable and loads assembled (9 connects, nv 33).
  scene::SceneOptions free_opt;
  free_opt.platform_mount = scene::PlatformMount::kFreeJoint;
  Sim a(scene::GenerateMjcf(Desc(), free_opt));
  Sim b(scene::GenerateMjcf(Desc(), scene::SceneOptions{}));
  CHECK(a.m->nv == 33);
  CHECK(a.m->neq == 9);
  CHECK(mj_name2id(a.m, mjOBJ_JOINT, "platform_free") >= 0);
  CHECK(b.m->nv == 30);
  mj_forward(a.m, a.d);
  mj_forward(b.m, b.d);
  CHECK(scene::MaxConnectViolation_m(a.m, a.d) < 1e-9);
  auto [p0, r0] = PoseError(a.platform_pose(), b.platform_pose());
  CHECK(p0 < 1e-9);
  CHECK(r0 < 1e-9);
  // The torques of a tracked motion on the freejoint scene, replayed open loop on the ball scene:
  // the platforms follow the same path (the two differ only in how the S_1 closure is enforced).
  Tracker tr;
  const Pose home = Desc().home;
  const Pose to = Offset(home, Vector3d(0.03, -0.02, 0.02), Vector3d(1, 0, 1), 10 * M_PI / 180);
  double max_dp = 0, max_dr = 0, max_dq = 0, travel = 0;
  for (double t = 0; t < 0.4; t += a.m->opt.timestep) {
    REQUIRE(tr.Apply(Interpolate(home, to, t, 0.3), &a));
    for (int k = 0; k < 9; ++k) b.d->ctrl[k] = a.d->ctrl[k];
    mj_step(a.m, a.d);
    mj_step(b.m, b.d);
    mj_kinematics(a.m, a.d);
    mj_kinematics(b.m, b.d);
    auto [dp, dr] = PoseError(a.platform_pose(), b.platform_pose());
    max_dp = std::max(max_dp, dp);
    max_dr = std::max(max_dr, dr);
    max_dq = std::max(max_dq, (a.q() - b.q()).cwiseAbs().maxCoeff());
    travel = std::max(travel, (a.platform_pose().p_WP_W - home.p_WP_W).norm());
  }
  std::printf("[scene] freejoint vs ball mount, same torques open loop over 0.4 s: platform %.4g um "
              "/ %.4g urad apart, joints %.4g urad (travel %.3g mm)\n",
              max_dp * 1e6, max_dr * 1e6, max_dq * 1e6, travel * 1e3);
  CHECK(travel > 0.03);  // it moved
  CHECK(max_dp < 20e-6);
  CHECK(max_dr < 200e-6);
}

TEST_CASE("the handle's F/T and the platform's cacc computed after the step equal MuJoCo's sensors",
          "[scene]") {
  // The same scene with MuJoCo's <force>/<torque> sensors (mj_step then runs mj_rnePostConstraint
  // over all bodies): the chain-only computation must give what the sensors read, under a tracked
  // motion with an operator force and torque on the handle. Also on the freejoint formulation.
  for (const auto mount :
       {scene::PlatformMount::kBallOnLeg1Distal, scene::PlatformMount::kFreeJoint}) {
    scene::SceneOptions o;
    o.platform_mount = mount;
    o.handle_ft_sensors = true;
    Sim s(scene::GenerateMjcf(Desc(), o));
    const int site = mj_name2id(s.m, mjOBJ_SITE, "handle_ft");
    const int fs = mj_name2id(s.m, mjOBJ_SENSOR, "handle_force");
    const int ts = mj_name2id(s.m, mjOBJ_SENSOR, "handle_torque");
    const int handle = mj_name2id(s.m, mjOBJ_BODY, "handle");
    REQUIRE(site >= 0);
    REQUIRE(fs >= 0);
    REQUIRE(ts >= 0);
    REQUIRE(handle >= 0);
    // A parent body is refused (its interaction force would need its subtree).
    mjtNum f[3], t[3];
    CHECK_FALSE(
        scene::LeafSiteForceTorque(s.m, s.d, mj_name2id(s.m, mjOBJ_SITE, "platform_com"), f, t));
    CHECK_FALSE(scene::LeafSiteForceTorque(s.m, s.d, -1, f, t));
    CHECK_FALSE(scene::ChainAcceleration(s.m, s.d, s.m->nbody));
    Tracker tr;
    const Pose home = Desc().home;
    const Pose to = Offset(home, Vector3d(0.03, -0.02, 0.02), Vector3d(1, 0, 1), 10 * M_PI / 180);
    double worst_ft = 0, peak_ft = 0, worst_acc = 0, peak_acc = 0;
    std::vector<mjtNum> cacc(6 * s.m->nbody);
    for (double time = 0; time < 0.2; time += s.m->opt.timestep) {
      REQUIRE(tr.Apply(Interpolate(home, to, time, 0.15), &s));
      mjtNum* xfrc = s.d->xfrc_applied + 6 * handle;
      for (int k = 0; k < 6; ++k) xfrc[k] = (k < 3 ? 4.0 : 0.3) * std::sin(40 * time + k);
      std::vector<mjtNum> qvel_step(s.d->qvel, s.d->qvel + s.m->nv);
      mj_step(s.m, s.d);
      std::copy(s.d->cacc, s.d->cacc + 6 * s.m->nbody, cacc.begin());
      std::fill(s.d->cacc, s.d->cacc + 6 * s.m->nbody, 0.0);  // nothing left from mj_step
      REQUIRE(scene::ChainAcceleration(s.m, s.d, handle, qvel_step.data()));
      REQUIRE(scene::LeafSiteForceTorque(s.m, s.d, site, f, t));
      for (int k = 0; k < 3; ++k) {
        const mjtNum* sf = s.d->sensordata + s.m->sensor_adr[fs];
        const mjtNum* st = s.d->sensordata + s.m->sensor_adr[ts];
        worst_ft = std::max({worst_ft, std::abs(f[k] - sf[k]), std::abs(t[k] - st[k])});
        peak_ft = std::max({peak_ft, std::abs(sf[k]), std::abs(st[k])});
      }
      for (int k = 0; k < 6; ++k) {
        const mjtNum a = cacc[6 * s.platform + k];
        worst_acc = std::max(worst_acc, std::abs(s.d->cacc[6 * s.platform + k] - a));
        peak_acc = std::max(peak_acc, std::abs(a));
      }
    }
    std::printf(
        "[scene] %s: post-step F/T vs MuJoCo's sensors max |diff| %.3g (peak %.3g); "
        "platform cacc %.3g (peak %.3g)\n",
        scene::ToString(mount), worst_ft, peak_ft, worst_acc, peak_acc);
    CHECK(peak_ft > 1);  // the operator force and the motion loaded the handle
    CHECK(peak_acc > 1);
    CHECK(worst_ft <= 1e-12 * peak_ft);
    CHECK(worst_acc <= 1e-12 * peak_acc);
  }
}

TEST_CASE("the model's holding torques hold MuJoCo's robot still at home (masses and COMs agree)", "[scene]") {
  const auto& D = Desc();
  Sim s(scene::GenerateMjcf(D, scene::SceneOptions{}));
  for (int v = 0; v < s.m->nv; ++v) s.m->dof_frictionloss[v] = 0;  // statics without stiction
  robot::RobotKinematics kin(D);
  robot::RobotDynamics dyn(D);
  Vector9d q;
  REQUIRE(kin.InverseKinematics(D.home, &q) == robot::IkStatus::kOk);
  robot::KinematicState st;
  kin.Evaluate(D.home, q, &st);
  Matrix96d Jdot = Matrix96d::Zero();
  robot::DynamicsTerms terms;
  dyn.Compute(st, Vector6d::Zero(), Jdot, robot::DynamicsOptions{}, &terms);
  Vector9d tau;
  control::TorqueDistribution dist;
  REQUIRE(dist.Distribute(st.J, terms.g, Vector9d::Zero(), &tau));
  CHECK(tau[0] == Approx(0.561418816).epsilon(1e-6));   // scenes/robot/README.md check values
  CHECK(tau[1] == Approx(0.667311237).epsilon(1e-6));
  CHECK(tau[2] == Approx(0.649061171).epsilon(1e-6));
  // The closures are soft (impedance 0.99 at zero violation), so MuJoCo's instantaneous qacc is not
  // exactly zero even under exact torques; hold for 0.3 s and measure the drift instead, with and
  // without the links' weight in the model's torques.
  auto hold = [&](const Vector9d& t, double* force_z) {
    mj_resetData(s.m, s.d);
    for (int k = 0; k < 9; ++k) s.d->ctrl[k] = t[k];
    for (int n = 0; n < 600; ++n) mj_step(s.m, s.d);
    mj_forward(s.m, s.d);
    const int site = mj_name2id(s.m, mjOBJ_SITE, "handle_ft");
    mjtNum f[3], torque[3];
    REQUIRE(scene::ChainAcceleration(s.m, s.d, s.m->site_bodyid[site]));
    REQUIRE(scene::LeafSiteForceTorque(s.m, s.d, site, f, torque));
    if (force_z) *force_z = f[2];
    return PoseError(s.platform_pose(), D.home);
  };
  double fz = 0;
  auto [dp, dr] = hold(tau, &fz);
  robot::DynamicsOptions no_links;
  no_links.include_link_gravity = false;
  dyn.Compute(st, Vector6d::Zero(), Jdot, no_links, &terms);
  Vector9d tau_platform_only;
  REQUIRE(dist.Distribute(st.J, terms.g, Vector9d::Zero(), &tau_platform_only));
  auto [dp0, dr0] = hold(tau_platform_only, nullptr);
  std::printf("[scene] held 0.3 s by the model's tau (no friction): drift %.4g mm %.4g mrad; without "
              "the links in g: %.4g mm\n", dp * 1e3, dr * 1e3, dp0 * 1e3);
  CHECK(dp < 0.1e-3);
  CHECK(dr < 1e-3);
  CHECK(dp0 > 10 * dp);
  // The handle's F/T sensor (site frame = base frame at home) carries the handle's weight.
  CHECK(fz == Approx(scene::SceneOptions{}.handle_mass_kg * 9.81).epsilon(0.01));
}

TEST_CASE("bad MJCF gives a clear MuJoCo load error and no crash", "[scene]") {
  const std::string xml = scene::GenerateMjcf(Desc(), scene::SceneOptions{});
  std::string err;
  // Truncated in the middle of the worldbody.
  CHECK(scene::LoadMjcfString(xml.substr(0, xml.size() / 2), "truncated.xml", &err) == nullptr);
  CHECK(err.find("truncated.xml") == 0);
  CHECK(err.size() > std::string("truncated.xml: ").size());
  // A truncated file on disk.
  const std::string path = "test_scene_truncated.xml";
  {
    std::ofstream f(path, std::ios::binary);
    f << xml.substr(0, xml.size() / 3);
  }
  err.clear();
  CHECK(scene::LoadMjcfFile(path, &err) == nullptr);
  CHECK(err.find(path) == 0);
  std::remove(path.c_str());
  // A missing file and an unknown joint in an actuator.
  err.clear();
  CHECK(scene::LoadMjcfFile("does_not_exist.xml", &err) == nullptr);
  CHECK(err.find("does_not_exist.xml") != std::string::npos);
  std::string bad = xml;
  bad.replace(bad.find("joint=\"q22\""), 11, "joint=\"qXX\"");
  err.clear();
  CHECK(scene::LoadMjcfString(bad, "bad.xml", &err) == nullptr);
  INFO(err);
  CHECK(err.find("qXX") != std::string::npos);
}

TEST_CASE("the generator rejects an unreachable home pose and bad options", "[scene]") {
  robot::RobotDescription d = Desc();
  d.home.p_WP_W.z() = 2.0;
  CHECK_THROWS_AS(scene::GenerateMjcf(d, scene::SceneOptions{}), scene::SceneError);
  scene::SceneOptions o;
  o.timestep_s = 0.0003;   // 300 us x 1 is fine
  CHECK_NOTHROW(scene::GenerateMjcf(Desc(), o));
  o.timestep_s = 0.00033333;
  CHECK_THROWS_AS(scene::GenerateMjcf(Desc(), o), scene::SceneError);
  // Two substeps of 0.25 ms still make a 500 us period, recorded for the plugin.
  o.timestep_s = 0.00025;
  o.substeps = 2;
  {
    Sim s(scene::GenerateMjcf(Desc(), o));
    CHECK(s.m->opt.timestep == Approx(0.00025));
    int period = mj_name2id(s.m, mjOBJ_NUMERIC, "rapr_period_us");
    int sub = mj_name2id(s.m, mjOBJ_NUMERIC, "rapr_substeps");
    REQUIRE(period >= 0);
    REQUIRE(sub >= 0);
    CHECK(s.m->numeric_data[s.m->numeric_adr[period]] == 500);
    CHECK(s.m->numeric_data[s.m->numeric_adr[sub]] == 2);
  }
  o = scene::SceneOptions{};
  o.substeps = 0;
  CHECK_THROWS_AS(scene::GenerateMjcf(Desc(), o), scene::SceneError);
  // A NaN in the links section is refused, not written.
  robot::RobotDescription nan_links = Desc();
  nan_links.links.rod_inertia_perp_com_kgm2[0] = std::nan("");
  CHECK_THROWS_AS(scene::GenerateMjcf(nan_links, scene::SceneOptions{}), scene::SceneError);
  o = scene::SceneOptions{};
  o.handle_mass_kg = 10;
  CHECK_THROWS_AS(scene::GenerateMjcf(Desc(), o), scene::SceneError);
}

TEST_CASE("an as-built robot file gives per-joint friction and a payload body, nominal bytes unchanged",
          "[scene]") {
  const auto D = robot::LoadRobotDescription(kSource + "/scenes/robot/asbuilt/rapr9_asbuilt.yaml");
  REQUIRE(D.payload.present);
  REQUIRE(robot::HasPerJointFriction(D));
  const std::string xml = scene::GenerateMjcf(D, scene::SceneOptions{});
  Sim s(xml);
  for (int k = 0; k < 9; ++k) {
    INFO(kJointNames[k]);
    const auto f = robot::JointFriction(D, k / 3, k % 3);
    CHECK(s.m->dof_damping[s.dadr[k]] == Approx(f.viscous_Nms_per_rad));
    CHECK(s.m->dof_frictionloss[s.dadr[k]] == Approx(f.coulomb_Nm));
    CHECK(s.m->dof_armature[s.dadr[k]] == Approx(D.actuation.joint_side_inertia_kgm2));
  }
  // The payload is a body under the platform (welded: no joint) with the file's mass, COM, inertia.
  const int pb = mj_name2id(s.m, mjOBJ_BODY, "payload");
  REQUIRE(pb >= 0);
  CHECK(s.m->body_parentid[pb] == s.platform);
  CHECK(s.m->body_jntnum[pb] == 0);
  CHECK(s.m->body_mass[pb] == Approx(D.payload.mass_kg));
  CHECK(s.m->body_pos[3 * pb] == Approx(D.payload.com_B_m.x()));
  CHECK(s.m->body_pos[3 * pb + 1] == Approx(D.payload.com_B_m.y()));
  CHECK(s.m->body_pos[3 * pb + 2] == Approx(D.payload.com_B_m.z()));
  CHECK(s.m->body_ipos[3 * pb] == Approx(0).margin(1e-12));
  const auto ev = Eigen::SelfAdjointEigenSolver<robot::Matrix3d>(D.payload.inertia_about_com_B_kgm2)
                      .eigenvalues();
  const Vector3d mj_inertia(s.m->body_inertia[3 * pb], s.m->body_inertia[3 * pb + 1],
                            s.m->body_inertia[3 * pb + 2]);
  CHECK(mj_inertia.sum() == Approx(ev.sum()));
  // The platform subtree weighs platform + payload (the handle is part of the platform's mass).
  CHECK(s.m->body_subtreemass[s.platform] == Approx(D.platform.mass_kg + D.payload.mass_kg));
  // Nominal: no per-joint attributes, no payload body (so scenes/rapr9.xml did not change).
  const std::string nominal = scene::GenerateMjcf(Desc(), scene::SceneOptions{});
  CHECK(nominal.find("name=\"payload\"") == std::string::npos);
  CHECK(xml.find("name=\"payload\"") != std::string::npos);
}
