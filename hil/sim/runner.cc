#include "hil/sim/runner.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "hil/sim/hil_session.h"
#include "hil/sim/metrics.h"
#include "hil/sim/tick_log.h"
#include "hil/sim/trajectory.h"

namespace rapr::sim {

std::string FileHash(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return "";
  uint64_t h = 1469598103934665603ull;
  char c;
  while (f.get(c)) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

namespace {

using json = nlohmann::json;
using RowMajor3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Bench times at which the replay of taught pose k must have arrived (end of its hold).
std::vector<double> ReplayCheckTimes(const Phase& ph, double t0, size_t taught, double T) {
  std::vector<double> out;
  double tt = t0;
  for (const Segment& s : ph.trajectory) {
    if (s.kind == Segment::Kind::kReplay)
      for (size_t k = 0; k < taught; ++k)
        out.push_back(tt + (k + 1) * (s.replay_segment_s + s.replay_hold_s) - T);
    tt += s.duration_s;
  }
  return out;
}

// Progress: a bar on a terminal, a line every 10 % otherwise.
class Progress {
 public:
  Progress(bool on, const std::string& name, uint64_t total)
      : on_(on && total > 0), tty_(on_ && isatty(fileno(stderr))), name_(name), total_(total) {}
  ~Progress() {
    if (tty_) std::fprintf(stderr, "\n");
  }
  void Update(uint64_t done, double t) {
    if (!on_) return;
    int pct = static_cast<int>(100.0 * done / total_);
    if (tty_ && pct != last_) {
      std::fprintf(stderr, "\r[%-25.*s] %3d%%  t = %6.2f s", pct / 4, "#########################",
                   pct, t);
    } else if (!tty_ && pct / 10 != last_ / 10) {
      std::fprintf(stderr, "%s: %d%% (t = %.2f s)\n", name_.c_str(), pct, t);
    }
    last_ = pct;
  }

 private:
  bool on_, tty_;
  std::string name_;
  uint64_t total_;
  int last_ = -1;
};

}  // namespace

RunResult RunScenario(const Scenario& sc, const RunOptions& opt) {
  RunResult res;
  namespace fs = std::filesystem;
  std::string e;
  std::unique_ptr<HilSession> session = HilSession::Create(sc, &e);
  if (!session) {
    res.error = e;
    return res;
  }
  mjModel* m = session->model();
  mjData* d = session->data();
  plugin::HilPlugin* P = &session->plugin();
  const int handle_body = P->handle_body();
  const int platform_body = P->platform_body();
  const int platform_dof = m->body_dofadr[platform_body];
  const int ft_site = mj_name2id(m, mjOBJ_SITE, "handle_ft");

  TickLog log;
  if (opt.write_log) {
    std::error_code ec;
    fs::create_directories(opt.out_dir, ec);
    res.log_path = (fs::path(opt.out_dir) / "log.csv").string();
    if (!log.Open(res.log_path, robot::JointNames(P->robot()), &res.error)) return res;
    json side = {{"scenario", sc.name},
                 {"scenario_file", sc.file},
                 {"description", sc.description},
                 {"robot_file", sc.robot_file},
                 {"robot_file_fnv1a64", FileHash(sc.robot_file)},
                 {"scene_file", sc.scene_file},
                 {"scene_file_fnv1a64", FileHash(sc.scene_file)},
                 {"rapr_bench_version", RAPR_VERSION_STR},
                 {"mujoco_version", mj_version()},
                 {"seed", sc.seed},
                 {"period_us", sc.period_us},
                 {"substeps", sc.substeps},
                 {"drives", sc.drives},
                 {"columns_units", "in the CSV header names"}};
    std::ofstream(fs::path(opt.out_dir) / "log.json") << side.dump(2) << "\n";
  }

  const double T = sc.period_us * 1e-6;
  const int64_t period_ns = int64_t{sc.period_us} * 1000;
  const uint64_t total_ticks = static_cast<uint64_t>(std::llround(sc.duration_s() / T));
  RunMetrics metrics(sc, P->robot().home, T);
  Progress progress(opt.progress, sc.name, total_ticks);
  std::unique_ptr<rt::Pacer> pacer;
  int64_t wake_ns = 0, late_ns = 0;
  if (opt.realtime) {
    rt::RtReport& R = res.realtime;
    R.latency_name = "tick (encoders -> controller -> drives -> mj_step)";
    R.wake_late_ns.Reserve(total_ticks);
    R.period_ns.Reserve(total_ticks);
    R.sync_to_feedback_ns.Reserve(total_ticks);
    rt::EnterRealtime(&R);
    pacer = std::make_unique<rt::Pacer>(period_ns);
  }
  const auto wall_t0 = std::chrono::steady_clock::now();
  std::vector<Pose> taught;
  Pose start_pose = P->robot().home;
  control::ControlMode prev_mode = control::ControlMode::kTask;
  uint64_t tick = 0;
  bool stopped = false;

  for (size_t pi = 0; pi < sc.phases.size() && !stopped; ++pi) {
    const Phase& ph = sc.phases[pi];
    const double t0 = d->time;
    // After a collaborative phase the trajectory starts where the robot is (as the controller sees
    // it).
    if (pi > 0 && prev_mode != control::ControlMode::kTask) start_pose = P->last_tick().pose_est;
    Trajectory traj(ph.trajectory, start_pose, t0, taught);
    P->controller().SetMode(ph.mode);
    P->SetTargetSource(&traj);
    metrics.BeginPhase(ph, Eigen::Map<const Vector3d>(d->xpos + 3 * platform_body),
                       ReplayCheckTimes(ph, t0, taught.size(), T));
    const Vector3d handle_start =
        handle_body >= 0 ? Vector3d(Eigen::Map<const Vector3d>(d->xpos + 3 * handle_body))
                         : Vector3d::Zero();
    const Eigen::Matrix3d R_grip =
        handle_body >= 0 ? Eigen::Matrix3d(Eigen::Map<const RowMajor3>(d->xmat + 9 * handle_body))
                         : Eigen::Matrix3d::Identity();
    const uint64_t n = static_cast<uint64_t>(std::llround(ph.duration_s / T));
    size_t rec_idx = 0;
    for (uint64_t k = 0; k < n; ++k, ++tick) {
      if (opt.stop && opt.stop->load()) {
        stopped = res.interrupted = true;
        break;
      }
      TickSample s;
      s.phase_time_s = d->time - t0;
      ApplyOperatorWrench(m, d, ph.op, handle_body, handle_start, R_grip, s.phase_time_s,
                          &s.op_force_N, &s.op_torque_Nm);
      if (pacer) {
        late_ns = pacer->WaitNext();
        const int64_t now = NowNs();
        res.realtime.wake_late_ns.Add(late_ns);
        if (wake_ns) res.realtime.period_ns.Add(now - wake_ns);
        wake_ns = now;
      }
      for (int j = 0; j < sc.substeps; ++j) mj_step(m, d);  // the plugin ticks in the first
      if (pacer) {
        rt::RtReport& R = res.realtime;
        const int64_t done = NowNs();
        R.sync_to_feedback_ns.Add(done - wake_ns);
        ++R.cycles;
        // The tick's work must end within one period of its deadline (a late wake-up counts).
        if (done - wake_ns + late_ns > period_ns) ++R.deadline_misses;
      }
      if (!std::isfinite(d->qpos[0]) || !std::isfinite(d->qvel[0])) {
        res.error = "the simulation diverged at t = " + std::to_string(d->time) + " s";
        stopped = true;
        break;
      }
      const plugin::TickRecord& r = P->last_tick();
      s.record = &r;
      s.time_s = d->time;
      // Teach: record the pose the controller sees.
      for (; rec_idx < ph.record_at_s.size() && s.phase_time_s + 1e-12 >= ph.record_at_s[rec_idx];
           ++rec_idx)
        taught.push_back(r.pose_est);
      // F/T in the world frame, signed as the force the operator puts through the handle.
      Vector3d ft_t = Vector3d::Zero();
      if (ft_site >= 0) {
        Eigen::Map<const RowMajor3> Rs(d->site_xmat + 9 * ft_site);
        s.ft_force_N = -(Rs * r.ft_wrench.head<3>());
        ft_t = -(Rs * r.ft_wrench.tail<3>());
      }
      for (int i = 0; i < d->nefc; ++i)
        if (d->efc_type[i] == mjCNSTR_EQUALITY)
          s.closure_violation_m = std::max(s.closure_violation_m, std::abs(d->efc_pos[i]));
      Eigen::Map<const RowMajor3> Rp(d->xmat + 9 * platform_body);
      s.platform_accel_mps2 = Eigen::Map<const Vector3d>(d->qacc + platform_dof);
      s.platform_accel_rad_per_s2 = Rp * Eigen::Map<const Vector3d>(d->qacc + platform_dof + 3);
      s.kinetic_energy_J = d->energy[1];
      if (ph.mode == control::ControlMode::kVirtualWall &&
          (r.controller_flags & control::kFlagOutsideWall)) {
        const Vector6d& zeta = P->controller().impedance().zeta;
        s.spring_energy_J = 0.5 * zeta.dot(sc.controller.task_gains.K * zeta);
      }
      if (handle_body >= 0)
        mj_objectVelocity(m, d, mjOBJ_BODY, handle_body, s.handle_velocity.data(), 0);
      metrics.Add(s);
      log.Row(pi, r, s.ft_force_N, ft_t, s.op_force_N, s.closure_violation_m);
      progress.Update(tick + 1, d->time);
    }
    prev_mode = ph.mode;
    start_pose = traj.final_pose();
  }
  log.Close();
  res.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_t0).count();
  res.sim_time_s = d->time;
  res.ticks = tick;
  res.metrics = metrics.Finish();
  auto& M = res.metrics;
  res.assertions_hold = true;
  for (const Assertion& a : sc.assertions) {
    RunResult::Check c{a.metric, NAN, a.min, a.max, false};
    auto it = M.find(a.metric);
    if (it != M.end()) {
      c.value = it->second;
      c.pass = c.value >= a.min && c.value <= a.max;
    }
    res.assertions_hold &= c.pass;
    res.checks.push_back(c);
  }
  res.completed = !stopped && res.error.empty();
  if (opt.write_log) {
    json mj;
    for (auto& [k, v] : M) mj["metrics"][k] = v;
    json checks = json::array();
    for (auto& c : res.checks)
      checks.push_back({{"metric", c.metric},
                        {"value", c.value},
                        {"min", std::isfinite(c.min) ? json(c.min) : json(nullptr)},
                        {"max", std::isfinite(c.max) ? json(c.max) : json(nullptr)},
                        {"pass", c.pass}});
    mj["assertions"] = checks;
    mj["assertions_hold"] = res.assertions_hold;
    mj["completed"] = res.completed;
    mj["interrupted"] = res.interrupted;
    mj["error"] = res.error;
    mj["scenario"] = sc.name;
    mj["sim_time_s"] = res.sim_time_s;
    mj["wall_time_s"] = res.wall_time_s;
    mj["real_time_factor"] = res.wall_time_s > 0 ? res.sim_time_s / res.wall_time_s : 0;
    if (opt.realtime) {
      const rt::RtReport& R = res.realtime;
      auto us = [](int64_t ns) { return ns * 1e-3; };
      mj["realtime"] = {{"sched_fifo", R.sched_fifo},
                        {"mlockall", R.mlocked},
                        {"notes", R.notes},
                        {"cycles", R.cycles},
                        {"deadline_misses", R.deadline_misses},
                        {"wake_late_us",
                         {{"p50", us(R.wake_late_ns.Percentile(0.5))},
                          {"p99", us(R.wake_late_ns.Percentile(0.99))},
                          {"max", us(R.wake_late_ns.Max())}}},
                        {"period_us",
                         {{"p50", us(R.period_ns.Percentile(0.5))},
                          {"p99", us(R.period_ns.Percentile(0.99))},
                          {"max", us(R.period_ns.Max())}}},
                        {"tick_us",
                         {{"p50", us(R.sync_to_feedback_ns.Percentile(0.5))},
                          {"p99", us(R.sync_to_feedback_ns.Percentile(0.99))},
                          {"max", us(R.sync_to_feedback_ns.Max())}}}};
    }
    res.metrics_path = (fs::path(opt.out_dir) / "metrics.json").string();
    std::ofstream(res.metrics_path) << mj.dump(2) << "\n";
    // A human-readable report beside the machine-readable files.
    std::ofstream md(fs::path(opt.out_dir) / "report.md");
    md << "# rapr run: " << sc.name << "\n\n"
       << sc.description << "\n\n"
       << "- scenario file: `" << sc.file << "`\n- robot file: `" << sc.robot_file << "` (fnv1a64 "
       << FileHash(sc.robot_file) << ")\n- drives: " << sc.drives << "\n- " << res.ticks
       << " ticks of " << sc.period_us << " us, " << res.sim_time_s << " s simulated in "
       << res.wall_time_s << " s\n- result: "
       << (res.completed ? (res.assertions_hold ? "assertions hold" : "ASSERTIONS FAILED")
                         : (res.interrupted ? "interrupted" : "error: " + res.error))
       << "\n\n| assertion | value | min | max | |\n|---|---|---|---|---|\n";
    for (const auto& c : res.checks)
      md << "| " << c.metric << " | " << c.value << " | " << c.min << " | " << c.max << " | "
         << (c.pass ? "ok" : "**FAILED**") << " |\n";
    md << "\n| metric | value |\n|---|---|\n";
    for (const auto& [k, v] : M) md << "| " << k << " | " << v << " |\n";
    md << "\nPer-tick log: `log.csv` (units in the column names), sidecar `log.json`.\n";
  }
  return res;
}

}  // namespace rapr::sim
