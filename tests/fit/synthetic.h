// A smooth synthetic platform motion about home (analytic pose, twist and twist rate) and the
// torques the regressor's own model needs for it: the "log made by the model itself". Test code.
#pragma once

#include <array>
#include <cmath>

#include "hil/fit/dynamics_fit.h"
#include "hil/fit/dynamics_regressor.h"

namespace rapr::test {

struct Motion {
  robot::Pose pose;
  robot::Vector6d twist, twist_rate;
};

/// p = home + sum_k a_k sin(w_k t + phi_k) per axis; R = Rz(g) Ry(b) Rx(a) R_home with angles of
/// the same form. `scale` scales every amplitude.
inline Motion MotionAt(const robot::Pose& home, double t, double scale = 1.0,
                       const std::array<double, 6>& mask = {1, 1, 1, 1, 1, 1}) {
  using robot::Vector3d;
  auto f = [&](int c, int d) {  // value (d=0), first, second derivative of channel c
    static const double A[6][2] = {{0.04, 0.02}, {0.035, 0.015}, {0.03, 0.02},
                                   {0.25, 0.1},  {0.2, 0.12},    {0.3, 0.1}};
    static const double W[6][2] = {{1.3, 3.1}, {1.7, 2.9}, {1.1, 3.7},
                                   {1.9, 2.3}, {1.5, 3.3}, {1.2, 2.7}};
    double v = 0;
    for (int k = 0; k < 2; ++k) {
      const double a = scale * mask[c] * A[c][k], w = W[c][k], ph = 0.3 * c + k;
      v += d == 0   ? a * std::sin(w * t + ph)
           : d == 1 ? a * w * std::cos(w * t + ph)
                    : -a * w * w * std::sin(w * t + ph);
    }
    return v;
  };
  Motion m;
  m.pose.p_WP_W = home.p_WP_W + Vector3d(f(0, 0), f(1, 0), f(2, 0));
  const double al = f(3, 0), be = f(4, 0), ga = f(5, 0);
  const double ald = f(3, 1), bed = f(4, 1), gad = f(5, 1);
  const double aldd = f(3, 2), bedd = f(4, 2), gadd = f(5, 2);
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(ga, Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d Ry = Eigen::AngleAxisd(be, Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d Rx = Eigen::AngleAxisd(al, Vector3d::UnitX()).toRotationMatrix();
  m.pose.R_WB = Rz * Ry * Rx * home.R_WB;
  const Vector3d z = Vector3d::UnitZ(), y1 = Rz * Vector3d::UnitY(),
                 x2 = Rz * Ry * Vector3d::UnitX();
  const Vector3d w_zy = gad * z + bed * y1;
  const Vector3d w = w_zy + ald * x2;
  const Vector3d wd =
      gadd * z + bedd * y1 + bed * (gad * z).cross(y1) + aldd * x2 + ald * w_zy.cross(x2);
  m.twist << f(0, 1), f(1, 1), f(2, 1), w;
  m.twist_rate << f(0, 2), f(1, 2), f(2, 2), wd;
  return m;
}

/// Samples at period h over `duration` with the minimum-norm torques J (J^T J)^-1 Y theta.
inline fit::JointSamples SyntheticLog(const fit::DynamicsRegressor& reg,
                                      const Eigen::VectorXd& theta, double duration, double h,
                                      double scale = 1.0,
                                      const std::array<double, 6>& mask = {1, 1, 1, 1, 1, 1}) {
  fit::JointSamples s;
  s.source = "synthetic";
  const auto& home = reg.kinematics().description().home;
  fit::RegressorRow Y;
  robot::KinematicState st;
  for (int n = 0; n * h <= duration; ++n) {
    const double t = n * h;
    const Motion m = MotionAt(home, t, scale, mask);
    robot::Vector9d q, qd, qdd;
    if (!reg.EvaluateAtPose(m.pose, m.twist, m.twist_rate, &Y, &q, &qd, &qdd, &st)) continue;
    const robot::Vector6d u = Y * theta;
    const robot::Vector9d tau = st.J * (st.J.transpose() * st.J).ldlt().solve(u);
    s.time_s.push_back(t);
    s.q_rad.push_back(q);
    s.tau_Nm.push_back(tau);
  }
  return s;
}

}  // namespace rapr::test
