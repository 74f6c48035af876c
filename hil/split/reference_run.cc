#include "hil/split/reference_run.h"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "hil/sim/hil_session.h"
#include "hil/sim/trajectory.h"
#include "hil/split/split_common.h"
#include "plugin/mujoco/rapr_plugin.h"

namespace rapr::split {

namespace fs = std::filesystem;

std::string RunInProcessReference(const std::string& scenario_file, const std::string& source_dir,
                                  const std::string& out_dir) {
  sim::Scenario sc;
  try {
    sc = sim::LoadScenario(scenario_file, source_dir);
  } catch (const std::exception& e) {
    return e.what();
  }
  std::string e;
  std::unique_ptr<sim::HilSession> session = sim::HilSession::Create(sc, &e);
  if (!session) return e;
  mjModel* m = session->model();
  mjData* d = session->data();
  plugin::HilPlugin* P = &session->plugin();
  const int handle_body = P->handle_body();
  const int ft_site = mj_name2id(m, mjOBJ_SITE, "handle_ft");
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  FILE* pl = std::fopen((fs::path(out_dir) / "plant.csv").string().c_str(), "w");
  FILE* cl = std::fopen((fs::path(out_dir) / "controller.csv").string().c_str(), "w");
  if (!pl || !cl) {
    if (pl) std::fclose(pl);
    if (cl) std::fclose(cl);
    return out_dir + ": cannot write the reference logs";
  }
  std::fprintf(pl, "time_s,tick,phase");
  const std::array<std::string, 9> joint_names = robot::JointNames(P->robot());
  detail::Names9(pl, joint_names, "q_true", "rad");
  detail::Names9(pl, joint_names, "tau_applied", "Nm");
  detail::PoseNames(pl, "p_true");
  std::fprintf(pl,
               ",ft_fx_N,ft_fy_N,ft_fz_N,ft_tx_Nm,ft_ty_Nm,ft_tz_Nm,op_fx_N,op_fy_N,op_fz_N,"
               "closure_violation_m\n");
  std::fprintf(cl, "time_s,tick,phase,mode,controller_flags,drive_fault_mask,saturation_scale");
  detail::Names9(cl, joint_names, "q_meas", "rad");
  detail::Names9(cl, joint_names, "qdot_est", "rad_per_s");
  detail::Names9(cl, joint_names, "tau_cmd", "Nm");
  detail::PoseNames(cl, "p_est");
  detail::PoseNames(cl, "p_target");
  std::fprintf(cl, "\n");

  const double T = sc.period_us * 1e-6;
  robot::Pose start_pose = P->robot().home;
  control::ControlMode prev_mode = control::ControlMode::kTask;
  std::vector<robot::Pose> taught;
  std::string error;
  for (size_t pi = 0; pi < sc.phases.size() && error.empty(); ++pi) {
    const sim::Phase& ph = sc.phases[pi];
    const double t0 = d->time;
    if (pi > 0 && prev_mode != control::ControlMode::kTask) start_pose = P->last_tick().pose_est;
    sim::Trajectory traj(ph.trajectory, start_pose, t0, taught);
    P->controller().SetMode(ph.mode);
    P->SetTargetSource(&traj);
    const uint64_t n = static_cast<uint64_t>(std::llround(ph.duration_s / T));
    sim::Vector3d handle_start =
        handle_body >= 0 ? sim::Vector3d(Eigen::Map<const sim::Vector3d>(d->xpos + 3 * handle_body))
                         : sim::Vector3d::Zero();
    Eigen::Matrix3d R_grip = Eigen::Matrix3d::Identity();
    if (handle_body >= 0)
      R_grip =
          Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * handle_body);
    size_t rec_idx = 0;
    for (uint64_t k = 0; k < n; ++k) {
      const double tp = d->time - t0;
      sim::Vector3d F, Tq;
      sim::ApplyOperatorWrench(m, d, ph.op, handle_body, handle_start, R_grip, tp, &F, &Tq);
      for (int s = 0; s < sc.substeps; ++s) mj_step(m, d);
      if (!std::isfinite(d->qpos[0])) {
        error = "the in-process reference diverged";
        break;
      }
      const plugin::TickRecord& r = P->last_tick();
      while (rec_idx < ph.record_at_s.size() && tp + 1e-12 >= ph.record_at_s[rec_idx]) {
        taught.push_back(r.pose_est);
        ++rec_idx;
      }
      sim::Vector3d ft_f = sim::Vector3d::Zero(), ft_t = sim::Vector3d::Zero();
      if (ft_site >= 0) {
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> Rs(d->site_xmat +
                                                                          9 * ft_site);
        ft_f = -(Rs * r.ft_wrench.head<3>());
        ft_t = -(Rs * r.ft_wrench.tail<3>());
      }
      double closure = 0;
      for (int i = 0; i < d->nefc; ++i)
        if (d->efc_type[i] == mjCNSTR_EQUALITY)
          closure = std::max(closure, std::abs(d->efc_pos[i]));
      std::fprintf(pl, "%.17g,%llu,%zu", r.time_s, static_cast<unsigned long long>(r.tick), pi);
      for (double v : r.q_true_rad) std::fprintf(pl, ",%.17g", v);
      for (double v : r.tau_applied_Nm) std::fprintf(pl, ",%.17g", v);
      detail::WritePose(pl, r.pose_true);
      std::fprintf(pl, ",%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", ft_f.x(),
                   ft_f.y(), ft_f.z(), ft_t.x(), ft_t.y(), ft_t.z(), F.x(), F.y(), F.z(), closure);
      std::fprintf(cl, "%.17g,%llu,%zu,%d,%u,%u,%.17g", r.time_s,
                   static_cast<unsigned long long>(r.tick), pi, static_cast<int>(r.mode),
                   r.controller_flags, r.drive_fault_mask, r.saturation_scale);
      for (double v : r.q_meas_rad) std::fprintf(cl, ",%.17g", v);
      for (double v : r.qdot_est_rad_per_s) std::fprintf(cl, ",%.17g", v);
      for (double v : r.tau_cmd_Nm) std::fprintf(cl, ",%.17g", v);
      detail::WritePose(cl, r.pose_est);
      detail::WritePose(cl, r.target.pose);
      std::fprintf(cl, "\n");
    }
    prev_mode = ph.mode;
    start_pose = traj.final_pose();
  }
  std::fclose(pl);
  std::fclose(cl);
  return error;
}

}  // namespace rapr::split
