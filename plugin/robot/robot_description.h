// The robot description: every parameter of the emulated robot, loaded from a rapr9.yaml-format
// file. Nothing of the robot is hard-coded elsewhere; see scenes/robot/README.md for the
// conventions.
#pragma once

#include <array>
#include <optional>
#include <stdexcept>
#include <string>

#include "plugin/robot/types.h"

namespace rapr::robot {

/// One actuated joint: a crank on the base turning about `axis_W` through `pivot_W_m`.
/// Tip P(q) = pivot + cos(q) c0 + sin(q) (axis x c0).
struct CrankJoint {
  std::string name;
  Vector3d pivot_W_m = Vector3d::Zero();           ///< A_k, base frame
  Vector3d axis_W = Vector3d::UnitZ();             ///< a_k, unit
  Vector3d crank_at_zero_W_m = Vector3d::UnitX();  ///< c0_k, perpendicular to a_k
  int ik_branch_sign = -1;                         ///< sigma in q = atan2(b, a) + sigma acos(...)
  double limit_lower_rad = -M_PI;
  double limit_upper_rad = M_PI;
  /// Per-joint friction overrides (`friction: {coulomb_Nm, viscous_Nms_per_rad}` in the joint's
  /// entry); absent = the robot file's scalar `friction` block. Read through JointFriction().
  std::optional<double> coulomb_friction_Nm;
  std::optional<double> viscous_friction_Nms_per_rad;
  /// The joint angle at which the motor encoder reads count 0 (`encoder_zero_offset_rad`, default
  /// 0): the plant's drives quantise q − offset (drives/encoder.h); the controller adds its own
  /// robot file's offset back (tick::ControllerSide).
  double encoder_zero_offset_rad = 0;
};

/// One RU/2-RUS leg. Joint 0 is the RU chain (tip = universal joint B), 1 and 2 the RUS chains.
struct LegDescription {
  std::string name;
  std::array<CrankJoint, 3> joints;
  double distal_link_length_m = 0;           ///< l_d = |S - B|
  std::array<double, 2> rod_attachment_m{};  ///< e_j: E_j = B + e_j d
  std::array<double, 2> rod_length_m{};      ///< rho_j = |E_j - C_j|
  int fk_assembly_mode_sign = 1;             ///< sign of d . ((B - C2) x (B - C3))
  Vector3d spherical_joint_neutral_axis_B = Vector3d::UnitZ();  ///< body frame, unit
};

struct PlatformDescription {
  std::array<Vector3d, 3> u_B_m;  ///< spherical-joint centres S_i in the body frame
  double mass_kg = 0;
  Matrix3d inertia_about_com_B_kgm2 = Matrix3d::Zero();
  double spherical_joint_max_angle_deg = 0;
};

struct ActuationDescription {
  double joint_side_inertia_kgm2 = 0;  ///< I_m of eqs. (12)-(16)
  double joint_torque_limit_Nm = 0;    ///< controller saturation
  double rotor_inertia_kgm2 = 0;       ///< motor side
  double belt_ratio = 1;               ///< joint angle = motor angle / ratio
  double pulley_inertia_joint_side_kgm2 = 0;
  double motor_rated_torque_Nm = 0, motor_peak_torque_Nm = 0;
  double joint_rated_torque_Nm = 0, joint_peak_torque_Nm = 0;
};

struct FrictionDescription {
  double coulomb_Nm = 0;           ///< plant only (MuJoCo frictionloss)
  double viscous_Nms_per_rad = 0;  ///< plant only (MuJoCo damping)
};

/// An optional rigid payload (tool) fixed to the platform (`payload:` block). Its mass, COM and
/// inertia come on top of the platform's; the platform frame stays where it is (origin P = the
/// platform's own COM), so a payload with an off-axis COM moves the combined COM away from P.
struct PayloadDescription {
  bool present = false;
  double mass_kg = 0;
  Vector3d com_B_m = Vector3d::Zero();                   ///< COM in the platform (body) frame
  Matrix3d inertia_about_com_B_kgm2 = Matrix3d::Zero();  ///< about its own COM, body axes
};

/// Moving-link masses (in g, not in M or C; see README) and inertias.
struct LinksDescription {
  std::array<double, 3> crank_mass_kg{};
  std::array<double, 3> crank_com_fraction{};
  std::array<double, 3> crank_inertia_about_axis_kgm2{};
  double distal_link_mass_kg = 0;
  double distal_link_inertia_perp_com_kgm2 = 0;
  double distal_link_com_fraction_from_u_joint = 0.5;
  std::array<double, 2> rod_mass_kg{};
  std::array<double, 2> rod_com_fraction_from_crank{};
  std::array<double, 2> rod_inertia_perp_com_kgm2{};
};

/// Eq. (23) gains: K = diag(Kt I3, Kr I3), D = diag(Dt I3, Dr I3).
struct ControlGainsDescription {
  double K_translational_N_per_m = 0, K_rotational_Nm = 0;
  double D_translational_Ns_per_m = 0, D_rotational_Nms_per_rad = 0;
};

struct WorkspaceCriteria {
  double characteristic_length_m = 0.09;
  double min_inverse_condition_JlJp_homogenized = 0;
  double min_transmission_sine = 0;
  double min_interleg_link_distance_m = 0;
  double min_link_platform_distance_m = 0;
  double u_joint_max_lateral_deg = 90;
  double rod_spherical_joint_max_deg = 180;
};

struct RobotDescription {
  std::string source_file;  ///< where it was loaded from
  Vector3d gravity_W_mps2 = Vector3d(0, 0, -9.81);
  PlatformDescription platform;
  ActuationDescription actuation;
  FrictionDescription friction;  ///< default of every joint; see CrankJoint's overrides
  PayloadDescription payload;
  LinksDescription links;
  std::array<LegDescription, 3> legs;
  Pose home;
  ControlGainsDescription gains;
  WorkspaceCriteria workspace;
};

/// A robot file that cannot be used. what() names the file, the key path (e.g.
/// `legs[1].actuated_joints[2].axis_unit_vector_unitless`), the line and the problem.
class RobotFileError : public std::runtime_error {
 public:
  RobotFileError(const std::string& file, const std::string& key, int line,
                 const std::string& what);
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

/// The nine actuated joints' names in robot order (legs[i].actuated_joints[k].name, i major): the
/// names the scene's hinges carry and the motors' (m_<name>), and the log's column names.
std::array<std::string, 9> JointNames(const RobotDescription& d);

/// The friction of actuated joint k (0..2) of leg `leg` (0..2): the joint's override where the
/// file gives one, else the scalar `friction` block.
FrictionDescription JointFriction(const RobotDescription& d, int leg, int k);

/// True when some joint overrides the scalar friction block.
bool HasPerJointFriction(const RobotDescription& d);

/// Loads and validates a robot file.
/// @throws RobotFileError on a missing file, malformed YAML, a missing or unknown key, a wrong
///         length, a non-unit axis, a crank vector not perpendicular to its axis, a non-positive length,
///         mass or inertia, or an inverted joint-limit range; also on a negative per-joint
///         friction, an encoder offset outside [-pi, pi], or a payload with a non-positive mass or
///         an inertia that is not symmetric positive definite or violates the triangle inequality
///         of principal moments.
RobotDescription LoadRobotDescription(const std::string& path);

/// The same from YAML text (`name` is used in error messages in place of the file name).
RobotDescription ParseRobotDescription(const std::string& yaml_text, const std::string& name);

/// A robot file of `d` in the schema above (every key; per-joint friction and encoder offsets only
/// where set, the payload only when present; no `design` block). Numbers with 17 significant
/// digits, so ParseRobotDescription(WriteRobotDescription(d)) gives d back. `header` (optional) is
/// written as `# ` comment lines at the top.
std::string WriteRobotDescription(const RobotDescription& d, const std::string& header = "");

}  // namespace rapr::robot
