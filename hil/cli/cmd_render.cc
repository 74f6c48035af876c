// `rapr render pose|workspace|wall`: offscreen images of the robot (OSMesa + MuJoCo's renderer).
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>

#include <cstring>
#include "hil/cli/command_registry.h"
#include "hil/render/robot_scene.h"
#include "hil/render/workspace_images.h"
#include "plugin/robot/workspace_scan.h"

namespace rapr::cli {
namespace {

namespace fs = std::filesystem;
using render::CameraSpec;
using render::RenderError;

struct ViewOptions {
  std::string scene, robot, camera = "overview";
  std::vector<double> lookat;
  double distance = -1, azimuth = -60, elevation = -22;
  int width = 640, height = 480, samples = 4;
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
        robot::Pose pose = rs.description().home;
        if (pos->size() == 3) pose.p_WP_W = Eigen::Vector3d((*pos)[0], (*pos)[1], (*pos)[2]);
        if (quat->size() == 4) {
          Eigen::Vector4d q((*quat)[0], (*quat)[1], (*quat)[2], (*quat)[3]);
          if (!(q.norm() > 1e-9) || !q.allFinite())
            throw Exit{kExitBadInput,
                       "render pose: --quaternion must be a non-zero finite quaternion"};
          pose.R_WB = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
        }
        if (!pose.p_WP_W.allFinite() || !std::isfinite(*tilt) || !std::isfinite(*torsion))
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
