#include "hil/render/wall_images.h"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "hil/render/markers.h"

namespace rapr::render {

namespace fs = std::filesystem;

WallTrace WallTraceFromLog(const sim::LogTable& log, const WallGeometry& wall) {
  WallTrace tr;
  tr.wall = wall;
  const auto& t = log.col("time_s");
  const auto& x = log.col("p_true_x_m");
  const auto& y = log.col("p_true_y_m");
  const auto& z = log.col("p_true_z_m");
  const auto& fx = log.col("ft_fx_N");
  const auto& fy = log.col("ft_fy_N");
  const auto& fz = log.col("ft_fz_N");
  double best = -INFINITY;
  for (size_t r = 0; r < log.rows(); ++r) {
    Eigen::Vector3d p(x[r], y[r], z[r]);
    double pen = (p.head<2>() - wall.centre_xy_m).norm() - wall.radius_m;
    tr.t_s.push_back(t[r]);
    tr.p_W_m.push_back(p);
    tr.force_W_N.emplace_back(fx[r], fy[r], fz[r]);
    tr.penetration_m.push_back(pen);
    tr.rows.push_back(r);
    if (pen > best) {
      best = pen;
      tr.deepest = tr.t_s.size() - 1;
    }
  }
  return tr;
}

std::vector<mjvGeom> WallMarkers(const WallTrace& tr, double arrow_every_s, double m_per_N,
                                 double lift_m) {
  const Eigen::Vector3d up(0, 0, lift_m);
  std::vector<mjvGeom> g;
  const double cx = tr.wall.centre_xy_m.x(), cy = tr.wall.centre_xy_m.y();
  g.push_back(
      VerticalCylinderMarker(cx, cy, tr.wall.radius_m, 0.35, 0.65, {0.3f, 0.6f, 1.0f, 0.22f}));
  if (tr.p_W_m.empty()) return g;
  // Path: one segment per ~5 ms.
  const size_t stride = std::max<size_t>(1, tr.p_W_m.size() / 1200);
  for (size_t i = stride; i < tr.p_W_m.size(); i += stride) {
    bool out = tr.penetration_m[i] > 0;
    g.push_back(LineMarker(tr.p_W_m[i - stride] + up, tr.p_W_m[i] + up, 3,
                           out ? Rgba{0.95f, 0.15f, 0.1f, 1} : Rgba{0.1f, 0.75f, 0.2f, 1}));
  }
  double next = tr.t_s.front();
  for (size_t i = 0; i < tr.t_s.size(); ++i) {
    if (tr.t_s[i] + 1e-9 < next) continue;
    next += arrow_every_s;
    Eigen::Vector3d f = tr.force_W_N[i];
    f.z() = 0;  // the horizontal force the wall acts against
    if (f.norm() < 0.2) continue;
    g.push_back(ArrowMarker(tr.p_W_m[i] + up, tr.p_W_m[i] + up + m_per_N * f, 0.004,
                            {1.0f, 0.85f, 0.1f, 1}));
  }
  g.push_back(SphereMarker(tr.p_W_m[tr.deepest] + up, 0.01, {0.9f, 0.1f, 0.9f, 1}));
  return g;
}

CameraSpec WallTopCamera(const WallGeometry& w) {
  return CameraSpec::Free({w.centre_xy_m.x(), w.centre_xy_m.y(), 0.5}, 0.75, 90, -90);
}
CameraSpec WallSideCamera(const WallGeometry& w) {
  return CameraSpec::Free({w.centre_xy_m.x() + 0.05, w.centre_xy_m.y(), 0.45}, 1.0, 90, -12);
}

bool PlaceFromLogRow(RobotScene& rs, const sim::LogTable& log, size_t row) {
  auto names = robot::JointNames(rs.description());
  robot::Vector9d q;
  for (int k = 0; k < 9; ++k) q[k] = log.col("q_true_" + names[k] + "_rad")[row];
  rs.Reset();
  return rs.placer().PlaceByFk(rs.data(), q);
}

std::vector<WrittenImage> WriteWallImages(RobotScene& rs, Plotter& plotter,
                                          const sim::LogTable& log, const WallTrace& tr,
                                          const std::string& dir) {
  std::vector<WrittenImage> out;
  if (tr.p_W_m.empty()) throw RenderError(log.path + ": no rows");
  const size_t row = tr.rows[tr.deepest];
  PlaceFromLogRow(rs, log, row);
  Renderer& R = rs.renderer();
  char buf[200];
  std::snprintf(buf, sizeof buf, "deepest penetration %.1f mm at t = %.2f s (magenta)",
                tr.penetration_m[tr.deepest] * 1000, tr.t_s[tr.deepest]);
  std::vector<Label> labels{Label{buf}};
  struct Key {
    const char* text;
    Rgba rgba;
  } keys[] = {{"path inside the wall", {0.1f, 0.75f, 0.2f, 1}},
              {"path outside the wall", {0.95f, 0.15f, 0.1f, 1}},
              {"handle force, 1 cm per N", {1.0f, 0.85f, 0.1f, 1}},
              {"deepest penetration", {0.9f, 0.1f, 0.9f, 1}}};
  int y = 8;
  for (const auto& k : keys) {
    labels.push_back(LegendLabel(k.text, k.rgba, 8, y, 260, 24));
    y += 28;
  }
  mjvOption saved = R.option();
  R.option().flags[mjVIS_TRANSPARENT] = 1;
  struct V {
    const char* file;
    CameraSpec cam;
    const char* caption;
    double lift_m;
  } views[] = {{"wall_top.png", WallTopCamera(tr.wall),
                "virtual wall, top view (path drawn 6 cm above the platform)", 0.06},
               {"wall_side.png", WallSideCamera(tr.wall), "virtual wall, side view (from -y)", 0}};
  for (const auto& v : views) {
    Image img = R.Render(rs.data(), v.cam, WallMarkers(tr, 0.25, 0.01, v.lift_m), labels);
    WritePng((fs::path(dir) / v.file).string(), img);
    out.push_back({v.file, std::string(v.caption) +
                               ": cylinder (transparent blue), path green inside / red outside, "
                               "force arrows, robot at the deepest penetration"});
  }
  R.option() = saved;
  PlotSpec ps;
  ps.title = "horizontal handle force |F_xy| [N]";
  ps.xlabel = "penetration beyond the wall [mm] (< 0: inside)";
  Series in{"inside the wall", {}, {}, {0.1f, 0.65f, 0.2f}};
  Series outside{"outside the wall", {}, {}, {0.9f, 0.15f, 0.1f}};
  for (size_t i = 0; i < tr.t_s.size(); ++i) {
    double f = tr.force_W_N[i].head<2>().norm();
    Series& s = tr.penetration_m[i] > 0 ? outside : in;
    s.x.push_back(tr.penetration_m[i] * 1000);
    s.y.push_back(f);
  }
  ps.series = {};
  if (!in.x.empty()) ps.series.push_back(in);
  if (!outside.x.empty()) ps.series.push_back(outside);
  Image plot = plotter.Plot(ps);
  WritePng((fs::path(dir) / "wall_force_penetration.png").string(), plot);
  out.push_back({"wall_force_penetration.png", "handle force against penetration"});
  return out;
}

}  // namespace rapr::render
