#include "plugin/robot/workspace.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace rapr::robot {

namespace {
constexpr double kRadToDeg = 180.0 / M_PI;

double Clamp1(double x) { return std::max(-1.0, std::min(1.0, x)); }

// Angle between unit vectors, exact near 0 and pi (acos loses half the digits there).
double AngleBetweenUnit(const Vector3d& a, const Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

double PointSegmentDistance(const Vector3d& x, const Vector3d& a, const Vector3d& b) {
  Vector3d ab = b - a;
  double t = ab.squaredNorm() > 0 ? std::clamp((x - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
  return (a + t * ab - x).norm();
}

double PointTriangleDistance(const Vector3d& x, const Vector3d& a, const Vector3d& b,
                             const Vector3d& c) {
  Vector3d n = (b - a).cross(c - a);
  double n2 = n.squaredNorm();
  if (n2 > 0) {
    Vector3d xp = x - n * ((x - a).dot(n) / n2);  // projection onto the plane
    // Barycentric test.
    bool inside = ((b - a).cross(xp - a)).dot(n) >= 0 && ((c - b).cross(xp - b)).dot(n) >= 0 &&
                  ((a - c).cross(xp - c)).dot(n) >= 0;
    if (inside) return (x - xp).norm();
  }
  return std::min({PointSegmentDistance(x, a, b), PointSegmentDistance(x, b, c),
                   PointSegmentDistance(x, c, a)});
}

std::string Fmt(double v, int prec = 3) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(prec);
  os << v;
  return os.str();
}
}  // namespace

double SegmentSegmentDistance(const Vector3d& p0, const Vector3d& p1, const Vector3d& q0,
                              const Vector3d& q1) {
  // Ericson, Real-Time Collision Detection, 5.1.9.
  Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, t = 0;
  const double eps = 1e-18;
  if (a <= eps && e <= eps) return r.norm();
  if (a <= eps) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    double c = d1.dot(r);
    if (e <= eps) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > eps ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p0 + s * d1) - (q0 + t * d2)).norm();
}

double SegmentTriangleDistance(const Vector3d& p0, const Vector3d& p1, const Vector3d& a,
                               const Vector3d& b, const Vector3d& c) {
  Vector3d n = (b - a).cross(c - a);
  double d0 = (p0 - a).dot(n), d1 = (p1 - a).dot(n);
  if (d0 * d1 <= 0 && std::abs(d0 - d1) > 0) {
    // The segment crosses the plane: does it cross inside the triangle?
    Vector3d x = p0 + (d0 / (d0 - d1)) * (p1 - p0);
    if (PointTriangleDistance(x, a, b, c) < 1e-12) return 0.0;
  }
  return std::min({PointTriangleDistance(p0, a, b, c), PointTriangleDistance(p1, a, b, c),
                   SegmentSegmentDistance(p0, p1, a, b), SegmentSegmentDistance(p0, p1, b, c),
                   SegmentSegmentDistance(p0, p1, c, a)});
}

WorkspaceAnalyzer::WorkspaceAnalyzer(const RobotKinematics& kinematics) : kin_(kinematics) {
  const RobotDescription& d = kin_.description();
  Vector9d q;
  IkStatus st = kin_.InverseKinematics(d.home, &q);
  if (st != IkStatus::kOk)
    throw std::runtime_error(d.source_file + ": the home pose has no IK solution (" + ToString(st) +
                             ")");
  KinematicState s;
  kin_.Evaluate(d.home, q, &s);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 2; ++j) rod_home_dir_[i][j] = RodDirectionInDistalFrame(s.legs[i], i, j);
}

Vector3d WorkspaceAnalyzer::RodDirectionInDistalFrame(const LegState& ls, int leg, int j) const {
  // Distal-link frame: x along d, y along the U joint's second axis (a_1 x d), z = x cross y.
  const Vector3d& a = kin_.description().legs[leg].joints[0].axis_W;
  Vector3d x = ls.d_W;
  Vector3d y = a.cross(x).normalized();
  Vector3d z = x.cross(y);
  Vector3d rod = -ls.rod_dir_W[j];  // from E_j towards C_j
  return Vector3d(rod.dot(x), rod.dot(y), rod.dot(z));
}

SingularityReport WorkspaceAnalyzer::Singularity(const KinematicState& st) const {
  const RobotDescription& d = kin_.description();
  const double L = d.workspace.characteristic_length_m;
  SingularityReport r;
  Matrix9d Jl = RobotKinematics::BlockJl(st), Kl = RobotKinematics::BlockKl(st);
  Matrix96d JlJp = Jl * st.Jp;
  auto cond = [](const auto& M) {
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(M);
    const auto& s = svd.singularValues();
    double smin = s[s.size() - 1];
    return smin > 0 ? s[0] / smin : INFINITY;
  };
  Matrix96d H = JlJp;
  H.rightCols<3>() /= L;
  Matrix96d Jh = st.J;
  Jh.rightCols<3>() /= L;
  Eigen::JacobiSVD<Matrix96d> svd(JlJp);
  r.sv_JlJp = svd.singularValues();
  r.rank_JlJp = 0;
  for (int k = 0; k < 6; ++k) r.rank_JlJp += r.sv_JlJp[k] > 1e-9 * r.sv_JlJp[0];
  r.cond_J = cond(st.J);
  r.cond_J_homogenized = cond(Jh);
  r.cond_JlJp = cond(JlJp);
  r.cond_JlJp_homogenized = cond(H);
  r.cond_Kl = cond(Kl);
  Vector3d normal = st.pose.R_WB.col(2);
  for (int i = 0; i < 3; ++i) {
    LegSingularity& ls = r.legs[i];
    Eigen::JacobiSVD<Matrix3d> sv(st.legs[i].Jl, Eigen::ComputeFullV);
    ls.sv_Jl = sv.singularValues();
    ls.det_Kl = st.legs[i].Kl.determinant();
    for (int k = 0; k < 3; ++k)
      ls.transmission_sine[k] =
          std::abs(st.legs[i].Kl(k, k)) / d.legs[i].joints[k].crank_at_zero_W_m.norm();
    ls.Jl_singular = ls.sv_Jl[2] <= 1e-6 * ls.sv_Jl[0];
    ls.kernel_alignment_with_normal = std::abs(sv.matrixV().col(2).dot(normal));
  }
  return r;
}

WorkspaceReport WorkspaceAnalyzer::Check(const Pose& pose) const {
  Vector9d q;
  IkStatus ik = kin_.InverseKinematics(pose, &q);
  if (ik == IkStatus::kUnreachable || ik == IkStatus::kNotFinite) {
    WorkspaceReport r;
    r.ik = ik;
    r.in_workspace = false;
    r.reason = std::string("no inverse-kinematics solution (") + ToString(ik) + ")";
    return r;
  }
  KinematicState st;
  kin_.Evaluate(pose, q, &st);
  return Check(st, ik);
}

WorkspaceReport WorkspaceAnalyzer::Check(const KinematicState& st, IkStatus ik) const {
  const RobotDescription& d = kin_.description();
  const WorkspaceCriteria& C = d.workspace;
  WorkspaceReport r;
  r.ik = ik;
  std::vector<std::string> why;
  if (ik == IkStatus::kOutsideLimits) why.push_back("a joint is outside its limits_rad");
  if (!st.valid) why.push_back("K_l is singular (an actuator has lost control of its leg)");
  r.singularity = Singularity(st);
  const Matrix3d& R = st.pose.R_WB;
  r.min_transmission_sine = INFINITY;
  for (int i = 0; i < 3; ++i) {
    const LegState& ls = st.legs[i];
    const LegDescription& L = d.legs[i];
    // Assembly mode: the leg must be in the mode its FK (eqs. 2-3) assumes, else the controller's
    // pose estimate from the encoders would be another pose.
    {
      const Vector3d& B = ls.tip_W_m[0];
      double m = ls.d_W.dot((B - ls.tip_W_m[1]).cross(B - ls.tip_W_m[2]));
      if ((m > 0 ? 1 : -1) != L.fk_assembly_mode_sign)
        why.push_back("leg " + std::to_string(i + 1) +
                      " is in the other assembly mode (its FK would give another pose)");
    }
    // Spherical joint at S_i: distal-link direction S -> B in the body frame vs the neutral axis.
    Vector3d dir_B = R.transpose() * (-ls.d_W);
    r.spherical_joint_angle_deg[i] =
        AngleBetweenUnit(dir_B, L.spherical_joint_neutral_axis_B) * kRadToDeg;
    if (r.spherical_joint_angle_deg[i] > d.platform.spherical_joint_max_angle_deg)
      why.push_back("leg " + std::to_string(i + 1) + " spherical joint at " +
                    Fmt(r.spherical_joint_angle_deg[i], 1) + " deg > " +
                    Fmt(d.platform.spherical_joint_max_angle_deg, 1) + " deg");
    // U joints: first axis parallel to the crank axis (free), the lateral angle is limited.
    r.u_joint_lateral_deg[3 * i] =
        std::asin(std::abs(Clamp1(ls.d_W.dot(L.joints[0].axis_W)))) * kRadToDeg;
    for (int j = 0; j < 2; ++j)
      r.u_joint_lateral_deg[3 * i + j + 1] =
          std::asin(std::abs(Clamp1(ls.rod_dir_W[j].dot(L.joints[j + 1].axis_W)))) * kRadToDeg;
    for (int k = 0; k < 3; ++k)
      if (r.u_joint_lateral_deg[3 * i + k] > C.u_joint_max_lateral_deg)
        why.push_back("joint " + L.joints[k].name + " U joint lateral angle " +
                      Fmt(r.u_joint_lateral_deg[3 * i + k], 1) + " deg > " +
                      Fmt(C.u_joint_max_lateral_deg, 1) + " deg");
    for (int j = 0; j < 2; ++j) {
      Vector3d v = RodDirectionInDistalFrame(ls, i, j);
      double ang = AngleBetweenUnit(v, rod_home_dir_[i][j]) * kRadToDeg;
      r.rod_spherical_joint_deg[2 * i + j] = ang;
      if (ang > C.rod_spherical_joint_max_deg)
        why.push_back("leg " + std::to_string(i + 1) + " rod " + std::to_string(j + 2) +
                      " spherical joint at " + Fmt(ang, 1) + " deg > " +
                      Fmt(C.rod_spherical_joint_max_deg, 1) + " deg");
    }
    for (int k = 0; k < 3; ++k) {
      double ts = r.singularity.legs[i].transmission_sine[k];
      r.min_transmission_sine = std::min(r.min_transmission_sine, ts);
      if (ts < C.min_transmission_sine)
        why.push_back("joint " + L.joints[k].name + " transmission sine " + Fmt(ts) + " < " +
                      Fmt(C.min_transmission_sine));
    }
  }
  r.inverse_condition_JlJp_homogenized = 1.0 / r.singularity.cond_JlJp_homogenized;
  if (r.inverse_condition_JlJp_homogenized < C.min_inverse_condition_JlJp_homogenized)
    why.push_back("1/cond(Jl Jp, homogenised) " + Fmt(r.inverse_condition_JlJp_homogenized) +
                  " < " + Fmt(C.min_inverse_condition_JlJp_homogenized));

  // Link segments per leg: 3 cranks, the distal link, 2 rods.
  struct Seg {
    Vector3d a, b;
  };
  std::array<std::array<Seg, 6>, 3> segs;
  for (int i = 0; i < 3; ++i) {
    const LegState& ls = st.legs[i];
    const LegDescription& L = d.legs[i];
    for (int k = 0; k < 3; ++k) segs[i][k] = {L.joints[k].pivot_W_m, ls.tip_W_m[k]};
    segs[i][3] = {ls.tip_W_m[0], ls.s_W_m};
    for (int j = 0; j < 2; ++j) segs[i][4 + j] = {ls.tip_W_m[j + 1], ls.e_W_m[j]};
  }
  r.min_interleg_link_distance_m = INFINITY;
  for (int i = 0; i < 3; ++i)
    for (int k = i + 1; k < 3; ++k)
      for (const Seg& a : segs[i])
        for (const Seg& b : segs[k])
          r.min_interleg_link_distance_m =
              std::min(r.min_interleg_link_distance_m, SegmentSegmentDistance(a.a, a.b, b.a, b.b));
  if (r.min_interleg_link_distance_m < C.min_interleg_link_distance_m)
    why.push_back("links of different legs " + Fmt(r.min_interleg_link_distance_m * 1000, 1) +
                  " mm apart < " + Fmt(C.min_interleg_link_distance_m * 1000, 1) + " mm");
  const Vector3d& s1 = st.legs[0].s_W_m;
  const Vector3d& s2 = st.legs[1].s_W_m;
  const Vector3d& s3 = st.legs[2].s_W_m;
  r.min_link_platform_distance_m = INFINITY;
  const double kDistalClearanceFromS_m = 0.04;  // the distal links meet the platform at S_i
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 6; ++k) {
      Seg sg = segs[i][k];
      if (k == 3) sg.b = st.legs[i].s_W_m - kDistalClearanceFromS_m * st.legs[i].d_W;
      r.min_link_platform_distance_m =
          std::min(r.min_link_platform_distance_m, SegmentTriangleDistance(sg.a, sg.b, s1, s2, s3));
    }
  if (r.min_link_platform_distance_m < C.min_link_platform_distance_m)
    why.push_back("a link comes " + Fmt(r.min_link_platform_distance_m * 1000, 1) +
                  " mm from the platform < " + Fmt(C.min_link_platform_distance_m * 1000, 1) +
                  " mm");
  r.in_workspace = why.empty();
  for (size_t k = 0; k < why.size(); ++k) r.reason += (k ? "; " : "") + why[k];
  return r;
}

}  // namespace rapr::robot
