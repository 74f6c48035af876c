#include "hil/sim/tick_log.h"

namespace rapr::sim {

namespace {
void WritePose(FILE* f, const robot::Pose& p) {
  Eigen::Vector4d q = p.quaternion_wxyz();
  std::fprintf(f, ",%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g", p.p_WP_W.x(), p.p_WP_W.y(), p.p_WP_W.z(),
               q[0], q[1], q[2], q[3]);
}
}  // namespace

bool TickLog::Open(const std::string& path, const std::array<std::string, 9>& joints,
                   std::string* error) {
  Close();
  f_ = std::fopen(path.c_str(), "w");
  if (!f_) {
    *error = path + ": cannot write the log";
    return false;
  }
  buffer_.resize(1 << 16);
  std::setvbuf(f_, buffer_.data(), _IOFBF, buffer_.size());
  std::fprintf(f_, "time_s,tick,phase,mode,controller_flags,drive_fault_mask,saturation_scale");
  auto names9 = [&](const char* prefix, const char* unit) {
    for (const std::string& j : joints) std::fprintf(f_, ",%s_%s_%s", prefix, j.c_str(), unit);
  };
  names9("q_meas", "rad");
  names9("qdot_est", "rad_per_s");
  names9("q_true", "rad");
  names9("tau_cmd", "Nm");
  names9("tau_applied", "Nm");
  auto pose = [&](const char* p) {
    std::fprintf(f_, ",%s_x_m,%s_y_m,%s_z_m,%s_qw,%s_qx,%s_qy,%s_qz", p, p, p, p, p, p, p);
  };
  pose("p_est");
  pose("p_true");
  pose("p_target");
  std::fprintf(f_, ",ft_fx_N,ft_fy_N,ft_fz_N,ft_tx_Nm,ft_ty_Nm,ft_tz_Nm");
  std::fprintf(f_, ",op_fx_N,op_fy_N,op_fz_N,closure_violation_m\n");
  return true;
}

void TickLog::Row(size_t phase, const plugin::TickRecord& r, const robot::Vector3d& ft_f,
                  const robot::Vector3d& ft_t, const robot::Vector3d& F, double closure) {
  if (!f_) return;
  std::fprintf(f_, "%.6f,%llu,%zu,%d,%u,%u,%.6g", r.time_s, static_cast<unsigned long long>(r.tick),
               phase, static_cast<int>(r.mode), r.controller_flags, r.drive_fault_mask,
               r.saturation_scale);
  for (double v : r.q_meas_rad) std::fprintf(f_, ",%.9g", v);
  for (double v : r.qdot_est_rad_per_s) std::fprintf(f_, ",%.7g", v);
  for (double v : r.q_true_rad) std::fprintf(f_, ",%.9g", v);
  for (double v : r.tau_cmd_Nm) std::fprintf(f_, ",%.7g", v);
  for (double v : r.tau_applied_Nm) std::fprintf(f_, ",%.7g", v);
  WritePose(f_, r.pose_est);
  WritePose(f_, r.pose_true);
  WritePose(f_, r.target.pose);
  std::fprintf(f_, ",%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.4g\n", ft_f.x(), ft_f.y(),
               ft_f.z(), ft_t.x(), ft_t.y(), ft_t.z(), F.x(), F.y(), F.z(), closure);
  if (++rows_ % 200 == 0) std::fflush(f_);
}

void TickLog::Close() {
  if (!f_) return;
  std::fflush(f_);
  std::fclose(f_);
  f_ = nullptr;
}

}  // namespace rapr::sim
