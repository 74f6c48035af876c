// The MuJoCo scene of the robot: MJCF (MuJoCo 2.2) generated from the robot description.
//
// Assembly: every body is placed at its HOME position, computed with the model's inverse kinematics
// of `description.home`. MuJoCo 2.2 computes the second anchor of each `connect` equality at qpos0,
// so qpos0 must be an assembled configuration. Each hinge carries `ref` = its home angle, so qpos0
// is the home configuration AND qpos of an actuated hinge equals the robot's joint angle q (the
// convention of scenes/robot/README.md): no offset is needed anywhere, the joint `range` is the
// YAML's `limits_rad` unchanged. The home angles are also recorded, for information, in the custom
// numeric `rapr_q_home` (9 values, joint order).
//
// Naming contract (the plugin relies on it; keep it stable):
//   hinges     q11 q12 q13 q21 ... q33 (actuated cranks, YAML limits, armature, damping,
//   frictionloss;
//              per-joint damping/frictionloss attributes only where the robot file overrides them)
//   actuators  m_q11 ... m_q33, in that order, <motor> on the joint (gear 1), ctrlrange = +-peak
//   torque bodies     leg<i>_crank<k>, leg<i>_distal (U joint at B: leg<i>_ub1 // crank axis,
//   leg<i>_ub2),
//              leg<i>_rod2, leg<i>_rod3 (U joint at C_j: leg<i>_uc<j>_1 // crank axis,
//              leg<i>_uc<j>_2), platform (site `platform_com` at P), handle (site handle_ft); the
//              platform is carried either by a ball joint `platform_ball` at S_1 on leg1_distal
//              (the default, PlatformMount::kBallOnLeg1Distal: the platform body is a child of
//              leg1_distal) or by a freejoint `platform_free` (PlatformMount::kFreeJoint, the
//              formulation before issue 13). Read the platform's pose from xpos/xmat of body
//              `platform`, never from qpos. payload (only when the robot file has a `payload`
//              block: child of platform, no joint, frame at the payload's COM, site payload_com)
//   equalities leg<i>_rod<j>_closure (rod -> distal link at E_j), leg<i>_platform_closure (distal
//              link -> platform at S_i; i = 2, 3 only with the ball mount); all `connect`
//   sensors    handle_force, handle_torque (site handle_ft) only with handle_ft_sensors (the
//              legacy formulation); else the plant computes the same reading (LeafSiteForceTorque)
//   cameras    overview, top
//   custom     numeric rapr_period_us, rapr_substeps, rapr_q_home; text rapr_robot_file (path of
//   the
//              robot YAML relative to the directory of the MJCF file)
//
// Closure stiffness: see SceneOptions and plugin/scene/README.md.
#pragma once

#include <array>
#include <stdexcept>
#include <string>

#include "plugin/robot/robot_description.h"

namespace rapr::scene {

/// How the platform is attached to the mechanism (plugin/scene/README.md, issue 13).
enum class PlatformMount {
  /// Ball joint `platform_ball` at S_1 on leg1_distal (platform a child body of that link) and two
  /// platform connects (legs 2, 3): nv 30, 8 connects = 24 equality rows. The default.
  kBallOnLeg1Distal,
  /// Freejoint `platform_free` and three platform connects: nv 33, 9 connects = 27 rows (the
  /// formulation before issue 13; kept so that the comparison stays runnable).
  kFreeJoint,
};

/// "ball" / "free" (the `rapr scene --platform` values).
const char* ToString(PlatformMount mount);

/// Options of the generated scene. The defaults are those of the committed scenes/rapr9.xml.
struct SceneOptions {
  double timestep_s = 0.0005;   ///< MuJoCo timestep
  int substeps = 1;             ///< mj_step calls per 2 kHz tick; period = timestep * substeps
  /// Written to custom text `rapr_robot_file`: the robot YAML relative to the MJCF's directory.
  std::string robot_file_relative = "robot/rapr9.yaml";
  /// Operator handle on top of the platform. The platform body is lightened and its COM and inertia
  /// shifted so that platform + handle have exactly the YAML's mass, COM (at P) and inertia.
  double handle_mass_kg = 0.02;
  double handle_height_m = 0.04;   ///< handle_ft site above P, along the platform z axis
  /// Closure (connect) softness: solref (timeconst, dampratio) and solimp (dmin, dmax, width, mid,
  /// power). Stiff enough for < 0.1 mm violation under a 2g motion at 0.5 ms (plugin/scene/README.md).
  double closure_timeconst_s = 0.001;
  double closure_dampratio = 1.0;
  /// The default 0.9995 (at um violations, << width 1 mm, the impedance is dmin): closures <= 2 um
  /// under the 2g motion with the ball mount (`rapr bench hil`; 0.99 0.999 before issue 13).
  std::array<double, 5> closure_solimp = {0.9995, 0.9995, 0.001, 0.5, 2.0};
  /// How the platform is carried (ball joint on leg 1's distal link, or a freejoint).
  PlatformMount platform_mount = PlatformMount::kBallOnLeg1Distal;
  /// Newton solver settings (tolerance chosen by measurement: plugin/scene/README.md).
  int solver_iterations = 50;
  /// jacobian="dense" instead of "sparse" (MuJoCo's constraint Jacobian and Newton Hessian).
  bool jacobian_dense = false;
  /// `<flag contact="disable"/>`: MuJoCo skips collision detection (no geom of the scene collides:
  /// contype = conaffinity = 0 everywhere). Joint limits and equalities are unaffected.
  bool disable_contact = true;
  double solver_tolerance = 1e-10;
  /// MuJoCo `<force>`/`<torque>` sensors `handle_force`, `handle_torque` on site handle_ft. They
  /// make every mj_step run mj_rnePostConstraint over all bodies (~9 % of a step). Off by default
  /// since issue 13: the plant computes the same reading after the step along the handle's chain
  /// (LeafSiteForceTorque in mjcf_io.h, what hil/sim's plant does when the scene has no sensors).
  bool handle_ft_sensors = false;
  /// Slender links: the (near-zero) inertia about a link's own axis, as a fraction of the
  /// perpendicular inertia (MuJoCo needs a positive-definite inertia).
  double axial_inertia_fraction = 0.01;
};

/// The formulation before issue 13 (`rapr scene --legacy`): freejoint platform with three
/// platform connects, solimp 0.99 0.999, collision detection on; with the other defaults it gives
/// the scenes/rapr9.xml committed before issue 13 byte for byte. Kept so that the comparison of
/// `rapr bench hil` stays runnable.
SceneOptions BeforeIssue13Options();

/// The description cannot be turned into a scene (home pose unreachable, bad options, ...).
class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The MJCF text of the scene (this is the function to call for a plant generated at run time
/// from any robot file, e.g. an as-built one). Deterministic: same description and options, same bytes (numbers are
/// printed with %.12g).
/// @throws SceneError when the home pose has no IK solution within the limits, or options are invalid.
std::string GenerateMjcf(const robot::RobotDescription& description, const SceneOptions& options);

}  // namespace rapr::scene
