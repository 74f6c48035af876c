// `rapr metrics RUN_DIR`: the scenario metrics recomputed from a run's log alone (log.csv[.zst] and
// the sidecar log.json naming the scenario), e.g. after a run was killed (no metrics.json) or to
// check a run's own metrics. The rows go through the same accumulator as the run (RunMetrics), so
// with an undecimated log (--log-every 1) the figures agree with the run's metrics.json to the
// log's number precision (exact with --log-exact). Metrics that need plant quantities the log does
// not hold (the platform's twist and acceleration, the kinetic and spring energy) are listed as
// not recomputable, never estimated.
//
// Writes RUN_DIR/metrics_from_log.json; when the run left no metrics.json (killed), also
// RUN_DIR/metrics.json (marked "from_log") so that `rapr report` and `--report` work. Exit codes:
// 0 recomputed (and agreeing with metrics.json when present), 1 a recomputed metric disagrees,
// 2 bad input (no log, malformed log or sidecar, scenario file gone), 3 the output cannot be
// written (or the report's environment is missing).
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "hil/cli/command_registry.h"
#include "hil/render/report.h"
#include "hil/sim/log_reader.h"
#include "hil/sim/metrics.h"
#include "plugin/robot/robot_description.h"

namespace rapr::cli {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// The metrics RunMetrics computes from quantities the log does not hold.
const char* const kNotInLog[] = {"peak_linear_accel_mps2",      "peak_angular_accel_rad_per_s2",
                                 "passivity_excess_J",          "admittance_mass_kg",
                                 "admittance_damping_Ns_per_m", "force_velocity_phase_deg"};

// Recomputes the metrics from the log's rows. `warnings` collects what limits the result.
std::map<std::string, double> MetricsFromLog(const sim::Scenario& sc, const sim::LogTable& t,
                                             std::vector<std::string>* warnings) {
  const robot::RobotDescription desc = robot::LoadRobotDescription(sc.robot_file);
  const double T = sc.period_us * 1e-6;
  sim::RunMetrics m(sc, desc.home, T);
  auto pose_cols = [&](const std::string& p) {
    std::array<const std::vector<double>*, 7> a{};
    const char* s[] = {"_x_m", "_y_m", "_z_m", "_qw", "_qx", "_qy", "_qz"};
    for (int i = 0; i < 7; ++i) a[i] = &t.col(p + s[i]);
    return a;
  };
  const auto P_true = pose_cols("p_true"), P_tgt = pose_cols("p_target"),
             P_est = pose_cols("p_est");
  const auto& time = t.col("time_s");
  const auto& tick = t.col("tick");
  const auto& phase = t.col("phase");
  const auto& flags = t.col("controller_flags");
  const auto& closure = t.col("closure_violation_m");
  const auto &fx = t.col("ft_fx_N"), &fy = t.col("ft_fy_N"), &fz = t.col("ft_fz_N");
  const auto &ox = t.col("op_fx_N"), &oy = t.col("op_fy_N"), &oz = t.col("op_fz_N");
  std::vector<const std::vector<double>*> tau;
  for (size_t i = 0; i < t.names.size(); ++i) {
    const std::string& n = t.names[i];
    if (n.rfind("tau_cmd_", 0) == 0 && n.size() > 11 && n.compare(n.size() - 3, 3, "_Nm") == 0)
      tau.push_back(&t.columns[i]);
  }
  if (tau.size() != 9)
    throw sim::LogReadError(t.path + ": " + std::to_string(tau.size()) +
                            " tau_cmd_*_Nm columns, 9 expected");
  auto pose_at = [](const std::array<const std::vector<double>*, 7>& a, size_t r) {
    return robot::Pose::FromQuaternion(
        robot::Vector3d((*a[0])[r], (*a[1])[r], (*a[2])[r]),
        Eigen::Vector4d((*a[3])[r], (*a[4])[r], (*a[5])[r], (*a[6])[r]));
  };
  const size_t n = t.rows();
  bool gap = false;
  size_t cur = SIZE_MAX, taught = 0;
  double phase_t0 = 0;
  for (size_t r = 0; r < n; ++r) {
    if (!(phase[r] >= 0) || phase[r] >= static_cast<double>(sc.phases.size()))
      throw sim::LogReadError(t.path + ":" + std::to_string(r + 2) + ": column 'phase': " +
                              std::to_string(phase[r]) + " is not a phase of " + sc.file);
    if (r > 0 && tick[r] != tick[r - 1] + 1) gap = true;
    const size_t pi = static_cast<size_t>(phase[r]);
    if (pi != cur) {
      // The platform's position at the phase start: the plant's pose before the phase's first
      // step = the previous row's (after its step); the robot's home for the first phase.
      const robot::Vector3d p0 = r == 0 ? desc.home.p_WP_W : pose_at(P_true, r - 1).p_WP_W;
      taught = 0;  // the poses the teach phases before this one recorded
      for (size_t k = 0; k < pi; ++k)
        for (double ts : sc.phases[k].record_at_s) taught += ts < sc.phases[k].duration_s;
      cur = pi;
      phase_t0 = time[r];
      m.BeginPhase(sc.phases[pi], p0, sim::ReplayCheckTimes(sc.phases[pi], time[r], taught, T),
                   sim::HoldEndTimes(sc.phases[pi], time[r], T));
    }
    sim::TickRow row;
    row.tick = static_cast<uint64_t>(tick[r]);
    row.time_s = time[r];
    row.time_after_s = time[r] + T;
    row.phase = static_cast<uint32_t>(pi);
    row.phase_time_s = time[r] - phase_t0;
    row.controller_flags = static_cast<uint32_t>(flags[r]);
    for (int j = 0; j < 9; ++j) row.tau_cmd_Nm[j] = (*tau[j])[r];
    row.pose_true = pose_at(P_true, r);
    row.pose_target = pose_at(P_tgt, r);
    row.pose_est = pose_at(P_est, r);
    row.closure_violation_m = closure[r];
    row.ft_force_N = robot::Vector3d(fx[r], fy[r], fz[r]);
    row.op_force_N = robot::Vector3d(ox[r], oy[r], oz[r]);
    m.Add(row);
  }
  if (gap)
    warnings->push_back(t.path +
                        ": the log skips ticks (--log-every > 1): maxima and counts are over the "
                        "logged ticks only");
  std::map<std::string, double> M = m.Finish();
  for (const char* k : kNotInLog) M.erase(k);
  return M;
}

// Agreement of a recomputed metric with the run's: the log's compact numbers have 4 to 9
// significant digits (log_schema.cc), so a relative 1e-4 plus an absolute 1e-8 (m, N, N m).
bool Agree(double run, double log) {
  if (std::isnan(run) || std::isnan(log)) return std::isnan(run) && std::isnan(log);
  return std::abs(run - log) <= 1e-4 * std::max(std::abs(run), std::abs(log)) + 1e-8;
}

CommandRegistrar reg(62, [](CLI::App& app, int* exit_code) {
  auto* sub = app.add_subcommand(
      "metrics",
      "Recompute a run's metrics from its log alone (RUN_DIR/log.csv[.zst] + log.json); compare "
      "with its metrics.json");
  auto dir = std::make_shared<std::string>();
  auto report = std::make_shared<bool>(false);
  sub->add_option("run_dir", *dir, "A run directory of `rapr run`")->required();
  sub->add_flag("--report", *report, "Also write RUN_DIR/report.html (rapr report)");
  sub->callback([=]() {
    const fs::path d(*dir);
    const fs::path side = d / "log.json";
    std::ifstream sf(side);
    if (!sf) throw Exit{kExitBadInput, side.string() + ": cannot read the run's sidecar"};
    json sj;
    try {
      sj = json::parse(sf);
    } catch (const json::exception& e) {
      throw Exit{kExitBadInput, side.string() + ": malformed JSON: " + e.what()};
    }
    if (!sj.is_object() || !sj.contains("scenario_file") || !sj["scenario_file"].is_string())
      throw Exit{kExitBadInput, side.string() + ": key 'scenario_file': missing or not a string"};
    const std::string sc_file = sj["scenario_file"].get<std::string>();
    sim::Scenario sc;
    try {
      sc = sim::LoadScenario(sc_file, SourceDir());
      if (sj.contains("plant_robot_file") && sj["plant_robot_file"].is_string())
        sc.plant_robot_file = sj["plant_robot_file"].get<std::string>();
    } catch (const sim::ScenarioError& e) {
      throw Exit{kExitBadInput, side.string() + ": scenario_file: " + e.what()};
    } catch (const std::exception& e) {
      throw Exit{kExitBadInput, side.string() + ": scenario_file: " + e.what()};
    }
    std::vector<std::string> warnings;
    std::map<std::string, double> M;
    sim::LogTable t;
    try {
      t = sim::ReadLog(d.string());
      warnings = t.warnings;
      M = MetricsFromLog(sc, t, &warnings);
    } catch (const sim::LogReadError& e) {
      throw Exit{kExitBadInput, e.what()};
    } catch (const std::exception& e) {  // the robot file (changed since the run)
      throw Exit{kExitBadInput, sc.robot_file + ": " + e.what()};
    }
    for (const auto& w : warnings) std::cerr << "rapr: warning: " << w << "\n";
    const size_t warned = warnings.size();
    // The run's own metrics, when it wrote them.
    json run_metrics;
    const fs::path mpath = d / "metrics.json";
    bool have_run = false;
    if (std::ifstream mf(mpath); mf) {
      try {
        json mj = json::parse(mf);
        if (mj.contains("metrics") && mj["metrics"].is_object() && !mj.value("from_log", false)) {
          run_metrics = mj["metrics"];
          have_run = true;
        }
      } catch (const json::exception& e) {
        throw Exit{kExitBadInput, mpath.string() + ": malformed JSON: " + e.what()};
      }
    }
    // Compared only when the log holds every tick the run did: a decimated log (--log-every)
    // sees fewer maxima, a log cut short (killed, full disk) fewer ticks.
    const int every =
        sj.contains("log_every_n_ticks") && sj["log_every_n_ticks"].is_number_integer()
            ? sj["log_every_n_ticks"].get<int>()
            : 1;
    if (have_run && every != 1) {
      warnings.push_back("the log holds every " + std::to_string(every) +
                         "th tick: not compared with the run's metrics.json");
      have_run = false;
    }
    if (have_run && run_metrics.contains("ticks") && run_metrics["ticks"].is_number() &&
        run_metrics["ticks"].get<double>() != M["ticks"]) {
      warnings.push_back("the log holds " + std::to_string(t.rows()) + " of the run's " +
                         std::to_string(run_metrics["ticks"].get<uint64_t>()) +
                         " ticks (cut short): not compared with the run's metrics.json");
      have_run = false;
    }
    for (size_t i = warned; i < warnings.size(); ++i)
      std::cerr << "rapr: warning: " << warnings[i] << "\n";
    std::cout << "metrics of " << sc.name << " from " << t.path << " (" << t.rows() << " rows)\n"
              << std::defaultfloat << std::setprecision(7);
    bool all_agree = true;
    json out_m, cmp = json::array();
    for (const auto& [k, v] : M) {
      out_m[k] = v;
      std::cout << "  " << std::left << std::setw(34) << k << std::setw(14) << v;
      if (have_run && run_metrics.contains(k) && run_metrics[k].is_number()) {
        const double rv = run_metrics[k].get<double>();
        const bool ok = Agree(rv, v);
        all_agree &= ok;
        cmp.push_back({{"metric", k}, {"run", rv}, {"from_log", v}, {"agree", ok}});
        std::cout << " run " << std::setw(14) << rv << (ok ? " agrees" : " DIFFERS");
      }
      std::cout << "\n";
    }
    for (const char* k : kNotInLog)
      if (have_run && run_metrics.contains(k))
        std::cout << "  " << std::left << std::setw(34) << k
                  << "not recomputable (the log holds no platform twist/acceleration/energy)\n";
    json result = {
        {"scenario", sc.name},
        {"log_file", t.path},
        {"rows", t.rows()},
        {"metrics", out_m},
        {"warnings", warnings},
        {"compared", cmp},
        {"agree", all_agree},
        {"from_log", true},
        {"not_recomputable", std::vector<std::string>(std::begin(kNotInLog), std::end(kNotInLog))}};
    const fs::path opath = d / "metrics_from_log.json";
    {
      std::ofstream o(opath);
      o << result.dump(2) << "\n";
      if (!o.flush())
        throw Exit{kExitInternal, opath.string() + ": cannot write: " + std::strerror(errno)};
    }
    std::cout << "written: " << opath.string() << "\n";
    if (!fs::exists(mpath)) {  // a killed run: metrics.json for the report, marked as from the log
      json mj = {{"metrics", out_m},
                 {"scenario", sc.name},
                 {"from_log", true},
                 {"completed", false},
                 {"assertions", json::array()},
                 {"assertions_hold", false},
                 {"error", "recomputed from the log (rapr metrics)"}};
      std::ofstream o(mpath);
      o << mj.dump(2) << "\n";
      if (!o.flush())
        throw Exit{kExitInternal, mpath.string() + ": cannot write: " + std::strerror(errno)};
      std::cout << "written: " << mpath.string() << " (the run left none)\n";
    }
    if (have_run)
      std::cout << (all_agree ? "every recomputed metric agrees with the run's metrics.json\n"
                              : "SOME RECOMPUTED METRICS DIFFER from the run's metrics.json\n");
    *exit_code = all_agree ? kExitOk : kExitFailed;
    if (*report) {
      const int rc = render::ReportCommand(d.string(), "", SourceDir(), "", true, false);
      if (rc != 0) *exit_code = rc;
    }
  });
});

}  // namespace
}  // namespace rapr::cli
