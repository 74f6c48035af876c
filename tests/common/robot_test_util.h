// Small helpers shared by the robot and control tests: the robot file, SE(3) motion along a twist,
// seeded random reachable poses and SPD matrices. Header-only, test code only.
#pragma once

#include <random>
#include <string>

#include "plugin/robot/kinematics.h"
#include "plugin/robot/robot_description.h"

namespace rapr::test {

/// The project's robot file (scenes/robot/rapr9.yaml of the source tree, passed as
/// RAPR_SOURCE_DIR).
inline std::string Rapr9Path() { return std::string(RAPR_SOURCE_DIR) + "/scenes/robot/rapr9.yaml"; }

inline const robot::RobotDescription& Rapr9() {
  static const robot::RobotDescription d = robot::LoadRobotDescription(Rapr9Path());
  return d;
}

/// exp([w]x) by Rodrigues' formula (written here, independent of the code under test).
inline robot::Matrix3d ExpSO3(const robot::Vector3d& w) {
  const double th = w.norm();
  robot::Matrix3d W = robot::Skew(w);
  if (th < 1e-12) return robot::Matrix3d::Identity() + W;
  return robot::Matrix3d::Identity() + std::sin(th) / th * W +
         (1 - std::cos(th)) / (th * th) * W * W;
}

/// The pose reached from `x` after time h along the constant base-frame twist t = [v; w]:
/// p += h v, R = exp(h [w]x) R.
inline robot::Pose Move(const robot::Pose& x, const robot::Vector6d& t, double h) {
  robot::Pose y;
  y.p_WP_W = x.p_WP_W + h * t.head<3>();
  y.R_WB = ExpSO3(h * t.tail<3>()) * x.R_WB;
  return y;
}

/// Uniform random unit vector.
inline robot::Vector3d RandomUnit(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  robot::Vector3d v(n(rng), n(rng), n(rng));
  return v.normalized();
}

/// A random pose near `home`: tilt up to `max_tilt_rad` about a random horizontal axis, torsion up
/// to `max_torsion_rad`, translation up to `max_shift_m` in each coordinate.
inline robot::Pose RandomPoseNear(const robot::Pose& home, std::mt19937& rng, double max_tilt_rad,
                                  double max_torsion_rad, double max_shift_m) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double az = M_PI * u(rng);
  robot::Vector3d tilt_axis(std::cos(az), std::sin(az), 0.0);
  robot::Pose x;
  x.R_WB = ExpSO3(max_tilt_rad * std::abs(u(rng)) * tilt_axis) *
           ExpSO3(max_torsion_rad * u(rng) * robot::Vector3d::UnitZ()) * home.R_WB;
  x.p_WP_W = home.p_WP_W + max_shift_m * robot::Vector3d(u(rng), u(rng), u(rng));
  return x;
}

/// A random twist with |v| and |w| of order `scale`.
inline robot::Vector6d RandomTwist(std::mt19937& rng, double v_scale = 0.3, double w_scale = 1.0) {
  robot::Vector6d t;
  t.head<3>() = v_scale * RandomUnit(rng);
  t.tail<3>() = w_scale * RandomUnit(rng);
  return t;
}

/// A random symmetric positive definite N x N matrix A A^T + min_eig I, A's entries uniform in
/// [-1, 1] (row by row).
template <int N>
Eigen::Matrix<double, N, N> RandomSpd(std::mt19937& rng, double min_eig = 0.1) {
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::Matrix<double, N, N> A;
  for (int r = 0; r < N; ++r)
    for (int c = 0; c < N; ++c) A(r, c) = u(rng);
  return A * A.transpose() + min_eig * Eigen::Matrix<double, N, N>::Identity();
}

/// True when every leg at (x, q) is in the assembly mode the robot is built in, i.e. the one the FK
/// picks: sign(det J_li) = sign(d . ((B - C2) x (B - C3))) = fk_assembly_mode_sign_unitless. An IK
/// solution in the other mode lies beyond a leg singularity (det J_li = 0) from home.
inline bool InBuiltAssemblyMode(const robot::RobotKinematics& kin, const robot::Pose& x,
                                const robot::Vector9d& q) {
  robot::KinematicState st;
  kin.Evaluate(x, q, &st);
  if (!st.valid) return false;
  for (int i = 0; i < 3; ++i)
    if (st.legs[i].Jl.determinant() * kin.description().legs[i].fk_assembly_mode_sign <= 0)
      return false;
  return true;
}

/// Draws poses until one is reachable: an IK solution within the joint limits, every leg in the
/// built assembly mode (gives up after 1000 draws and returns false).
inline bool RandomReachablePose(const robot::RobotKinematics& kin, std::mt19937& rng,
                                robot::Pose* x, robot::Vector9d* q, double max_tilt_rad = 1.05,
                                double max_shift_m = 0.1) {
  for (int k = 0; k < 1000; ++k) {
    *x = RandomPoseNear(kin.description().home, rng, max_tilt_rad, max_tilt_rad, max_shift_m);
    if (kin.InverseKinematics(*x, q) == robot::IkStatus::kOk && InBuiltAssemblyMode(kin, *x, *q))
      return true;
  }
  return false;
}

/// Angle of R_a^T R_b, rad.
inline double RotationDistance(const robot::Matrix3d& Ra, const robot::Matrix3d& Rb) {
  Eigen::AngleAxisd aa(robot::Matrix3d(Ra.transpose() * Rb));
  return std::abs(aa.angle());
}

}  // namespace rapr::test
