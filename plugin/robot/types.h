// Fixed-size Eigen types and the platform pose used throughout the robot model.
//
// Frames (see scenes/robot/README.md): base frame W (origin at the base-plane centre, z up);
// platform body frame B with origin P at the platform's centre of mass. Twist t = [v_WP_W; w_WB_W]
// (both in the base frame), wrench [f_W; n_P_W] (torque about P, base frame). Joint order q11 q12
// q13 q21 ... q33.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rapr::robot {

inline constexpr int kNumLegs = 3;
inline constexpr int kNumJoints = 9;

using Vector3d = Eigen::Vector3d;
using Matrix3d = Eigen::Matrix3d;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Vector9d = Eigen::Matrix<double, 9, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Matrix9d = Eigen::Matrix<double, 9, 9>;
using Matrix96d = Eigen::Matrix<double, 9, 6>;
using Matrix36d = Eigen::Matrix<double, 3, 6>;

/// Platform pose X_WB: position of P in the base frame and the rotation R_WB (body -> base).
struct Pose {
  Vector3d p_WP_W = Vector3d::Zero();
  Matrix3d R_WB = Matrix3d::Identity();

  /// From a (w, x, y, z) Hamilton quaternion; the quaternion is normalised.
  static Pose FromQuaternion(const Vector3d& p_m, const Eigen::Vector4d& q_wxyz) {
    Pose x;
    x.p_WP_W = p_m;
    x.R_WB = Eigen::Quaterniond(q_wxyz[0], q_wxyz[1], q_wxyz[2], q_wxyz[3])
                 .normalized()
                 .toRotationMatrix();
    return x;
  }
  /// (w, x, y, z), w >= 0.
  Eigen::Vector4d quaternion_wxyz() const {
    Eigen::Quaterniond q(R_WB);
    if (q.w() < 0) q.coeffs() *= -1.0;
    return {q.w(), q.x(), q.y(), q.z()};
  }
};

/// A^T B for two 9x6 matrices as 36 dot products of contiguous 9-columns (Eigen's product takes
/// its unvectorised default traversal at this size). Fixed size, no allocation.
inline Matrix6d TransposeTimes(const Matrix96d& A, const Matrix96d& B) noexcept {
  Matrix6d P;
  for (int c = 0; c < 6; ++c)
    for (int r = 0; r < 6; ++r) P(r, c) = A.col(r).dot(B.col(c));
  return P;
}

/// A^T A for a 9x6 matrix: the 21 dot products of the upper triangle, mirrored (exactly
/// symmetric).
inline Matrix6d Gram(const Matrix96d& A) noexcept {
  Matrix6d P;
  for (int c = 0; c < 6; ++c)
    for (int r = 0; r <= c; ++r) P(r, c) = P(c, r) = A.col(r).dot(A.col(c));
  return P;
}

/// [v]x, the matrix with [v]x w = v x w.
inline Matrix3d Skew(const Vector3d& v) {
  Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

}  // namespace rapr::robot
