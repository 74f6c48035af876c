// `rapr bench hil`: the scene's bare mj_step cost against the full HIL tick (encoders, controller,
// drives, mj_step), measured in the same run in interleaved batches, once with the ideal drives and
// once with the nine emulated CANopen drives and the master; the ratio, the real-time factor and
// MuJoCo heap allocations per tick (the C++ side is proven allocation-free in test_plugin).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <functional>
#include <iomanip>
#include <iostream>
#include <stdexcept>
#include <vector>

#include "drives/canopen_drive_system.h"
#include "hil/cli/cmd_bench_options.h"
#include "hil/cli/command_registry.h"
#include "plugin/mujoco/hil_plugin.h"
#include "plugin/mujoco/rapr_plugin.h"
#include "plugin/robot/robot_description.h"
#include "plugin/scene/mjcf_io.h"
#include "plugin/scene/motion_study.h"
#include "plugin/scene/scene_generator.h"
#include "plugin/tick/drive_config.h"

namespace rapr::cli {
namespace {

long g_mallocs = 0;
void* CountingMalloc(size_t n) {
  ++g_mallocs;
  return std::aligned_alloc(64, (n + 63) / 64 * 64);
}

// This thread's CPU time, us: on this shared machine (load average ~20 at times) the time the
// thread is descheduled is not the code's cost; both sides of every ratio are timed the same way.
double ThreadCpuUs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e6 * static_cast<double>(ts.tv_sec) + 1e-3 * static_cast<double>(ts.tv_nsec);
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// The plant's formulations side by side (issue 13): the 2g motion of plugin/scene/motion_study.h
// on each, interleaved rounds; closure error, FK error and mj_step cost (thread CPU time), each
// cost as the median of the per-round ratios to the formulation before issue 13 (freejoint, 1e-10).
int BenchFormulations(int scale) {
  const std::string robot_file = SourceDir() + "/scenes/robot/rapr9.yaml";
  const std::string shipped = SourceDir() + "/scenes/rapr9.xml";
  robot::RobotDescription desc;
  try {
    desc = robot::LoadRobotDescription(robot_file);
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return kExitInternal;
  }
  struct Variant {
    std::string name;
    mjModel* m = nullptr;
    mjData* d = nullptr;
    scene::MotionStudyResult first;
    std::vector<double> step_us, ratio;           // tracked, each step timed
    std::vector<double> replay_us, replay_ratio;  // open-loop replay, timed as one batch
  };
  std::vector<Variant> vs;
  // `edit` (optional) rewrites the generated MJCF for a lever the generator has no option for.
  auto add = [&](const std::string& name, const scene::SceneOptions& o,
                 const std::function<std::string(std::string)>& edit = nullptr) {
    std::string err;
    Variant v;
    v.name = name;
    std::string xml = scene::GenerateMjcf(desc, o);
    if (edit) xml = edit(xml);
    v.m = scene::LoadMjcfString(xml, name, &err);
    if (!v.m) throw std::runtime_error(err);
    vs.push_back(std::move(v));
  };
  auto replace = [](const std::string& from, const std::string& to) {
    return [from, to](std::string xml) {
      const size_t at = xml.find(from);
      if (at == std::string::npos)
        throw std::runtime_error("bench hil: no '" + from + "' in the MJCF");
      return xml.replace(at, from.size(), to);
    };
  };
  // Variations of one option set: mount, tolerance, dmin (= the closures' impedance at um
  // violations), dense Jacobian, collision detection off.
  using scene::PlatformMount;
  auto with = [](scene::SceneOptions o, PlatformMount mount, double tol, double dmin, bool dense,
                 bool no_contact) {
    o.platform_mount = mount;
    o.solver_tolerance = tol;
    o.closure_solimp[0] = dmin;
    o.closure_solimp[1] = std::max(dmin, o.closure_solimp[1]);
    o.jacobian_dense = dense;
    o.disable_contact = no_contact;
    return o;
  };
  const scene::SceneOptions before = scene::BeforeIssue13Options();
  const PlatformMount kFree = PlatformMount::kFreeJoint, kBall = PlatformMount::kBallOnLeg1Distal;
  try {
    add("before: free + 3 connects, solimp 0.99, tol 1e-10", before);
    add("free, tol 1e-8", with(before, kFree, 1e-8, 0.99, false, false));
    add("free, contact off", with(before, kFree, 1e-10, 0.99, false, true));
    add("ball on leg1_distal, tol 1e-10", with(before, kBall, 1e-10, 0.99, false, false));
    add("ball, tol 1e-8", with(before, kBall, 1e-8, 0.99, false, false));
    add("ball, tol 1e-6", with(before, kBall, 1e-6, 0.99, false, false));
    add("ball, dense Jacobian", with(before, kBall, 1e-10, 0.99, true, false));
    add("ball, solimp 0.998 0.999", with(before, kBall, 1e-10, 0.998, false, false));
    add("ball, solimp 0.998 0.999, contact off", with(before, kBall, 1e-10, 0.998, false, true));
    add("ball, solimp 0.9995, contact off, tol 1e-8",
        with(before, kBall, 1e-8, 0.9995, false, true));
    // Issue 13, second round: levers on the scene before this round (ball, solimp 0.9995,
    // contact off, MuJoCo's F/T sensors in the step).
    scene::SceneOptions ft = scene::SceneOptions{};
    ft.handle_ft_sensors = true;
    add("ball, 0.9995, contact off, in-step F/T sensors", ft);
    add("  + warmstart off", ft,
        replace("<flag contact=\"disable\"/>",
                "<flag contact=\"disable\" warmstart=\"disable\"/>"));
    add("  + clampctrl, refsafe off", ft,
        replace("<flag contact=\"disable\"/>",
                "<flag contact=\"disable\" clampctrl=\"disable\" refsafe=\"disable\"/>"));
    {
      scene::SceneOptions it1 = ft;
      it1.solver_iterations = 1;
      add("  + iterations 1", it1);
    }
    add("  + joint limits off (cost only: limits are physics)", ft,
        replace("<flag contact=\"disable\"/>", "<flag contact=\"disable\" limit=\"disable\"/>"));
    add("  + friction loss off (cost only: physics)", ft,
        replace("<flag contact=\"disable\"/>",
                "<flag contact=\"disable\" frictionloss=\"disable\"/>"));
    // Viscous friction on nine fixed tendons (explicit) instead of joint damping (Euler then
    // skips its second factorisation of M + h B; differs by h B / M ~ 4e-4 of the damping force).
    add("  + damping as 9 fixed tendons (explicit)", ft, [&](std::string xml) {
      std::string t = "  <tendon>\n";
      for (const auto& n : robot::JointNames(desc))
        t += "    <fixed name=\"damp_" + n + "\" damping=\"" +
             std::to_string(desc.friction.viscous_Nms_per_rad) + "\"><joint joint=\"" + n +
             "\" coef=\"1\"/></fixed>\n";
      t += "  </tendon>\n  <actuator>";
      xml = replace("  <actuator>", t)(xml);
      char crank_damping[64];
      std::snprintf(crank_damping, sizeof crank_damping, "damping=\"%.12g\" frictionloss",
                    desc.friction.viscous_Nms_per_rad);
      return replace(crank_damping, "damping=\"0\" frictionloss")(xml);
    });
    add("generator default: ball, 0.9995, no F/T sensors", scene::SceneOptions{});
  } catch (const std::exception& e) {
    std::cerr << "bench hil: " << e.what() << "\n";
    return kExitInternal;
  }
  {
    std::string err;
    Variant v;
    v.name = "shipped " + shipped.substr(SourceDir().size() + 1);
    v.m = scene::LoadMjcfFile(shipped, &err);
    if (!v.m) {
      std::cerr << err << "\n";
      return kExitInternal;
    }
    vs.push_back(std::move(v));
  }
  for (auto& v : vs) v.d = mj_makeData(v.m);
  const int rounds = 5 * scale;
  for (int r = 0; r < rounds; ++r)
    for (auto& v : vs) {
      scene::MotionStudyResult res = scene::Run2gMotion(desc, v.m, v.d);
      if (r == 0) v.first = res;
      v.step_us.push_back(res.step_us);
      v.replay_us.push_back(scene::ReplayStepUs(v.m, v.d, v.first.ctrl));
    }
  for (auto& v : vs)
    for (int r = 0; r < rounds; ++r) {
      v.ratio.push_back(v.step_us[r] / vs[0].step_us[r]);
      v.replay_ratio.push_back(v.replay_us[r] / vs[0].replay_us[r]);
    }
  std::cout
      << "  -- plant formulations: the 2g motion (" << vs[0].first.steps
      << " steps, commanded peak " << vs[0].first.peak_acc_cmd_mps2 / 9.81 << " g), " << rounds
      << " interleaved rounds; medians over rounds. mj_step: each step timed in\n"
         "  the tracked motion (includes ~0.2 us of the timer); replay: the same torques open "
         "loop,\n"
         "  timed as one batch like bench hil's bare mj_step (the figure for the 0.8x target)\n";
  std::printf("  %-58s %3s %4s %10s %7s %8s %5s %9s %8s %9s %8s\n", "formulation", "nv", "rows",
              "closure um", "FK um", "FK urad", "iter", "mj_step", "/ base", "replay", "/ base");
  bool ok = true;
  for (auto& v : vs) {
    const auto& f = v.first;
    ok = ok && f.ok;
    int rows = 0;
    for (int e = 0; e < v.m->neq; ++e) rows += v.m->eq_type[e] == mjEQ_CONNECT ? 3 : 0;
    std::printf("  %-58s %3d %4d %10.3f %7.3f %8.3f %5.2f %6.2f us %7.3fx %6.2f us %7.3fx%s\n",
                v.name.c_str(), v.m->nv, rows, f.max_closure_m * 1e6, f.max_fk_dp_m * 1e6,
                f.max_fk_dr_rad * 1e6, f.mean_solver_iter, Median(v.step_us), Median(v.ratio),
                Median(v.replay_us), Median(v.replay_ratio), f.ok ? "" : "  FAILED");
  }
  std::cout
      << "  (targets: the shipped scene <= 0.8x the baseline, closures <= 2 um at 2 g; a scene\n"
         "   without the F/T sensors is timed as mj_step + the plant's post-step F/T and cacc)\n";
  for (auto& v : vs) {
    mj_deleteData(v.d);
    mj_deleteModel(v.m);
  }
  return ok ? kExitOk : kExitFailed;
}

// A moving target for the HIL phase below: the platform's point P on a horizontal circle of radius
// 10 mm through home, 0.5 Hz, orientation held (the target twist and acceleration are the circle's
// derivatives). With a target at rest the controller skips the Coriolis term C x_dot* of (17),
// which is then exactly zero; this phase times the tick that evaluates it.
class CircleTarget final : public plugin::TargetSource {
 public:
  explicit CircleTarget(const robot::Pose& centre_start) : home_(centre_start) {}
  void Sample(double t_s, control::Target* target) noexcept override {
    constexpr double r_m = 0.010, w_rad_per_s = 2 * M_PI * 0.5;
    const double c = std::cos(w_rad_per_s * t_s), s = std::sin(w_rad_per_s * t_s);
    target->pose = home_;
    target->pose.p_WP_W.x() += r_m * (1 - c);
    target->pose.p_WP_W.y() += r_m * s;
    target->twist.setZero();
    target->twist[0] = r_m * w_rad_per_s * s;
    target->twist[1] = r_m * w_rad_per_s * c;
    target->accel.setZero();
    target->accel[0] = r_m * w_rad_per_s * w_rad_per_s * c;
    target->accel[1] = -r_m * w_rad_per_s * w_rad_per_s * s;
  }

 private:
  robot::Pose home_;
};

int BenchHil(int scale) {
  const std::string& which = GetBenchOptions().drives;
  if (which == "all" || which == "scene") {
    const int rc = BenchFormulations(scale);
    if (rc != kExitOk || which == "scene") return rc;
  }
  std::string scene = SourceDir() + "/scenes/rapr9.xml";
  char err[1000];
  mjModel* m = mj_loadXML(scene.c_str(), nullptr, err, sizeof err);
  if (!m) {
    std::cerr << scene << ": " << err << "\n";
    return kExitInternal;
  }
  mjData* d_base = mj_makeData(m);
  mjData* d_hil = mj_makeData(m);
  std::string e;
  auto cfg = plugin::PluginConfig::FromModel(m, SourceDir() + "/scenes", nullptr, &e);
  rapr_plugin* p = cfg ? plugin::CreateInstalled(m, d_hil, *cfg, nullptr, &e) : nullptr;
  if (!p) {
    std::cerr << e << "\n";
    return kExitInternal;
  }
  auto cb = mjcb_control;
  plugin::HilPlugin& P = *plugin::Instance(p);
  const double period_us = cfg->period_us;
  std::cout << std::fixed << std::setprecision(2);
  std::cout << "  scene " << scene << ", dt = " << m->opt.timestep * 1e3 << " ms, " << m->nv
            << " dofs, interleaved batches of bare mj_step and HIL tick (thread CPU time)\n";

  // One phase: the HIL tick with the plugin's current drives against the bare mj_step, interleaved.
  auto phase = [&](const char* drives_name) {
    // Warm up the HIL run, then give the bare run the same (gravity-holding) torques, held
    // constant.
    for (int k = 0; k < 500; ++k) mj_step(m, d_hil);
    mjcb_control = nullptr;
    mj_copyData(d_base, m, d_hil);
    for (int k = 0; k < m->nu; ++k) d_base->ctrl[k] = d_hil->ctrl[k];
    for (int k = 0; k < 500; ++k) mj_step(m, d_base);
    mjcb_control = cb;

    const int batch = 2000, batches = 9 * scale;
    std::vector<double> bare_us, hil_us;
    long hil_allocs = 0;
    for (int b = 0; b < batches; ++b) {
      mjcb_control = nullptr;
      double t0 = ThreadCpuUs();
      for (int k = 0; k < batch; ++k) mj_step(m, d_base);
      double t1 = ThreadCpuUs();
      bare_us.push_back((t1 - t0) / batch);
      mjcb_control = cb;
      g_mallocs = 0;
      mju_user_malloc = CountingMalloc;
      mju_user_free = std::free;
      t0 = ThreadCpuUs();
      for (int k = 0; k < batch; ++k) mj_step(m, d_hil);
      t1 = ThreadCpuUs();
      mju_user_malloc = nullptr;
      mju_user_free = nullptr;
      hil_allocs += g_mallocs;
      hil_us.push_back((t1 - t0) / batch);
      // Keep the bare run near the robot's pose: restart it from the HIL state every batch.
      mj_copyData(d_base, m, d_hil);
    }
    double bare = Median(bare_us), hil = Median(hil_us);
    std::cout << "  -- drives: " << drives_name << " (" << batches << " x " << batch
              << " steps each)\n";
    std::cout << "  bare mj_step (baseline)      " << std::setw(8) << bare << " us\n";
    std::cout << "  HIL tick (plugin + mj_step)  " << std::setw(8) << hil << " us\n";
    std::cout << "  ratio HIL / bare             " << std::setw(8) << hil / bare
              << "   (target <= 1.15)\n";
    std::cout << "  plugin share of the tick     " << std::setw(8) << (hil - bare) << " us\n";
    std::cout << "  real-time factor             " << std::setw(8)
              << period_us / (hil * cfg->substeps) << "   (2 kHz period " << period_us << " us)\n";
    std::cout << "  MuJoCo heap allocations/tick " << std::setw(8)
              << static_cast<double>(hil_allocs) / (batches * batch) << "\n";
  };
  if (which != "canopen") phase("ideal");
  // Nine emulated SGD7S drives and the CANopen master on the in-memory CAN FD bus, booted before
  // timing: first without the drives' acceptance filters (every port queues every frame) ...
  if (which == "all") {
    drives::CanopenDriveSystemConfig c =
        tick::CanopenConfigFor(P.robot(), static_cast<int>(period_us));
    c.acceptance_filters = false;
    auto ds = std::make_unique<drives::CanopenDriveSystem>(c);
    if (!ds->booted()) {
      std::cerr << "bench hil: the CANopen master did not bring the nine drives to Operation "
                   "enabled\n";
      return kExitInternal;
    }
    P.SetDriveSystem(std::move(ds));
    mj_resetData(m, d_hil);
    P.Reset(m, d_hil);
    phase("canopen without acceptance filters (every port queues every frame)");
  }
  // ... then as `drives: canopen` runs: each drive's port behind its acceptance filter
  // (Sgd7sNode::AcceptFrame: other nodes' PDOs are not queued; behaviour tested identical in
  // drives_tests).
  if (which == "all" || which == "canopen") {
    auto ds = std::make_unique<drives::CanopenDriveSystem>(
        tick::CanopenConfigFor(P.robot(), static_cast<int>(period_us)));
    if (!ds->booted()) {
      std::cerr << "bench hil: the CANopen master did not boot the filtered drives\n";
      return kExitInternal;
    }
    P.SetDriveSystem(std::move(ds));
    mj_resetData(m, d_hil);
    P.Reset(m, d_hil);
    phase("canopen (nine SGD7S drives + master, as drives: canopen runs)");
    // The same with a moving target: the controller then evaluates C x_dot* of (17) as well.
    CircleTarget circle(P.robot().home);
    P.SetTargetSource(&circle);
    mj_resetData(m, d_hil);
    P.Reset(m, d_hil);
    phase("canopen, moving target (10 mm circle at 0.5 Hz: C x_dot* of (17) evaluated)");
    P.SetTargetSource(nullptr);
  }
  rapr_plugin_destroy(p);
  mj_deleteData(d_base);
  mj_deleteData(d_hil);
  mj_deleteModel(m);
  return kExitOk;
}

BenchRegistrar reg("hil",
                   "bare mj_step vs the full HIL tick (ideal drives, then CANopen drives + "
                   "master), ratio and real-time factor",
                   BenchHil);

}  // namespace
}  // namespace rapr::cli
