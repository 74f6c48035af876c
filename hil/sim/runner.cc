#include "hil/sim/runner.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "hil/sim/hil_session.h"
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
constexpr double kRadToDeg = 180.0 / M_PI;

double AngleBetween(const robot::Matrix3d& A, const robot::Matrix3d& B) {
  Eigen::AngleAxisd aa(Eigen::Matrix3d(A.transpose() * B));
  return std::abs(aa.angle());
}

struct Welford {
  double sum2 = 0;
  long n = 0;
  void Add(double x) {
    sum2 += x * x;
    ++n;
  }
  double Rms() const { return n ? std::sqrt(sum2 / n) : 0; }
};

void WriteHeader(FILE* f) {
  std::fprintf(f, "time_s,tick,phase,mode,controller_flags,drive_fault_mask,saturation_scale");
  auto names9 = [&](const char* prefix, const char* unit) {
    const char* j[9] = {"q11", "q12", "q13", "q21", "q22", "q23", "q31", "q32", "q33"};
    for (int k = 0; k < 9; ++k) std::fprintf(f, ",%s_%s_%s", prefix, j[k], unit);
  };
  names9("q_meas", "rad");
  names9("qdot_est", "rad_per_s");
  names9("q_true", "rad");
  names9("tau_cmd", "Nm");
  names9("tau_applied", "Nm");
  auto pose = [&](const char* p) {
    std::fprintf(f, ",%s_x_m,%s_y_m,%s_z_m,%s_qw,%s_qx,%s_qy,%s_qz", p, p, p, p, p, p, p);
  };
  pose("p_est");
  pose("p_true");
  pose("p_target");
  std::fprintf(f, ",ft_fx_N,ft_fy_N,ft_fz_N,ft_tx_Nm,ft_ty_Nm,ft_tz_Nm");
  std::fprintf(f, ",op_fx_N,op_fy_N,op_fz_N,closure_violation_m\n");
}

void WritePose(FILE* f, const Pose& p) {
  Eigen::Vector4d q = p.quaternion_wxyz();
  std::fprintf(f, ",%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g", p.p_WP_W.x(), p.p_WP_W.y(), p.p_WP_W.z(),
               q[0], q[1], q[2], q[3]);
}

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
  const int platform_dof = m->body_dofadr[P->platform_body()];
  const int ft_site = mj_name2id(m, mjOBJ_SITE, "handle_ft");

  FILE* log = nullptr;
  std::vector<char> log_buffer(1 << 16);  // FILE buffer; flushed every 200 ticks and at the end
  if (opt.write_log) {
    std::error_code ec;
    fs::create_directories(opt.out_dir, ec);
    res.log_path = (fs::path(opt.out_dir) / "log.csv").string();
    log = std::fopen(res.log_path.c_str(), "w");
    if (!log) {
      res.error = res.log_path + ": cannot write the log";
      return res;
    }
    std::setvbuf(log, log_buffer.data(), _IOFBF, log_buffer.size());
    WriteHeader(log);
    json side = {{"scenario", sc.name}, {"scenario_file", sc.file}, {"description", sc.description},
                 {"robot_file", sc.robot_file}, {"robot_file_fnv1a64", FileHash(sc.robot_file)},
                 {"scene_file", sc.scene_file}, {"scene_file_fnv1a64", FileHash(sc.scene_file)},
                 {"rapr_bench_version", RAPR_VERSION_STR}, {"mujoco_version", mj_version()},
                 {"seed", sc.seed}, {"period_us", sc.period_us}, {"substeps", sc.substeps},
                 {"drives", sc.drives}, {"columns_units", "in the CSV header names"}};
    std::ofstream(fs::path(opt.out_dir) / "log.json") << side.dump(2) << "\n";
  }

  // Metrics.
  double track_max = 0, orient_max = 0, drift_max = 0, pen_max = 0, wall_force_max = 0;
  double peak_tau = 0, peak_lin = 0, peak_ang = 0, closure_max = 0, fk_max = 0, replay_max = 0;
  double tilt_max = 0, torsion_max = 0, horiz_max = 0, vert_max = 0, passivity_excess = -INFINITY;
  double final_pos = 0, final_ori = 0;
  long sat_ticks = 0, fault_ticks = 0;
  Welford track_rms;
  std::vector<double> fit_F, fit_v, fit_a, fit_t;
  double fit_freq = 0;
  int fit_axis = 0;
  std::vector<Pose> taught;
  const double T = sc.period_us * 1e-6;
  const bool tty = opt.progress && isatty(fileno(stderr));
  const uint64_t total_ticks = static_cast<uint64_t>(std::llround(sc.duration_s() / T));
  std::unique_ptr<rt::Pacer> pacer;
  int64_t last_wake_ns = 0, last_late_ns = 0;
  auto now_ns = [] {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
  };
  if (opt.realtime) {
    rt::RtReport& R = res.realtime;
    R.latency_name = "tick (encoders -> controller -> drives -> mj_step)";
    R.wake_late_ns.Reserve(total_ticks);
    R.period_ns.Reserve(total_ticks);
    R.sync_to_feedback_ns.Reserve(total_ticks);
    rt::EnterRealtime(&R);
    pacer = std::make_unique<rt::Pacer>(int64_t{sc.period_us} * 1000);
  }
  auto wall_t0 = std::chrono::steady_clock::now();
  Pose start_pose = P->robot().home;
  control::ControlMode prev_mode = control::ControlMode::kTask;
  uint64_t tick = 0;
  int last_pct = -1;
  bool stopped = false;

  for (size_t pi = 0; pi < sc.phases.size() && !stopped; ++pi) {
    const Phase& ph = sc.phases[pi];
    const double t0 = d->time;
    if (pi > 0 && prev_mode != control::ControlMode::kTask) start_pose = P->last_tick().pose_est;
    Trajectory traj(ph.trajectory, start_pose, t0, taught);
    std::vector<double> replay_checks;
    {
      double tt = t0;
      for (const Segment& s : ph.trajectory) {
        if (s.kind == Segment::Kind::kReplay)
          for (size_t k = 0; k < taught.size(); ++k)
            replay_checks.push_back(tt + (k + 1) * (s.replay_segment_s + s.replay_hold_s) - T);
        tt += s.duration_s;
      }
    }
    size_t replay_idx = 0;
    P->controller().SetMode(ph.mode);
    P->SetTargetSource(&traj);
    const uint64_t n = static_cast<uint64_t>(std::llround(ph.duration_s / T));
    Vector3d handle_start = handle_body >= 0 ? Vector3d(Eigen::Map<const Vector3d>(d->xpos + 3 * handle_body)) : Vector3d::Zero();
    Vector3d p_phase_start = Eigen::Map<const Vector3d>(d->xpos + 3 * P->platform_body());
    Eigen::Matrix3d R_grip = Eigen::Matrix3d::Identity();
    if (handle_body >= 0)
      R_grip = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * handle_body);
    double S0 = NAN, W_op = 0;
    size_t rec_idx = 0;
    const bool fit_phase = ph.op.kind == OperatorSpec::Kind::kSinusoid;
    if (fit_phase) {
      fit_F.clear(); fit_v.clear(); fit_a.clear(); fit_t.clear();
      fit_freq = ph.op.frequency_hz;
      fit_axis = ph.op.axis;
    }
    for (uint64_t k = 0; k < n; ++k, ++tick) {
      if (opt.stop && opt.stop->load()) {
        stopped = true;
        res.interrupted = true;
        break;
      }
      const double tp = d->time - t0;
      // The operator's wrench on the handle (world frame, at the handle's centre of mass).
      const OperatorSpec& op = ph.op;
      Vector3d F, Tq;
      ApplyOperatorWrench(m, d, op, handle_body, handle_start, R_grip, tp, &F, &Tq);
      if (pacer) {
        rt::RtReport& R = res.realtime;
        last_late_ns = pacer->WaitNext();
        R.wake_late_ns.Add(last_late_ns);
        const int64_t wake = now_ns();
        if (last_wake_ns) R.period_ns.Add(wake - last_wake_ns);
        last_wake_ns = wake;
      }
      for (int s = 0; s < sc.substeps; ++s) mj_step(m, d);
      if (pacer) {
        rt::RtReport& R = res.realtime;
        const int64_t done = now_ns();
        R.sync_to_feedback_ns.Add(done - last_wake_ns);
        ++R.cycles;
        // The tick's work must end within one period of its deadline (a late wake-up counts).
        if (done - last_wake_ns + last_late_ns > int64_t{sc.period_us} * 1000) ++R.deadline_misses;
      }
      if (!std::isfinite(d->qpos[0]) || !std::isfinite(d->qvel[0])) {
        res.error = "the simulation diverged at t = " + std::to_string(d->time) + " s";
        stopped = true;
        break;
      }
      const plugin::TickRecord& r = P->last_tick();
      // Teach: record the pose the controller sees.
      while (rec_idx < ph.record_at_s.size() && tp + 1e-12 >= ph.record_at_s[rec_idx]) {
        taught.push_back(r.pose_est);
        ++rec_idx;
      }
      // F/T in the world frame, sign: the force the operator puts through the handle.
      Vector3d ft_f = Vector3d::Zero(), ft_t = Vector3d::Zero();
      if (ft_site >= 0) {
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> Rs(d->site_xmat + 9 * ft_site);
        ft_f = -(Rs * r.ft_wrench.head<3>());
        ft_t = -(Rs * r.ft_wrench.tail<3>());
      }
      double closure = 0;
      for (int i = 0; i < d->nefc; ++i)
        if (d->efc_type[i] == mjCNSTR_EQUALITY) closure = std::max(closure, std::abs(d->efc_pos[i]));
      closure_max = std::max(closure_max, closure);
      const Vector3d p = r.pose_true.p_WP_W;
      const Vector3d pe = p - r.target.pose.p_WP_W;
      fk_max = std::max(fk_max, (r.pose_est.p_WP_W - p).norm());
      for (int j = 0; j < 9; ++j) peak_tau = std::max(peak_tau, std::abs(r.tau_cmd_Nm[j]));
      sat_ticks += (r.controller_flags & control::kFlagSaturated) != 0;
      fault_ticks += (r.controller_flags & control::kFlagFault) != 0;
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> Rp(d->xmat + 9 * P->platform_body());
      Vector3d a_lin = Eigen::Map<const Vector3d>(d->qacc + platform_dof);
      Vector3d a_ang = Rp * Eigen::Map<const Vector3d>(d->qacc + platform_dof + 3);
      if (tick > 10) {  // skip the start transient of the solver
        peak_lin = std::max(peak_lin, a_lin.norm());
        peak_ang = std::max(peak_ang, a_ang.norm());
      }
      Vector3d z = r.pose_true.R_WB.col(2);
      tilt_max = std::max(tilt_max, std::acos(std::min(1.0, z.z())) * kRadToDeg);
      Eigen::Quaterniond qt(r.pose_true.R_WB);
      torsion_max = std::max(torsion_max, std::abs(2 * std::atan2(qt.z(), qt.w())) * kRadToDeg);
      Vector3d off = p - P->robot().home.p_WP_W;
      horiz_max = std::max(horiz_max, off.head<2>().norm());
      vert_max = std::max(vert_max, std::abs(off.z()));
      if (ph.mode == control::ControlMode::kTask) {
        track_max = std::max(track_max, pe.norm());
        track_rms.Add(pe.norm());
        orient_max = std::max(orient_max, AngleBetween(r.pose_true.R_WB, r.target.pose.R_WB) * kRadToDeg);
        while (replay_idx < replay_checks.size() && d->time >= replay_checks[replay_idx]) {
          replay_max = std::max(replay_max, pe.norm());
          ++replay_idx;
        }
      } else {
        // Passivity seen from the operator port: storage = kinetic energy + controller spring energy
        // (gravity is compensated); it may not grow by more than the operator's work.
        const auto& imp = P->controller().impedance();
        double spring = 0.5 * imp.zeta.dot(sc.controller.task_gains.K * imp.zeta);
        if (ph.mode == control::ControlMode::kCollaborative || !(r.controller_flags & control::kFlagOutsideWall)) spring = 0;
        double S = d->energy[1] + spring;
        if (std::isnan(S0)) S0 = S;
        mjtNum v6[6] = {0, 0, 0, 0, 0, 0};
        if (handle_body >= 0) mj_objectVelocity(m, d, mjOBJ_BODY, handle_body, v6, 0);
        W_op += (F.dot(Vector3d(v6[3], v6[4], v6[5])) + Tq.dot(Vector3d(v6[0], v6[1], v6[2]))) * T;
        passivity_excess = std::max(passivity_excess, S - S0 - W_op);
        if (op.kind == OperatorSpec::Kind::kNone)
          drift_max = std::max(drift_max, (p - p_phase_start).norm());
        if (ph.mode == control::ControlMode::kVirtualWall) {
          double rho = (p.head<2>() - sc.controller.wall.centre_xy_m).norm();
          double pen = rho - sc.controller.wall.radius_m;
          if (pen > 0) {
            pen_max = std::max(pen_max, pen);
            wall_force_max = std::max(wall_force_max, ft_f.head<2>().norm());
          }
        }
        if (fit_phase && tp >= op.start_s + 1.0 / op.frequency_hz && tp < op.stop_s) {
          fit_F.push_back(ft_f[op.axis]);
          fit_v.push_back(r.twist_true[op.axis]);
          fit_a.push_back(a_lin[op.axis]);
          fit_t.push_back(tp);
        }
      }
      final_pos = pe.norm();
      final_ori = AngleBetween(r.pose_true.R_WB, r.target.pose.R_WB) * kRadToDeg;
      if (log) {
        std::fprintf(log, "%.6f,%llu,%zu,%d,%u,%u,%.6g", r.time_s, static_cast<unsigned long long>(r.tick),
                     pi, static_cast<int>(r.mode), r.controller_flags, r.drive_fault_mask, r.saturation_scale);
        for (double v : r.q_meas_rad) std::fprintf(log, ",%.9g", v);
        for (double v : r.qdot_est_rad_per_s) std::fprintf(log, ",%.7g", v);
        for (double v : r.q_true_rad) std::fprintf(log, ",%.9g", v);
        for (double v : r.tau_cmd_Nm) std::fprintf(log, ",%.7g", v);
        for (double v : r.tau_applied_Nm) std::fprintf(log, ",%.7g", v);
        WritePose(log, r.pose_est);
        WritePose(log, r.pose_true);
        WritePose(log, r.target.pose);
        std::fprintf(log, ",%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.4g\n", ft_f.x(), ft_f.y(),
                     ft_f.z(), ft_t.x(), ft_t.y(), ft_t.z(), F.x(), F.y(), F.z(), closure);
        if (tick % 200 == 199) std::fflush(log);
      }
      if (opt.progress && total_ticks > 0) {
        int pct = static_cast<int>(100.0 * (tick + 1) / total_ticks);
        if (tty && pct != last_pct) {
          int bar = pct / 4;
          std::fprintf(stderr, "\r[%-25.*s] %3d%%  t = %6.2f s", bar, "#########################", pct, d->time);
        } else if (!tty && pct / 10 != last_pct / 10) {
          std::fprintf(stderr, "%s: %d%% (t = %.2f s)\n", sc.name.c_str(), pct, d->time);
        }
        last_pct = pct;
      }
    }
    prev_mode = ph.mode;
    start_pose = traj.final_pose();
  }
  if (tty) std::fprintf(stderr, "\n");
  if (log) {
    std::fflush(log);
    std::fclose(log);
  }
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_t0).count();
  res.sim_time_s = d->time;
  res.ticks = tick;

  auto& M = res.metrics;
  M["ticks"] = static_cast<double>(tick);
  M["tracking_error_max_m"] = track_max;
  M["tracking_error_rms_m"] = track_rms.Rms();
  M["orientation_error_max_deg"] = orient_max;
  M["final_position_error_m"] = final_pos;
  M["final_orientation_error_deg"] = final_ori;
  M["drift_max_m"] = drift_max;
  M["wall_penetration_max_m"] = pen_max;
  M["wall_force_max_N"] = wall_force_max;
  M["peak_torque_Nm"] = peak_tau;
  M["saturation_share"] = tick ? static_cast<double>(sat_ticks) / tick : 0;
  M["peak_linear_accel_mps2"] = peak_lin;
  M["peak_angular_accel_rad_per_s2"] = peak_ang;
  M["passivity_excess_J"] = std::isfinite(passivity_excess) ? passivity_excess : 0;
  M["fault_ticks"] = static_cast<double>(fault_ticks);
  M["closure_violation_max_m"] = closure_max;
  M["fk_error_max_m"] = fk_max;
  M["replay_error_max_m"] = replay_max;
  M["max_tilt_reached_deg"] = tilt_max;
  M["max_torsion_reached_deg"] = torsion_max;
  M["max_horizontal_offset_m"] = horiz_max;
  M["max_vertical_offset_m"] = vert_max;
  if (fit_F.size() > 100) {
    // Least squares F = m a + d v, and the phase of F relative to v at the push frequency.
    Eigen::MatrixXd A(fit_F.size(), 2);
    Eigen::VectorXd b(fit_F.size());
    std::complex<double> Fc = 0, vc = 0;
    for (size_t i = 0; i < fit_F.size(); ++i) {
      A(i, 0) = fit_a[i];
      A(i, 1) = fit_v[i];
      b[i] = fit_F[i];
      std::complex<double> ph = std::polar(1.0, -2 * M_PI * fit_freq * fit_t[i]);
      Fc += fit_F[i] * ph;
      vc += fit_v[i] * ph;
    }
    Eigen::Vector2d x = A.colPivHouseholderQr().solve(b);
    M["admittance_mass_kg"] = x[0];
    M["admittance_damping_Ns_per_m"] = x[1];
    double phase = std::arg(Fc / vc) * kRadToDeg;
    M["force_velocity_phase_deg"] = phase;
    (void)fit_axis;
  }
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
      checks.push_back({{"metric", c.metric}, {"value", c.value},
                        {"min", std::isfinite(c.min) ? json(c.min) : json(nullptr)},
                        {"max", std::isfinite(c.max) ? json(c.max) : json(nullptr)}, {"pass", c.pass}});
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
      mj["realtime"] = {
          {"sched_fifo", R.sched_fifo}, {"mlockall", R.mlocked}, {"notes", R.notes},
          {"cycles", R.cycles}, {"deadline_misses", R.deadline_misses},
          {"wake_late_us", {{"p50", us(R.wake_late_ns.Percentile(0.5))}, {"p99", us(R.wake_late_ns.Percentile(0.99))}, {"max", us(R.wake_late_ns.Max())}}},
          {"period_us", {{"p50", us(R.period_ns.Percentile(0.5))}, {"p99", us(R.period_ns.Percentile(0.99))}, {"max", us(R.period_ns.Max())}}},
          {"tick_us", {{"p50", us(R.sync_to_feedback_ns.Percentile(0.5))}, {"p99", us(R.sync_to_feedback_ns.Percentile(0.99))}, {"max", us(R.sync_to_feedback_ns.Max())}}}};
    }
    res.metrics_path = (fs::path(opt.out_dir) / "metrics.json").string();
    std::ofstream(res.metrics_path) << mj.dump(2) << "\n";
  }
  return res;
}

}  // namespace rapr::sim
