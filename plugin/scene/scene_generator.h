// The MuJoCo scene of the robot: MJCF (MuJoCo 2.2) generated from the robot description.
//
// Assembly: every body is placed at its HOME position, computed with the model's inverse kinematics
// of `description.home`. MuJoCo 2.2 computes the second anchor of each `connect` equality at qpos0,
// so qpos0 must be an assembled configuration. Each hinge carries `ref` = its home angle, so qpos0 is
// the home configuration AND qpos of an actuated hinge equals the robot's joint angle q (the
// convention of scenes/robot/README.md): no offset is needed anywhere, the joint `range` is the
// YAML's `limits_rad` unchanged. The home angles are also recorded, for information, in the custom
// numeric `rapr_q_home` (9 values, joint order).
//
// Naming contract (the plugin relies on it; keep it stable):
//   hinges     q11 q12 q13 q21 ... q33 (actuated cranks, YAML limits, armature, damping, frictionloss;
//              per-joint damping/frictionloss attributes only where the robot file overrides them)
//   actuators  m_q11 ... m_q33, in that order, <motor> on the joint (gear 1), ctrlrange = +-peak torque
//   bodies     leg<i>_crank<k>, leg<i>_distal (U joint at B: leg<i>_ub1 // crank axis, leg<i>_ub2),
//              leg<i>_rod2, leg<i>_rod3 (U joint at C_j: leg<i>_uc<j>_1 // crank axis, leg<i>_uc<j>_2),
//              platform (freejoint `platform_free`, site `platform_com` at P), handle (site handle_ft)
//              payload (only when the robot file has a `payload` block: child of platform, no joint,
//              frame at the payload's COM, site payload_com)
//   equalities leg<i>_rod<j>_closure (rod -> distal link at E_j), leg<i>_platform_closure (distal
//              link -> platform at S_i); all `connect`
//   sensors    handle_force, handle_torque (site handle_ft; validation only)
//   cameras    overview, top
//   custom     numeric rapr_period_us, rapr_substeps, rapr_q_home; text rapr_robot_file (path of the
//              robot YAML relative to the directory of the MJCF file)
//
// Closure stiffness: see SceneOptions and plugin/scene/README.md.
#pragma once

#include <array>
#include <stdexcept>
#include <string>

#include "plugin/robot/robot_description.h"

namespace rapr::scene {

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
  std::array<double, 5> closure_solimp = {0.99, 0.999, 0.001, 0.5, 2.0};
  /// Newton solver settings.
  int solver_iterations = 50;
  double solver_tolerance = 1e-10;
  /// Slender links: the (near-zero) inertia about a link's own axis, as a fraction of the
  /// perpendicular inertia (MuJoCo needs a positive-definite inertia).
  double axial_inertia_fraction = 0.01;
};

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
