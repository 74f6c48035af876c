// Image tests (label `image`): golden renders compared by per-image RMS (goldens keyed by the
// OpenGL renderer string), geometric probes (what is drawn lands within 2 px of where the camera
// maths puts it; wrong cameras and poses are caught) and the wall silhouette.
//
// Refresh the goldens of this renderer (never done by CI):
//   RAPR_REFRESH_GOLDENS=1 build/tests/render/test_render "[golden]"
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "hil/render/markers.h"
#include "hil/render/report.h"
#include "hil/render/robot_scene.h"
#include "hil/render/wall_images.h"
#include "hil/sim/log_reader.h"
#include "hil/sim/runner.h"
#include "hil/sim/scenario.h"
#include "plugin/scene/mjcf_io.h"

namespace fs = std::filesystem;
using namespace rapr::render;
using rapr::robot::Pose;

namespace {

const std::string kSrc = RAPR_SOURCE_DIR_STR;
const std::string kOut = RAPR_TEST_OUT_DIR;
constexpr int kW = 320, kH = 240;
constexpr double kRmsTolerance = 4.0;  // 0..255 units over all channels

RobotScene& Scene() {
  static std::unique_ptr<RobotScene> rs =
      std::make_unique<RobotScene>(kSrc + "/scenes/rapr9.xml", "", kW, kH, 4);
  return *rs;
}

/// "llvmpipe (LLVM 15.0.6, 256 bits) | 4.5 (Compatibility Profile) Mesa 22.3.6" -> a folder name.
std::string GoldenKey() {
  std::string s = Renderer::GlRendererString(), k;
  for (char c : s) {
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '.')
      k += c;
    else if (!k.empty() && k.back() != '_')
      k += '_';
  }
  while (!k.empty() && k.back() == '_') k.pop_back();
  return k;
}

/// Compares with tests/render/golden/<key>/<name>.png; writes expected/actual/diff on a mismatch.
void CheckGolden(const std::string& name, const Image& actual) {
  const fs::path dir = fs::path(kSrc) / "tests/render/golden" / GoldenKey();
  const fs::path golden = dir / (name + ".png");
  if (const char* r = std::getenv("RAPR_REFRESH_GOLDENS"); r && std::string(r) == "1") {
    fs::create_directories(dir);
    WritePng(golden.string(), actual);
    WARN("refreshed " << golden.string());
    return;
  }
  INFO("renderer: " << Renderer::GlRendererString());
  if (!fs::exists(golden)) {
    // Another Mesa: the pixels may legitimately differ; the probes below still check geometry.
    WARN("no golden for this renderer (" << golden.string()
                                         << "); refresh with RAPR_REFRESH_GOLDENS=1");
    return;
  }
  Image expected = ReadPng(golden.string());
  REQUIRE(expected.width == actual.width);
  REQUIRE(expected.height == actual.height);
  double rms = RmsDifference(expected, actual);
  std::cout << "golden " << name << ": RMS " << rms << " (tolerance " << kRmsTolerance << ")\n";
  if (rms > kRmsTolerance) {
    fs::path mm = fs::path(kOut) / "mismatch";
    fs::create_directories(mm);
    WritePng((mm / (name + "_expected.png")).string(), expected);
    WritePng((mm / (name + "_actual.png")).string(), actual);
    WritePng((mm / (name + "_diff.png")).string(), DifferenceImage(expected, actual));
    FAIL("golden " << name << ": RMS " << rms << " > " << kRmsTolerance << "; see "
                   << (mm / (name + "_{expected,actual,diff}.png")).string());
  }
}

Pose Tilt90(const Pose& home) {
  Pose p = home;
  p.R_WB = rapr::robot::AxisAngle(Eigen::Vector3d::UnitX(), M_PI / 2) * home.R_WB;
  return p;
}

/// Centroid of the pixels brighter than `threshold` (luminance); count in *n.
Eigen::Vector2d BrightCentroid(const Image& img, int threshold, int* n) {
  double sx = 0, sy = 0;
  *n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const uint8_t* p = img.at(x, y);
      if (0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2] > threshold) {
        sx += x + 0.5;
        sy += y + 0.5;
        ++*n;
      }
    }
  return *n ? Eigen::Vector2d(sx / *n, sy / *n) : Eigen::Vector2d(NAN, NAN);
}

/// Renders one white marker at the point (nothing else of the model: geom groups and sites off).
Image RenderProbe(RobotScene& rs, const CameraSpec& cam, const Eigen::Vector3d& p) {
  Renderer& R = rs.renderer();
  mjvOption saved = R.option();
  for (int g = 0; g < mjNGROUP; ++g) R.option().geomgroup[g] = R.option().sitegroup[g] = 0;
  Image img = R.Render(rs.data(), cam, {SphereMarker(p, 0.015, {1, 1, 1, 1})});
  R.option() = saved;
  return img;
}

/// The points the probes look at, from MuJoCo's placed scene: the platform centre (platform body)
/// and the spherical-joint centres as the legs hold them (the distal links' closure anchors).
std::vector<Eigen::Vector3d> ScenePoints(RobotScene& rs) {
  const mjModel* m = rs.model();
  const mjData* d = rs.data();
  std::vector<Eigen::Vector3d> pts;
  int pb = mj_name2id(m, mjOBJ_BODY, "platform");
  pts.emplace_back(d->xpos[3 * pb], d->xpos[3 * pb + 1], d->xpos[3 * pb + 2]);
  for (int i = 1; i <= 3; ++i) {
    // Site leg<i>_S on the distal link, at S_i (the platform closure's anchor; leg 1's S is the
    // platform's ball joint in the default scene, which has no leg1_platform_closure).
    std::string site = "leg" + std::to_string(i) + "_S";
    int s = mj_name2id(m, mjOBJ_SITE, site.c_str());
    REQUIRE(s >= 0);
    pts.emplace_back(d->site_xpos[3 * s], d->site_xpos[3 * s + 1], d->site_xpos[3 * s + 2]);
  }
  return pts;
}

/// The same points from the robot model: p and s_i = p + R u_i (eq. 1).
std::vector<Eigen::Vector3d> ModelPoints(RobotScene& rs, const Pose& pose) {
  std::vector<Eigen::Vector3d> pts{pose.p_WP_W};
  for (const auto& u : rs.description().platform.u_B_m) pts.push_back(pose.p_WP_W + pose.R_WB * u);
  return pts;
}

/// Largest pixel distance between the drawn probes and the camera maths' projection of `expect`.
double ProbeError(RobotScene& rs, const CameraSpec& draw_cam, const CameraSpec& maths_cam,
                  const std::vector<Eigen::Vector3d>& drawn,
                  const std::vector<Eigen::Vector3d>& expect) {
  double worst = 0;
  for (size_t k = 0; k < drawn.size(); ++k) {
    int n = 0;
    Eigen::Vector2d c = BrightCentroid(RenderProbe(rs, draw_cam, drawn[k]), 20, &n);
    INFO("probe " << k);
    REQUIRE(n > 10);
    Eigen::Vector2d e = rs.renderer().Project(rs.data(), maths_cam, expect[k]);
    worst = std::max(worst, (c - e).norm());
  }
  return worst;
}

}  // namespace

TEST_CASE("golden: home and 90 deg tilt, overview camera", "[image][golden]") {
  RobotScene& rs = Scene();
  rs.Reset();
  CheckGolden("home_overview", rs.renderer().Render(rs.data(), CameraSpec::Scene("overview")));
  rs.PlaceAt(Tilt90(rs.description().home));
  CheckGolden("tilt90_free", rs.renderer().Render(rs.data(), OverviewFreeCamera()));
}

TEST_CASE("probes: platform and spherical-joint centres within 2 px of the camera maths",
          "[image][probe]") {
  RobotScene& rs = Scene();
  const Pose home = rs.description().home;
  for (const Pose& pose : {home, Tilt90(home)}) {
    rs.PlaceAt(pose);
    auto drawn = ScenePoints(rs);
    auto expect = ModelPoints(rs, pose);
    for (const CameraSpec& cam :
         {CameraSpec::Scene("overview"), CameraSpec::Scene("top"), OverviewFreeCamera(),
          CameraSpec::Free({0.05, -0.02, 0.5}, 0.9, 30, -40)}) {
      double err = ProbeError(rs, cam, cam, drawn, expect);
      std::cout << "probe error (camera " << (cam.scene_camera.empty() ? "free" : cam.scene_camera)
                << "): " << err << " px\n";
      CHECK(err < 2.0);
    }
  }
}

TEST_CASE("probes fail when the camera or the pose is wrong", "[image][probe]") {
  RobotScene& rs = Scene();
  const Pose home = rs.description().home;
  rs.PlaceAt(home);
  auto drawn = ScenePoints(rs);
  const CameraSpec cam = OverviewFreeCamera();
  // At 320x240 and 1.25 m, 2 px is about 5 mm at the robot. Each wrong input below moves a probe
  // by more than that.
  auto err = [&](const CameraSpec& maths, const Pose& model_pose) {
    double e = ProbeError(rs, cam, maths, drawn, ModelPoints(rs, model_pose));
    std::cout << "wrong camera/pose: probe error " << e << " px\n";
    return e;
  };
  CameraSpec off = cam;
  off.azimuth_deg += 8;  // camera maths with the azimuth off
  CHECK(err(off, home) > 2.0);
  off = cam;
  off.elevation_deg += 6;
  CHECK(err(off, home) > 2.0);
  off = cam;
  off.distance_m *= 1.08;
  CHECK(err(off, home) > 2.0);
  CHECK(err(CameraSpec::Scene("top"), home) > 2.0);  // another camera
  Pose moved = home;                                 // a pose 15 mm away from the one drawn
  moved.p_WP_W.x() += 0.015;
  CHECK(err(cam, moved) > 2.0);
  Pose tilted = home;  // a model pose tilted 10 degrees: the spherical joints move
  tilted.R_WB = rapr::robot::AxisAngle(Eigen::Vector3d::UnitY(), 10 * M_PI / 180) * home.R_WB;
  CHECK(err(cam, tilted) > 2.0);
}

TEST_CASE("the placed scene holds its closures and matches the model's legs", "[image][probe]") {
  RobotScene& rs = Scene();
  const Pose home = rs.description().home;
  for (const Pose& pose : {home, Tilt90(home)}) {
    rs.PlaceAt(pose);
    CHECK(rapr::scene::MaxConnectViolation_m(rs.model(), rs.data()) < 1e-6);
    auto drawn = ScenePoints(rs);
    auto expect = ModelPoints(rs, pose);
    for (size_t k = 0; k < drawn.size(); ++k) CHECK((drawn[k] - expect[k]).norm() < 1e-6);
  }
}

TEST_CASE("wall: silhouette of the cylinder in the top view, golden wall trace of a short run",
          "[image][golden][wall]") {
  RobotScene& rs = Scene();
  WallGeometry wall;
  wall.radius_m = 0.1;
  const CameraSpec top = WallTopCamera(wall);
  {
    // Opaque cylinder alone: its rim's half-width on the row through the centre vs the camera
    // maths.
    Renderer& R = rs.renderer();
    mjvOption saved = R.option();
    for (int g = 0; g < mjNGROUP; ++g) R.option().geomgroup[g] = R.option().sitegroup[g] = 0;
    Image img =
        R.Render(rs.data(), top, {VerticalCylinderMarker(0, 0, 0.1, 0.35, 0.65, {1, 1, 1, 1})});
    R.option() = saved;
    WritePng(kOut + "/wall_silhouette.png", img);
    Eigen::Vector2d c = R.Project(rs.data(), top, {0, 0, 0.65});
    Eigen::Vector2d rim = R.Project(rs.data(), top, {0.1, 0, 0.65});
    int row = int(c.y()), left = -1, right = -1;
    for (int x = 0; x < img.width; ++x)
      if (img.at(x, row)[0] > 20) {
        if (left < 0) left = x;
        right = x;
      }
    REQUIRE(left >= 0);
    const double half_px = 0.5 * (right + 1 - left);
    std::cout << "wall silhouette half-width " << half_px << " px, camera maths "
              << (rim - c).norm() << " px\n";
    CHECK(std::abs(half_px - (rim - c).norm()) < 2.0);
    CHECK(std::abs(0.5 * (left + right + 1) - c.x()) < 2.0);
  }
  // A short run against the wall, then its trace.
  rapr::sim::Scenario sc = rapr::sim::LoadScenario(kSrc + "/tests/render/wall_short.yaml", kSrc);
  rapr::sim::RunOptions opt;
  opt.out_dir = kOut + "/runs/wall_short";
  opt.progress = false;
  opt.log_qpos_every_n_ticks = 100;
  rapr::sim::RunResult r = rapr::sim::RunScenario(sc, opt);
  REQUIRE(r.error.empty());
  rapr::sim::LogTable log = rapr::sim::ReadLog(opt.out_dir);
  wall.centre_xy_m = sc.controller.wall.centre_xy_m;
  wall.radius_m = sc.controller.wall.radius_m;
  WallTrace tr = WallTraceFromLog(log, wall);
  // The deepest penetration of the trace is the run's metric.
  CHECK(tr.penetration_m[tr.deepest] ==
        Approx(r.metrics.at("wall_penetration_max_m")).margin(1e-6));
  CHECK(tr.penetration_m[tr.deepest] > 0);
  REQUIRE(PlaceFromLogRow(rs, log, tr.rows[tr.deepest]));
  Renderer& R = rs.renderer();
  mjvOption saved = R.option();
  R.option().flags[mjVIS_TRANSPARENT] = 1;
  Image img = R.Render(rs.data(), top, WallMarkers(tr, 0.25, 0.01, 0.06));
  R.option() = saved;
  CheckGolden("wall_trace_top", img);

  // Key frames: MuJoCo's logged qpos and the FK placement of the logged joint angles agree.
  rapr::sim::LogTable qpos = rapr::sim::ReadLog(rapr::sim::ResolveLogPath(opt.out_dir, "qpos"));
  REQUIRE(qpos.rows() > 5);
  const size_t qrow = qpos.rows() / 2;
  const double t = qpos.col("time_s")[qrow];
  size_t lrow = 0;
  while (lrow + 1 < log.rows() && log.col("time_s")[lrow] < t - 1e-9) ++lrow;
  REQUIRE(std::abs(log.col("time_s")[lrow] - t) < 1e-9);
  REQUIRE(PlaceFromLogRow(rs, log, lrow));
  const int pb = mj_name2id(rs.model(), mjOBJ_BODY, "platform");
  Eigen::Vector3d p_fk(rs.data()->xpos + 3 * pb);
  Image by_fk = R.Render(rs.data(), OverviewFreeCamera());
  std::vector<double> q(rs.model()->nq);
  for (int i = 0; i < rs.model()->nq; ++i) q[i] = qpos.col("qpos_" + std::to_string(i))[qrow];
  rs.placer().SetQpos(rs.data(), q);
  Eigen::Vector3d p_mj(rs.data()->xpos + 3 * pb);
  Image by_qpos = R.Render(rs.data(), OverviewFreeCamera());
  std::cout << "key frame at t = " << t << " s: FK placement vs logged qpos "
            << (p_fk - p_mj).norm() * 1e3 << " mm, image RMS " << RmsDifference(by_fk, by_qpos)
            << "\n";
  CHECK((p_fk - p_mj).norm() < 1e-4);
  CHECK(RmsDifference(by_fk, by_qpos) < 2.0);
  // The report of this run replays qpos.csv.
  REQUIRE(ReportCommand(opt.out_dir, "", kSrc, opt.out_dir + "/junit.xml", true, false, 320, 240) ==
          0);
  std::ifstream html(opt.out_dir + "/report.html");
  std::string text((std::istreambuf_iterator<char>(html)), {});
  CHECK(text.find("replayed from MuJoCo's qpos") != std::string::npos);
  CHECK(text.find("wall_top.png") != std::string::npos);
  std::ifstream junit(opt.out_dir + "/junit.xml");
  std::string jx((std::istreambuf_iterator<char>(junit)), {});
  CHECK(jx.find("<testcase classname=\"rapr.scenario.wall_short\" name=\"wall_force_max_N\">") !=
        std::string::npos);
}
