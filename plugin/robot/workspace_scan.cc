#include "plugin/robot/workspace_scan.h"

#include <algorithm>
#include <cmath>
#include <functional>

namespace rapr::robot {

Matrix3d AxisAngle(const Vector3d& axis, double angle_rad) {
  return Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix();
}

namespace {
constexpr double kDeg = M_PI / 180.0;

// Largest x in [0, max] such that ok(x') holds for every marching step up to x; refined by
// bisection.
double March(const std::function<bool(double)>& ok, double step, double max, double tol,
             double* first_bad) {
  double good = 0;
  double x = step;
  *first_bad = -1;
  while (x <= max + 1e-12) {
    if (!ok(x)) {
      double lo = good, hi = x;
      while (hi - lo > tol) {
        double mid = 0.5 * (lo + hi);
        (ok(mid) ? lo : hi) = mid;
      }
      *first_bad = hi;
      return lo;
    }
    good = x;
    x += step;
  }
  return good;
}
}  // namespace

WorkspaceSummary ScanWorkspace(const WorkspaceAnalyzer& wa, const Pose& start,
                               const ScanOptions& o) {
  WorkspaceSummary s;
  auto reason_at = [&](const Pose& p) { return wa.Check(p).reason; };
  s.min_max_tilt_deg = INFINITY;
  s.min_horizontal_reach_m = INFINITY;
  for (double az = 0; az < 360 - 1e-9; az += o.azimuth_step_deg) {
    Vector3d axis(std::cos(az * kDeg), std::sin(az * kDeg), 0);
    auto tilt_pose = [&](double deg) {
      Pose p = start;
      p.R_WB = AxisAngle(axis, deg * kDeg) * start.R_WB;
      return p;
    };
    double bad;
    double t = March([&](double deg) { return wa.Reachable(tilt_pose(deg)); }, o.angle_step_deg,
                     o.max_angle_deg, 0.01, &bad);
    s.azimuth_deg.push_back(az);
    s.max_tilt_deg.push_back(t);
    s.tilt_limit_reason.push_back(bad > 0 ? reason_at(tilt_pose(bad)) : "scan limit");
    s.min_max_tilt_deg = std::min(s.min_max_tilt_deg, t);

    Vector3d dir(std::cos(az * kDeg), std::sin(az * kDeg), 0);
    auto shift_pose = [&](double m) {
      Pose p = start;
      p.p_WP_W += m * dir;
      return p;
    };
    double reach = March([&](double m) { return wa.Reachable(shift_pose(m)); },
                         o.translation_step_m, o.max_translation_m, 1e-5, &bad);
    s.horizontal_reach_m.push_back(reach);
    s.min_horizontal_reach_m = std::min(s.min_horizontal_reach_m, reach);
  }
  for (int sign : {+1, -1}) {
    auto tor_pose = [&](double deg) {
      Pose p = start;
      p.R_WB = AxisAngle(Vector3d::UnitZ(), sign * deg * kDeg) * start.R_WB;
      return p;
    };
    double bad;
    double t = March([&](double deg) { return wa.Reachable(tor_pose(deg)); }, o.angle_step_deg,
                     o.max_angle_deg, 0.01, &bad);
    std::string why = bad > 0 ? reason_at(tor_pose(bad)) : "scan limit";
    if (sign > 0) {
      s.torsion_max_deg = t;
      s.torsion_max_reason = why;
    } else {
      s.torsion_min_deg = -t;
      s.torsion_min_reason = why;
    }
  }
  for (int sign : {+1, -1}) {
    auto z_pose = [&](double m) {
      Pose p = start;
      p.p_WP_W.z() += sign * m;
      return p;
    };
    double bad;
    double t = March([&](double m) { return wa.Reachable(z_pose(m)); }, o.translation_step_m,
                     o.max_translation_m, 1e-5, &bad);
    (sign > 0 ? s.z_max_m : s.z_min_m) = start.p_WP_W.z() + sign * t;
  }
  return s;
}

}  // namespace rapr::robot
