// The MuJoCo HIL plugin and the scenario runner: configuration, the tick's contract (no allocation,
// one cycle of latency, encoder quantisation), scenario validation and logs.
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "hil/sim/runner.h"
#include "plugin/mujoco/plant_probe.h"
#include "plugin/mujoco/rapr_plugin.h"
#include "plugin/scene/mjcf_io.h"
#include "plugin/scene/scene_generator.h"
#include "tests/common/alloc_counter.h"

namespace {

namespace fs = std::filesystem;
const std::string kSrc = RAPR_SOURCE_DIR;
const std::string kScene = kSrc + "/scenes/rapr9.xml";

// Counts MuJoCo's own heap allocations (mju_malloc goes through mju_user_malloc when set).
thread_local long g_mj_mallocs = 0;
void* CountingMalloc(size_t n) {
  ++g_mj_mallocs;
  return std::aligned_alloc(64, (n + 63) / 64 * 64);
}
void CountingFree(void* p) { std::free(p); }

struct Sim {
  mjModel* m = nullptr;
  mjData* d = nullptr;
  rapr_plugin* p = nullptr;
  Sim() {
    char err[1000];
    m = mj_loadXML(kScene.c_str(), nullptr, err, sizeof err);
    REQUIRE(m != nullptr);
    d = mj_makeData(m);
  }
  ~Sim() {
    rapr_plugin_destroy(p);
    mj_deleteData(d);
    mj_deleteModel(m);
  }
  rapr_plugin* Create(char* err, int n) {
    p = rapr_plugin_create(m, d, (kSrc + "/scenes").c_str(), nullptr, err, n);
    return p;
  }
};

std::string WriteTemp(const std::string& name, const std::string& text) {
  fs::path dir = fs::temp_directory_path() / "rapr_test_plugin";
  fs::create_directories(dir);
  fs::path p = dir / name;
  std::ofstream(p) << text;
  return p.string();
}

}  // namespace

TEST_CASE("plugin: created from the committed scene's <custom> config, one instance per process",
          "[plugin]") {
  Sim a;
  char err[512] = "";
  REQUIRE(a.Create(err, sizeof err) != nullptr);
  REQUIRE(mjcb_control != nullptr);
  Sim b;
  char err2[512] = "";
  REQUIRE(b.Create(err2, sizeof err2) == nullptr);
  CHECK(std::string(err2).find("another instance") != std::string::npos);
  rapr_plugin_destroy(a.p);
  a.p = nullptr;
  CHECK(mjcb_control == nullptr);
  REQUIRE(b.Create(err2, sizeof err2) != nullptr);
}

TEST_CASE("plugin: bad configuration returns null with a reason", "[plugin]") {
  Sim s;
  char err[512] = "";
  s.m->opt.timestep = 0.001;  // != period 500 us / 1 substep
  REQUIRE(s.Create(err, sizeof err) == nullptr);
  CHECK(std::string(err).find("timestep") != std::string::npos);

  // A model without the robot's joints.
  std::string xml =
      "<mujoco><worldbody><body><joint name='j' type='hinge'/><geom "
      "size='.1'/></body></worldbody></mujoco>";
  char e2[1000];
  std::string path = WriteTemp("nojoints.xml", xml);
  mjModel* m = mj_loadXML(path.c_str(), nullptr, e2, sizeof e2);
  REQUIRE(m != nullptr);
  mjData* d = mj_makeData(m);
  rapr::plugin::PluginConfig cfg;
  cfg.robot_file = kSrc + "/scenes/robot/rapr9.yaml";
  cfg.period_us = static_cast<int>(std::lround(m->opt.timestep * 1e6));
  std::string why;
  REQUIRE(rapr::plugin::CreateInstalled(m, d, cfg, nullptr, &why) == nullptr);
  CHECK(why.find("q11") != std::string::npos);
  mj_deleteData(d);
  mj_deleteModel(m);
}

TEST_CASE("plugin: a YAML file overrides the <custom> config, its unknown keys are refused",
          "[plugin]") {
  Sim s;
  std::string err;
  std::string good = WriteTemp("override.yaml", "velocity_filter_hz: 123\nlatency_cycles: 0\n");
  auto cfg = rapr::plugin::PluginConfig::FromModel(s.m, kSrc + "/scenes", good.c_str(), &err);
  REQUIRE(cfg != nullptr);
  CHECK(cfg->velocity_filter_hz == 123);
  CHECK(cfg->latency_cycles == 0);
  CHECK(cfg->period_us == 500);  // from <custom>
  CHECK(cfg->robot_file.find("rapr9.yaml") != std::string::npos);
  std::string bad = WriteTemp("override_bad.yaml", "velocity_filter: 123\n");
  CHECK(rapr::plugin::PluginConfig::FromModel(s.m, kSrc + "/scenes", bad.c_str(), &err) == nullptr);
  CHECK(err.find("unknown key 'velocity_filter'") != std::string::npos);
  std::string missing = WriteTemp("override_robot.yaml", "robot_file: /nonexistent/robot.yaml\n");
  CHECK(rapr::plugin::PluginConfig::FromModel(s.m, kSrc + "/scenes", missing.c_str(), &err) == nullptr);
  CHECK(err.find("robot file not found") != std::string::npos);
}

TEST_CASE("plugin: the tick allocates nothing after warm-up, C++ or MuJoCo", "[plugin][alloc]") {
  Sim s;
  char err[512] = "";
  REQUIRE(s.Create(err, sizeof err) != nullptr);
  for (int k = 0; k < 200; ++k) mj_step(s.m, s.d);  // warm-up
  mju_user_malloc = CountingMalloc;
  mju_user_free = CountingFree;
  g_mj_mallocs = 0;
  rapr::test::AllocationCounter guard;
  for (int k = 0; k < 4000; ++k) mj_step(s.m, s.d);
  const auto cpp = guard.count();
  const long mj = g_mj_mallocs;
  mju_user_malloc = nullptr;
  mju_user_free = nullptr;
  CHECK(cpp == 0);
  CHECK(mj == 0);
  CHECK(rapr_plugin_ticks(s.p) == 4200);
  CHECK((rapr::plugin::Instance(s.p)->last_tick().controller_flags & rapr::control::kFlagFault) ==
        0);
}

TEST_CASE("plugin: one cycle of latency and quantised encoders", "[plugin]") {
  Sim s;
  char err[512] = "";
  REQUIRE(s.Create(err, sizeof err) != nullptr);
  auto* P = rapr::plugin::Instance(s.p);
  const double count_rad = 2 * M_PI / ((1 << 20) * P->robot().actuation.belt_ratio);
  std::array<double, 9> prev_cmd{};
  for (int k = 0; k < 300; ++k) {
    mj_step(s.m, s.d);
    const auto& r = P->last_tick();
    for (int j = 0; j < 9; ++j) {
      // What the drives apply this step is what the controller commanded one tick earlier.
      REQUIRE_THAT(r.tau_applied_Nm[j], Catch::Matchers::WithinAbs(prev_cmd[j], 1e-12));
      // The SGD7S's quantiser (drives/encoder.h) floors: q - 1 count < q_meas <= q.
      REQUIRE(r.q_meas_rad[j] <= r.q_true_rad[j] + 1e-15);
      REQUIRE(r.q_meas_rad[j] > r.q_true_rad[j] - count_rad - 1e-15);
    }
    prev_cmd = r.tau_cmd_Nm;
  }
  // Not a trivially zero command: the controller holds the platform's weight.
  double sum = 0;
  for (double t : prev_cmd) sum += std::abs(t);
  CHECK(sum > 1.0);
}

TEST_CASE("scenario: malformed files name the key and the line", "[scenario][unit]") {
  auto expect = [&](const std::string& body, const std::string& needle) {
    std::string p = WriteTemp("bad.yaml", body);
    try {
      rapr::sim::LoadScenario(p, kSrc);
      FAIL("no error for: " << body);
    } catch (const rapr::sim::ScenarioError& e) {
      INFO(e.what());
      CHECK(std::string(e.what()).find(needle) != std::string::npos);
      CHECK(std::string(e.what()).find(p) != std::string::npos);
    }
  };
  const std::string ok = "name: t\nphases:\n  - mode: collaborative\n    duration_s: 0.1\n";
  expect(ok + "colour: red\n", "'colour': unknown key");
  expect("name: t\nphases:\n  - mode: sideways\n    duration_s: 1\n", "phases[0].mode");
  expect("name: t\nphases:\n  - mode: task\n    duration_s: abc\n", "phases[0].duration_s");
  expect(
      "name: t\nphases:\n  - mode: task\n    duration_s: 3\n    trajectory:\n      - move: {tilt: "
      "{azimuth_deg: 0, angle_deg: 175}, duration_s: 1}\n",
      "phases[0].trajectory[0].move': target not reachable");
  expect(ok + "assertions:\n  speed_of_light: {max: 1}\n", "assertions.speed_of_light");
  expect("name: t\nphases: [\n", "malformed YAML");
  rapr::sim::Scenario s = rapr::sim::LoadScenario(WriteTemp("ok.yaml", ok), kSrc);
  CHECK(s.phases.size() == 1);
}

TEST_CASE("scenario: the log has one complete row per tick with named units", "[scenario][unit]") {
  std::string p = WriteTemp("short.yaml",
                            "name: short\nphases:\n  - mode: collaborative\n    duration_s: 0.05\n"
                            "  - mode: task\n    duration_s: 0.05\n    trajectory:\n"
                            "      - move: {offset_m: [0.01, 0, 0], duration_s: 0.05}\n");
  rapr::sim::Scenario sc = rapr::sim::LoadScenario(p, kSrc);
  rapr::sim::RunOptions opt;
  opt.out_dir = (fs::temp_directory_path() / "rapr_test_plugin" / "short_run").string();
  opt.progress = false;
  rapr::sim::RunResult r = rapr::sim::RunScenario(sc, opt);
  REQUIRE(r.error.empty());
  REQUIRE(r.completed);
  CHECK(r.ticks == 200);
  std::ifstream f(r.log_path);
  std::string header, line;
  REQUIRE(std::getline(f, header));
  CHECK(header.find("tau_cmd_q11_Nm") != std::string::npos);
  CHECK(header.find("p_true_x_m") != std::string::npos);
  auto cols = [](const std::string& s) { return std::count(s.begin(), s.end(), ',') + 1; };
  int rows = 0;
  while (std::getline(f, line)) {
    REQUIRE(cols(line) == cols(header));
    ++rows;
  }
  CHECK(rows == 200);
  CHECK(fs::exists(fs::path(opt.out_dir) / "log.json"));
  CHECK(fs::exists(fs::path(opt.out_dir) / "metrics.json"));
  std::ifstream md(fs::path(opt.out_dir) / "report.md");
  std::stringstream report;
  report << md.rdbuf();
  CHECK(report.str().find("# rapr run: short") != std::string::npos);
  CHECK(report.str().find("| ticks | 200 |") != std::string::npos);
}

TEST_CASE("plant probe: BodyAcceleration (cacc) equals a freejoint's qacc", "[plugin]") {
  // The ball-mounted platform has no freejoint: hil/sim/plant_half reads its acceleration from
  // MuJoCo's cacc (plugin::BodyAcceleration). On the freejoint formulation both are available.
  const rapr::robot::RobotDescription desc =
      rapr::robot::LoadRobotDescription(kSrc + "/scenes/robot/rapr9.yaml");
  rapr::scene::SceneOptions o;
  o.platform_mount = rapr::scene::PlatformMount::kFreeJoint;
  o.handle_ft_sensors =
      true;  // MuJoCo's own cacc of the step (its F/T sensors make mj_step compute it)
  std::string err;
  mjModel* m = rapr::scene::LoadMjcfString(rapr::scene::GenerateMjcf(desc, o), "free", &err);
  REQUIRE(m != nullptr);
  mjData* d = mj_makeData(m);
  const int body = mj_name2id(m, mjOBJ_BODY, "platform");
  const int dof = m->jnt_dofadr[mj_name2id(m, mjOBJ_JOINT, "platform_free")];
  double worst = 0, peak = 0;
  for (int s = 0; s < 400; ++s) {
    for (int k = 0; k < 9; ++k) d->ctrl[k] = 0.6 + 0.5 * std::sin(0.02 * s + k);
    mj_step(m, d);
    const rapr::robot::Vector6d A = rapr::plugin::BodyAcceleration(m, d, body);
    Eigen::Map<const rapr::plugin::RowMajor3> R(d->xmat + 9 * body);
    rapr::robot::Vector6d Q;
    Q.head<3>() = Eigen::Map<const Eigen::Vector3d>(d->qacc + dof);
    Q.tail<3>() = R * Eigen::Map<const Eigen::Vector3d>(d->qacc + dof + 3);
    worst = std::max(worst, (A - Q).cwiseAbs().maxCoeff());
    peak = std::max(peak, Q.cwiseAbs().maxCoeff());
  }
  std::printf("[plugin] BodyAcceleration vs freejoint qacc: max |diff| %.3g (peak %.3g)\n", worst,
              peak);
  CHECK(peak > 1.0);  // it accelerated
  CHECK(worst < 1e-6 * peak);
  mj_deleteData(d);
  mj_deleteModel(m);
}
