#include "hil/render/workspace_images.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "hil/render/markers.h"

namespace rapr::render {

using robot::Pose;
namespace fs = std::filesystem;

LimitCategory ClassifyReason(const std::string& r) {
  auto has = [&](const char* s) { return r.find(s) != std::string::npos; };
  // The first criterion named decides (WorkspaceAnalyzer::Check lists them in a fixed order).
  size_t best = std::string::npos;
  LimitCategory cat = LimitCategory::kOther;
  auto consider = [&](const char* s, LimitCategory c) {
    size_t at = r.find(s);
    if (at != std::string::npos && (best == std::string::npos || at < best)) {
      best = at;
      cat = c;
    }
  };
  if (has("no inverse-kinematics")) return LimitCategory::kIk;
  consider("outside its limits", LimitCategory::kJointLimit);
  consider("K_l is singular", LimitCategory::kSingularity);
  consider("transmission sine", LimitCategory::kSingularity);
  consider("1/cond", LimitCategory::kSingularity);
  consider("assembly mode", LimitCategory::kAssembly);
  consider("spherical joint", LimitCategory::kSphericalJoint);
  consider("U joint lateral", LimitCategory::kUJoint);
  consider("links of different legs", LimitCategory::kClearance);
  consider("from the platform", LimitCategory::kClearance);
  return cat;
}

const char* CategoryName(LimitCategory c) {
  switch (c) {
    case LimitCategory::kIk:
      return "no IK solution";
    case LimitCategory::kJointLimit:
      return "joint limit";
    case LimitCategory::kClearance:
      return "link clearance";
    case LimitCategory::kSphericalJoint:
      return "spherical-joint angle";
    case LimitCategory::kUJoint:
      return "U-joint angle";
    case LimitCategory::kSingularity:
      return "singularity / transmission";
    case LimitCategory::kAssembly:
      return "assembly mode";
    default:
      return "other";
  }
}

std::array<float, 4> CategoryColour(LimitCategory c) {
  switch (c) {
    case LimitCategory::kIk:
      return {0.15f, 0.45f, 0.95f, 1};  // blue
    case LimitCategory::kJointLimit:
      return {0.95f, 0.2f, 0.15f, 1};  // red
    case LimitCategory::kClearance:
      return {0.1f, 0.8f, 0.25f, 1};  // green
    case LimitCategory::kSphericalJoint:
      return {0.95f, 0.8f, 0.1f, 1};  // yellow
    case LimitCategory::kUJoint:
      return {0.95f, 0.5f, 0.05f, 1};  // orange
    case LimitCategory::kSingularity:
      return {0.75f, 0.25f, 0.9f, 1};  // purple
    case LimitCategory::kAssembly:
      return {0.1f, 0.85f, 0.85f, 1};  // cyan
    default:
      return {0.8f, 0.8f, 0.8f, 1};
  }
}

std::vector<ShellPoint> ScanShell(const robot::WorkspaceAnalyzer& wa, const Pose& start,
                                  const ShellOptions& o) {
  std::vector<Eigen::Vector3d> dirs;
  dirs.emplace_back(0, 0, 1);
  dirs.emplace_back(0, 0, -1);
  for (int e = 0; e < o.elevation_rings; ++e) {
    double el = (-75.0 + 150.0 * e / std::max(1, o.elevation_rings - 1)) * M_PI / 180;
    for (int a = 0; a < o.azimuth_steps; ++a) {
      double az = 2 * M_PI * a / o.azimuth_steps;
      dirs.emplace_back(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    }
  }
  std::vector<ShellPoint> out;
  for (const auto& u : dirs) {
    auto at = [&](double t) {
      Pose p = start;
      p.p_WP_W = start.p_WP_W + t * u;
      return p;
    };
    double in = 0, outside = -1;
    for (double t = o.step_m; t <= o.max_m + 1e-12; t += o.step_m) {
      if (!wa.Reachable(at(t))) {
        outside = t;
        break;
      }
      in = t;
    }
    if (outside < 0) continue;  // no boundary within max_m along this ray
    for (int k = 0; k < 6; ++k) {
      double mid = 0.5 * (in + outside);
      (wa.Reachable(at(mid)) ? in : outside) = mid;
    }
    robot::WorkspaceReport r = wa.Check(at(outside));
    out.push_back({at(in).p_WP_W, ClassifyReason(r.reason), r.reason});
  }
  return out;
}

std::vector<NamedPose> Fig5Poses(const Pose& home) {
  const double kDeg = M_PI / 180;
  std::vector<NamedPose> v;
  Pose p = home;
  p.R_WB = robot::AxisAngle(Eigen::Vector3d::UnitX(), 90 * kDeg) * home.R_WB;
  v.push_back({"tilt90", "90 deg tilt about x", p});
  p = home;
  p.R_WB = robot::AxisAngle(Eigen::Vector3d::UnitZ(), 75 * kDeg) * home.R_WB;
  v.push_back({"torsion75", "75 deg torsion about z", p});
  p = home;
  p.p_WP_W += Eigen::Vector3d(0.26, 0, 0);
  v.push_back({"horizontal", "horizontal translation +0.26 m in x", p});
  p = home;
  p.p_WP_W += Eigen::Vector3d(0, 0, -0.15);
  v.push_back({"vertical", "vertical translation -0.15 m", p});
  return v;
}

Image TiltPolarPlot(Plotter& plotter, const robot::WorkspaceSummary& s) {
  PlotSpec spec;
  spec.title = "largest tilt per tilt-axis azimuth [deg]";
  spec.xlabel = "radius = tilt [deg]; rings 30, 60, 120";
  Series grid{"rings, spokes", {}, {}, {0.7f, 0.7f, 0.7f}};
  for (double r : {30.0, 60.0, 120.0}) {
    for (int a = 0; a <= 72; ++a) {
      grid.x.push_back(r * std::cos(a * M_PI / 36));
      grid.y.push_back(r * std::sin(a * M_PI / 36));
    }
  }
  for (int a = 0; a < 8; ++a) {  // spokes: out from the centre, along the outer ring, back
    for (int k = 0; k <= 9; ++k) {
      double ang = (a * 45 + 5 * k) * M_PI / 180;
      if (k == 0) {
        grid.x.push_back(0);
        grid.y.push_back(0);
      }
      grid.x.push_back(120 * std::cos(ang));
      grid.y.push_back(120 * std::sin(ang));
    }
    grid.x.push_back(0);
    grid.y.push_back(0);
  }
  Series paper{"paper: 90 deg", {}, {}, {0.9f, 0.2f, 0.2f}};
  for (int a = 0; a <= 72; ++a) {
    paper.x.push_back(90 * std::cos(a * M_PI / 36));
    paper.y.push_back(90 * std::sin(a * M_PI / 36));
  }
  Series b{"reachable tilt", {}, {}, {0.1f, 0.3f, 0.85f}};
  for (size_t i = 0; i <= s.azimuth_deg.size() && !s.azimuth_deg.empty(); ++i) {
    size_t k = i % s.azimuth_deg.size();
    double a = s.azimuth_deg[k] * M_PI / 180;
    b.x.push_back(s.max_tilt_deg[k] * std::cos(a));
    b.y.push_back(s.max_tilt_deg[k] * std::sin(a));
  }
  spec.series = {grid, paper, b};
  double rmax = 130;
  for (double t : s.max_tilt_deg) rmax = std::max(rmax, 1.05 * t);
  spec.xmin = spec.ymin = -rmax;
  spec.xmax = spec.ymax = rmax;
  spec.equal_aspect = true;
  spec.grid_x = spec.grid_y = 3;
  spec.xformat = spec.yformat = "%.0f";
  return plotter.Plot(spec);
}

std::vector<WrittenImage> WriteWorkspaceImages(RobotScene& rs, const std::string& dir,
                                               const robot::WorkspaceSummary& summary,
                                               const std::vector<ShellPoint>& shell) {
  std::vector<WrittenImage> written;
  Renderer& R = rs.renderer();
  const CameraSpec cam = OverviewFreeCamera();
  for (const auto& np : Fig5Poses(rs.description().home)) {
    rs.PlaceAt(np.pose);
    Image img = R.Render(rs.data(), cam, {}, {Label{np.caption}});
    std::string f = "pose_" + np.name + ".png";
    WritePng((fs::path(dir) / f).string(), img);
    written.push_back({f, np.caption + " (placed by IK, no simulation)"});
  }
  // The shell at the home orientation, robot at home.
  rs.Reset();
  std::vector<mjvGeom> dots;
  std::map<LimitCategory, int> count;
  for (const auto& sp : shell) {
    dots.push_back(SphereMarker(sp.p_W_m, 0.007, CategoryColour(sp.category)));
    ++count[sp.category];
  }
  std::vector<Label> legend{
      Label{"workspace boundary at the home orientation, by limiting criterion"}};
  int y = 8;
  for (auto it = count.rbegin(); it != count.rend(); ++it) {
    legend.push_back(LegendLabel(
        std::string(CategoryName(it->first)) + " (" + std::to_string(it->second) + " points)",
        CategoryColour(it->first), 8, y, 420, 26));
    y += 30;
  }
  struct View {
    std::string name, caption;
    CameraSpec cam;
  };
  std::vector<View> views = {
      {"shell_overview", "workspace shell, overview",
       CameraSpec::Free({0, 0, 0.45}, 1.6, -60, -25)},
      {"shell_side", "workspace shell, side view (from -y)",
       CameraSpec::Free({0, 0, 0.45}, 1.6, 90, -5)},
  };
  for (const auto& v : views) {
    Image img = R.Render(rs.data(), v.cam, dots, legend);
    std::string f = v.name + ".png";
    WritePng((fs::path(dir) / f).string(), img);
    written.push_back({f, v.caption + ": " + std::to_string(shell.size()) +
                              " boundary points along rays from home, coloured by criterion"});
  }
  Plotter plotter(720, 720);
  Image polar = TiltPolarPlot(plotter, summary);
  WritePng((fs::path(dir) / "tilt_polar.png").string(), polar);
  written.push_back(
      {"tilt_polar.png", "largest tilt per azimuth of the tilt axis (rapr workspace)"});
  return written;
}

}  // namespace rapr::render
