// Singularity measures and the workspace criteria of the robot file (not on the tick path: these
// may allocate, for the reason strings).
#pragma once

#include <array>
#include <string>

#include "plugin/robot/kinematics.h"

namespace rapr::robot {

/// Per-leg singularity figures (eq. 10).
struct LegSingularity {
  Vector3d sv_Jl = Vector3d::Zero();          ///< singular values of J_li, descending
  double det_Kl = 0;                          ///< det K_li (zero: the leg's actuators lose control)
  std::array<double, 3> transmission_sine{};  ///< |K_li[k,k]| / crank length
  bool Jl_singular = false;                   ///< sigma_min(J_li) <= 1e-6 sigma_max
  /// |k . z| with k the unit kernel vector of J_li and z the platform normal (R e_z): eq. (10) says
  /// the robot loses rank through a singular leg i only when z is in ker J_li (this is 1).
  double kernel_alignment_with_normal = 0;
};

struct SingularityReport {
  int rank_JlJp = 0;
  Vector6d sv_JlJp = Vector6d::Zero();  ///< descending
  double cond_J = 0, cond_J_homogenized = 0, cond_JlJp = 0, cond_JlJp_homogenized = 0, cond_Kl = 0;
  std::array<LegSingularity, 3> legs;
};

/// The workspace verdict at one pose, with every criterion's figure.
struct WorkspaceReport {
  bool in_workspace = false;
  std::string reason;  ///< empty when inside; else every violated criterion, "; "-joined
  IkStatus ik = IkStatus::kOk;
  std::array<double, 3> spherical_joint_angle_deg{};  ///< from each leg's neutral axis
  std::array<double, 9> u_joint_lateral_deg{};        ///< k = 0: B; k = 1, 2: rod U joint at C_j
  std::array<double, 6> rod_spherical_joint_deg{};    ///< at E_j, from the home direction
  double min_transmission_sine = 0;
  double inverse_condition_JlJp_homogenized = 0;
  double min_interleg_link_distance_m = 0;
  double min_link_platform_distance_m = 0;
  SingularityReport singularity;
};

/// Evaluates singularity measures and the workspace criteria of a robot description.
class WorkspaceAnalyzer {
 public:
  /// @throws std::runtime_error when the home pose of the description has no IK solution.
  explicit WorkspaceAnalyzer(const RobotKinematics& kinematics);

  SingularityReport Singularity(const KinematicState& state) const;

  /// Full check at a pose: IK, joint limits and every criterion.
  WorkspaceReport Check(const Pose& pose) const;
  /// The same for an evaluated state (IK already done, `ik` its status).
  WorkspaceReport Check(const KinematicState& state, IkStatus ik) const;

  /// Quick yes/no at a pose (what the workspace scan uses).
  bool Reachable(const Pose& pose) const { return Check(pose).in_workspace; }

 private:
  // The rod direction at E_j in the distal-link frame at home, per leg and rod.
  Vector3d RodDirectionInDistalFrame(const LegState& ls, int leg, int j) const;

  const RobotKinematics& kin_;
  std::array<std::array<Vector3d, 2>, 3> rod_home_dir_;
};

/// Distance between segments [p0, p1] and [q0, q1].
double SegmentSegmentDistance(const Vector3d& p0, const Vector3d& p1, const Vector3d& q0,
                              const Vector3d& q1);
/// Distance between segment [p0, p1] and the triangle (a, b, c).
double SegmentTriangleDistance(const Vector3d& p0, const Vector3d& p1, const Vector3d& a,
                               const Vector3d& b, const Vector3d& c);

}  // namespace rapr::robot
