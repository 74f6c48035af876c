// `rapr render pose|workspace|wall`: offscreen images of the robot (OSMesa + MuJoCo's renderer).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>

#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include "hil/cli/command_registry.h"
#include "hil/render/robot_scene.h"
#include "hil/render/wall_images.h"
#include "hil/render/workspace_images.h"
#include "hil/sim/scenario.h"
#include "plugin/robot/workspace_scan.h"

namespace rapr::cli {
namespace {

namespace fs = std::filesystem;
using render::CameraSpec;
using render::Renderer;
using render::RenderError;

struct ViewOptions {
  std::string scene, robot, camera = "overview";
  std::vector<double> lookat;
  double distance = -1, azimuth = -60, elevation = -22;
  int width = 640, height = 480, samples = 4;
  bool shadows = false;
};

void AddViewOptions(CLI::App* sub, ViewOptions* v) {
  sub->add_option("--scene", v->scene, "MJCF scene (default scenes/rapr9.xml)");
  sub->add_option("--robot", v->robot, "Robot file (default: the scene's rapr_robot_file)");
  sub->add_option("--camera", v->camera,
                  "Camera: a scene camera (overview, top) or 'free' (--lookat, --distance, "
                  "--azimuth, --elevation)");
  sub->add_option("--lookat", v->lookat, "Free camera: look-at point x y z (m)")->expected(3);
  sub->add_option("--distance", v->distance, "Free camera: distance (m)");
  sub->add_option("--azimuth", v->azimuth, "Free camera: azimuth (deg)");
  sub->add_option("--elevation", v->elevation, "Free camera: elevation (deg, negative looks down)");
  sub->add_option("--width", v->width, "Image width (px)")->check(CLI::Range(16, 8192));
  sub->add_option("--height", v->height, "Image height (px)")->check(CLI::Range(16, 8192));
  sub->add_option("--samples", v->samples, "Multisampling samples (0 = off)")
      ->check(CLI::Range(0, 16));
  sub->add_flag("--shadows", v->shadows, "Shadows and floor reflection (3-5x slower on llvmpipe)");
}

CameraSpec CameraFrom(const ViewOptions& v) {
  if (v.camera != "free") return CameraSpec::Scene(v.camera);
  CameraSpec c = render::OverviewFreeCamera();
  if (v.lookat.size() == 3) c.lookat_W_m = Eigen::Vector3d(v.lookat[0], v.lookat[1], v.lookat[2]);
  if (v.distance > 0) c.distance_m = v.distance;
  c.azimuth_deg = v.azimuth;
  c.elevation_deg = v.elevation;
  return c;
}

std::string SceneOrDefault(const ViewOptions& v) {
  return v.scene.empty() ? SourceDir() + "/scenes/rapr9.xml" : v.scene;
}

/// Creates `dir` (and parents) and checks it is writable. @throws Exit (code 2) naming the folder.
void EnsureWritableDir(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  fs::path probe = fs::path(dir) / ".rapr_write_probe";
  FILE* f = ec ? nullptr : std::fopen(probe.c_str(), "wb");
  if (!f)
    throw Exit{kExitBadInput, dir + ": cannot write into this folder (" +
                                  (ec ? ec.message() : std::string(std::strerror(errno))) +
                                  "): choose a writable --out"};
  std::fclose(f);
  fs::remove(probe, ec);
}

template <typename F>
int Guard(F&& f) {
  try {
    return f();
  } catch (const RenderError& e) {
    throw Exit{kExitInternal, std::string("render: ") + e.what()};
  }
}

double MedianMs(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

/// `rapr bench render`: a 640x480 frame of the scene (4x multisampling) rendered, read back and
/// PNG-encoded and written, against the readback alone, measured in the same run (medians).
int BenchRender(int scale) {
  using clk = std::chrono::steady_clock;
  auto ms = [](clk::time_point a, clk::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  try {
    render::RobotScene rs(SourceDir() + "/scenes/rapr9.xml", "", 640, 480, 4);
    rs.PlaceAt(render::Fig5Poses(rs.description().home)[0].pose);
    render::Renderer& R = rs.renderer();
    const CameraSpec cam = CameraSpec::Scene("overview");
    const std::string png = (fs::temp_directory_path() / "rapr_bench_render.png").string();
    const int n = std::max(5, 30 * scale);
    std::vector<double> readback, draw, full, encode;
    size_t bytes = 0;
    for (int i = 0; i < n + 2; ++i) {
      auto t0 = clk::now();
      R.RenderNoReadback(rs.data(), cam);
      auto t1 = clk::now();
      render::Image img = R.ReadBack();
      auto t2 = clk::now();
      render::WritePng(png, img);
      auto t3 = clk::now();
      render::Image again = R.ReadBack();  // the baseline: readback alone, same buffer
      auto t4 = clk::now();
      bytes = fs::file_size(png);
      if (i < 2) continue;  // warm-up
      draw.push_back(ms(t0, t1));
      encode.push_back(ms(t2, t3));
      full.push_back(ms(t0, t3));
      readback.push_back(ms(t3, t4));
    }
    fs::remove(png);
    std::string load;
    if (FILE* f = std::fopen("/proc/loadavg", "r")) {
      char buf[64] = {0};
      if (std::fgets(buf, sizeof buf, f)) load = std::string(buf).substr(0, 14);
      std::fclose(f);
    }
    const double rb = MedianMs(readback), f = MedianMs(full);
    std::cout << std::fixed << std::setprecision(2) << "render bench (" << n
              << " frames, 640x480, 4x multisampling, scene camera 'overview', 90 deg tilt; "
              << Renderer::GlRendererString() << "; load average " << load << ")\n"
              << "  readback alone (mjr_readPixels + row flip) " << rb << " ms   (baseline)\n"
              << "  draw (mjv_updateScene + mjr_render + glFinish) " << MedianMs(draw) << " ms\n"
              << "  PNG encode + write (libpng level 2, SUB filter, " << bytes / 1024 << " KiB) "
              << MedianMs(encode) << " ms\n"
              << "  full frame: draw + readback + PNG " << f << " ms  = " << std::setprecision(1)
              << (rb > 0 ? f / rb : 0)
              << "x the readback alone  (target <= 50 ms: " << (f <= 50 ? "met" : "NOT met")
              << ")\n";
    return kExitOk;
  } catch (const RenderError& e) {
    std::cerr << "rapr: bench render: " << e.what() << "\n";
    return kExitInternal;
  }
}

BenchRegistrar bench_render("render",
                            "offscreen frame 640x480: draw + readback + PNG vs readback alone",
                            BenchRender);

CommandRegistrar reg(60, [](CLI::App& app, int* exit_code) {
  auto* sub = app.add_subcommand("render",
                                 "Offscreen images (OSMesa, no display): poses, the "
                                 "workspace, the virtual wall of a run");
  sub->require_subcommand(1);

  // ---- render pose
  {
    auto* p =
        sub->add_subcommand("pose", "The robot at a platform pose, placed by IK (no simulation)");
    auto v = std::make_shared<ViewOptions>();
    auto pos = std::make_shared<std::vector<double>>();
    auto quat = std::make_shared<std::vector<double>>();
    auto tilt = std::make_shared<double>(0), tilt_az = std::make_shared<double>(0);
    auto torsion = std::make_shared<double>(0);
    auto out = std::make_shared<std::string>("pose.png");
    AddViewOptions(p, v.get());
    p->add_option("--position", *pos, "Platform position x y z (m; default home)")->expected(3);
    p->add_option("--quaternion", *quat, "Platform orientation w x y z (default home)")
        ->expected(4);
    p->add_option("--tilt", *tilt, "Tilt (deg) about the horizontal axis at --tilt-azimuth");
    p->add_option("--tilt-azimuth", *tilt_az, "Azimuth of the tilt axis (deg)");
    p->add_option("--torsion", *torsion, "Torsion about the vertical (deg)");
    p->add_option("--out", *out, "PNG file");
    p->callback([=]() {
      *exit_code = Guard([&] {
        render::RobotScene rs(SceneOrDefault(*v), v->robot, v->width, v->height, v->samples);
        rs.renderer().SetShadowsAndReflection(v->shadows);
        robot::Pose pose = rs.description().home;
        if (pos->size() == 3) pose.p_WP_W = Eigen::Vector3d((*pos)[0], (*pos)[1], (*pos)[2]);
        if (quat->size() == 4) {
          Eigen::Vector4d q((*quat)[0], (*quat)[1], (*quat)[2], (*quat)[3]);
          if (!(q.norm() > 1e-9) || !q.allFinite())
            throw Exit{kExitBadInput,
                       "render pose: --quaternion must be a non-zero finite quaternion"};
          pose.R_WB = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
        }
        if (!pose.p_WP_W.allFinite() || !std::isfinite(*tilt) || !std::isfinite(*torsion) ||
            !std::isfinite(*tilt_az))
          throw Exit{kExitBadInput, "render pose: non-finite pose"};
        const double kDeg = M_PI / 180;
        pose.R_WB = robot::AxisAngle(Eigen::Vector3d::UnitZ(), *torsion * kDeg) * pose.R_WB;
        pose.R_WB = robot::AxisAngle(
                        Eigen::Vector3d(std::cos(*tilt_az * kDeg), std::sin(*tilt_az * kDeg), 0),
                        *tilt * kDeg) *
                    pose.R_WB;
        robot::Vector9d q;
        robot::IkStatus s = rs.kinematics().InverseKinematics(pose, &q);
        if (s != robot::IkStatus::kOk) {
          std::cerr << "rapr: render pose: no inverse-kinematics solution (" << robot::ToString(s)
                    << ")\n";
          return int(kExitFailed);
        }
        double viol = rs.placer().Place(rs.data(), pose, q);
        fs::path op(*out);
        if (op.has_parent_path()) EnsureWritableDir(op.parent_path().string());
        render::Image img = rs.renderer().Render(rs.data(), CameraFrom(*v));
        render::WritePng(*out, img);
        std::cout << "wrote " << *out << " (" << img.width << "x" << img.height
                  << "), closure violation " << std::setprecision(3) << viol * 1e6 << " um\n";
        return int(kExitOk);
      });
    });
  }

  // ---- render wall
  {
    auto* w = sub->add_subcommand(
        "wall", "Virtual-wall images of a run (top and side views, force against penetration)");
    auto v = std::make_shared<ViewOptions>();
    auto dir = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    AddViewOptions(w, v.get());
    w->add_option("run_dir", *dir, "Run directory of a virtual-wall scenario")->required();
    w->add_option("--out", *out, "Output folder (default RUN_DIR/report_images)");
    w->callback([=]() {
      *exit_code = Guard([&] {
        const std::string od = out->empty() ? (fs::path(*dir) / "report_images").string() : *out;
        sim::LogTable log;
        sim::Scenario sc;
        try {
          log = sim::ReadLog(*dir);
          std::ifstream side(fs::path(*dir) / "log.json");
          nlohmann::json j = nlohmann::json::parse(side, nullptr, false);
          if (j.is_discarded() || !j.contains("scenario_file"))
            throw Exit{kExitBadInput, *dir + "/log.json: missing or without scenario_file"};
          sc = sim::LoadScenario(j["scenario_file"].get<std::string>(), SourceDir());
        } catch (const sim::LogReadError& e) {
          throw Exit{kExitBadInput, e.what()};
        } catch (const sim::ScenarioError& e) {
          throw Exit{kExitBadInput, e.what()};
        }
        EnsureWritableDir(od);
        render::RobotScene rs(SceneOrDefault(*v), v->robot, v->width, v->height, v->samples);
        rs.renderer().SetShadowsAndReflection(v->shadows);
        render::WallGeometry g;
        g.centre_xy_m = sc.controller.wall.centre_xy_m;
        g.radius_m = sc.controller.wall.radius_m;
        render::WallTrace tr = render::WallTraceFromLog(log, g);
        render::Plotter pl(900, 450);
        for (const auto& f : render::WriteWallImages(rs, pl, log, tr, od))
          std::cout << "wrote " << (fs::path(od) / f.file).string() << "  (" << f.caption << ")\n";
        return int(kExitOk);
      });
    });
  }

  // ---- render workspace
  {
    auto* w = sub->add_subcommand(
        "workspace",
        "Fig. 5's four poses, the workspace shell coloured by the limiting criterion "
        "and the tilt-per-azimuth polar plot");
    auto v = std::make_shared<ViewOptions>();
    auto out = std::make_shared<std::string>("workspace");
    auto rays = std::make_shared<int>(36);
    AddViewOptions(w, v.get());
    w->add_option("--out", *out, "Output folder");
    w->add_option("--rays", *rays, "Shell rays per elevation ring")->check(CLI::Range(4, 360));
    w->callback([=]() {
      *exit_code = Guard([&] {
        EnsureWritableDir(*out);
        render::RobotScene rs(SceneOrDefault(*v), v->robot, v->width, v->height, v->samples);
        rs.renderer().SetShadowsAndReflection(v->shadows);
        robot::WorkspaceAnalyzer wa(rs.kinematics());
        robot::WorkspaceSummary summary = robot::ScanWorkspace(wa, rs.description().home);
        render::ShellOptions so;
        so.azimuth_steps = *rays;
        auto shell = render::ScanShell(wa, rs.description().home, so);
        auto files = render::WriteWorkspaceImages(rs, *out, summary, shell);
        for (const auto& f : files)
          std::cout << "wrote " << (fs::path(*out) / f.file).string() << "  (" << f.caption
                    << ")\n";
        return int(kExitOk);
      });
    });
  }
});

}  // namespace
}  // namespace rapr::cli
