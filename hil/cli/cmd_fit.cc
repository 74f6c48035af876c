// `rapr fit dynamics RUN_DIR... --out FITTED.yaml`: identification of the robot's dynamics from run
// logs (measured angles and applied torques only) with rapr::fit on Ceres. Writes the fitted robot
// file, fit.json and fit.md beside it.
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "hil/cli/command_registry.h"
#include "hil/fit/dynamics_fit.h"
#include "hil/sim/log_reader.h"
#include "hil/sim/scenario.h"
#include "hil/sim/trajectory.h"
#include "plugin/robot/dynamics.h"
#include "plugin/robot/robot_description.h"

namespace rapr::cli {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::string G(double v, int prec = 6) {
  if (!std::isfinite(v)) return "—";
  char b[48];
  std::snprintf(b, sizeof b, "%.*g", prec, v);
  return b;
}

// The plant's robot file named by a run's sidecar (log.json), or "" when none.
std::string PlantRobotFile(const std::string& run_dir) {
  std::ifstream f(fs::path(run_dir) / "log.json");
  if (!f) return {};
  json j;
  try {
    f >> j;
  } catch (const std::exception&) {
    return {};
  }
  if (j.contains("plant_robot_file") && j["plant_robot_file"].is_string())
    return j["plant_robot_file"];
  if (j.contains("plant") && j["plant"].is_object() && j["plant"].contains("robot_file") &&
      j["plant"]["robot_file"].is_string())
    return j["plant"]["robot_file"];
  if (j.contains("robot_file") && j["robot_file"].is_string()) return j["robot_file"];
  return {};
}

fit::ProcessedSamples LoadRun(const std::string& run, const std::array<std::string, 9>& joints,
                              const fit::PreprocessOptions& pre) {
  sim::LogTable t;
  try {
    t = sim::ReadLog(run);
  } catch (const sim::LogReadError& e) {
    throw Exit{kExitBadInput, e.what()};
  }
  try {
    const fit::JointSamples s = fit::SamplesFromColumns({t.path, &t.names, &t.columns}, joints);
    return fit::Preprocess(s, pre);
  } catch (const fit::FitInputError& e) {
    throw Exit{kExitBadInput, e.what()};
  }
}

struct FitArgs {
  std::vector<std::string> runs, validate;
  std::string robot = DefaultRobotPath(), out, truth, loss = "none";
  double cutoff_hz = 20, tau_cutoff_hz = 20, loss_scale = 0.05, v_s = 0.005;
  int decimate = 8;
  bool no_offsets = false;
};

void RunFitDynamics(const FitArgs& a, int* exit_code) {
  robot::RobotDescription nominal;
  try {
    nominal = robot::LoadRobotDescription(a.robot);
  } catch (const robot::RobotFileError& e) {
    throw Exit{kExitBadInput, e.what()};
  }
  const auto joints = robot::JointNames(nominal);
  fit::DynamicsFitOptions o;
  o.preprocess.cutoff_hz = a.cutoff_hz;
  o.preprocess.tau_cutoff_hz = a.tau_cutoff_hz;
  o.preprocess.decimate = a.decimate;
  o.smooth_sign_velocity_rad_per_s = a.v_s;
  o.fit_torque_offsets = !a.no_offsets;
  if (a.loss == "huber")
    o.solver.loss = fit::RobustLoss::kHuber;
  else if (a.loss == "cauchy")
    o.solver.loss = fit::RobustLoss::kCauchy;
  else if (a.loss != "none")
    throw Exit{kExitBadInput, "--loss must be none, huber or cauchy"};
  o.solver.loss_scale = a.loss_scale;
  std::vector<fit::ProcessedSamples> data, val;
  for (const auto& r : a.runs) data.push_back(LoadRun(r, joints, o.preprocess));
  for (const auto& r : a.validate) val.push_back(LoadRun(r, joints, o.preprocess));
  fit::DynamicsFit f;
  try {
    f = fit::FitDynamics(nominal, data, o);
  } catch (const fit::FitInputError& e) {
    throw Exit{kExitBadInput, e.what()};
  }
  if (!f.result.IsSolutionUsable())
    throw Exit{kExitFailed, "the Ceres solve did not give a usable solution: " + f.result.message};

  // Truth, when the plant's robot file is known.
  std::string truth_file = a.truth.empty() ? PlantRobotFile(a.runs.front()) : a.truth;
  Eigen::VectorXd truth;
  if (!truth_file.empty()) {
    try {
      truth = fit::DynamicsParametersOf(robot::LoadRobotDescription(truth_file));
    } catch (const std::exception& e) {
      std::cerr << "rapr fit: truth file " << truth_file << " not used: " << e.what() << "\n";
      truth_file.clear();
    }
  }
  const auto& id = f.identifiability;
  const int P = fit::kNumDynamicsParameters;
  // The value each kept parameter really estimates in terms of the truth (its combination).
  Eigen::VectorXd truth_combo = Eigen::VectorXd::Constant(P, std::nan(""));
  std::vector<std::string> combo_text(P);
  std::vector<int> kept_pos(P, -1);
  for (size_t c = 0; c < id.kept.size(); ++c) kept_pos[id.kept[c]] = static_cast<int>(c);
  for (size_t c = 0; c < id.kept.size(); ++c) {
    const int k = id.kept[c];
    double v = truth.size() ? truth[k] : std::nan("");
    for (size_t j = 0; j < id.dropped.size(); ++j) {
      const double beta = id.beta[j][c];
      if (std::abs(beta) < 1e-6) continue;
      combo_text[k] +=
          (beta > 0 ? " + " : " − ") + G(std::abs(beta), 4) + "·" + f.names[id.dropped[j]];
      if (truth.size()) v += beta * (truth[id.dropped[j]] - f.nominal[id.dropped[j]]);
    }
    truth_combo[k] = v;
  }

  std::vector<std::string> warnings;
  const robot::RobotDescription fitted =
      fit::DescriptionFromParameters(nominal, f.fitted, &warnings);
  const fs::path out(a.out);
  const fs::path dir = out.parent_path().empty() ? fs::path(".") : out.parent_path();
  fs::create_directories(dir);
  std::string runs_text;
  for (const auto& r : a.runs) runs_text += " " + r;
  {
    std::ofstream yf(out);
    yf << robot::WriteRobotDescription(fitted, "Fitted by `rapr fit dynamics" + runs_text +
                                                   " --robot " + a.robot +
                                                   "`.\nGeometry, limits, gains: the nominal "
                                                   "file's. Inertial values and per-joint friction "
                                                   "fitted\n(held parameters at nominal; see "
                                                   "fit.md). Torque offsets are in fit.json only.");
    if (!yf) throw Exit{kExitInternal, "cannot write " + a.out};
  }
  const double val_rms =
      val.empty() ? std::nan("")
                  : fit::TorqueRms(fit::DynamicsRegressor(nominal, a.v_s), val, f.fitted);
  const double val_rms_nom =
      val.empty() ? std::nan("")
                  : fit::TorqueRms(fit::DynamicsRegressor(nominal, a.v_s), val, f.nominal);

  json j;
  j["runs"] = a.runs;
  j["validate"] = a.validate;
  j["nominal_robot_file"] = a.robot;
  j["fitted_robot_file"] = a.out;
  j["truth_robot_file"] = truth_file;
  j["samples"] = f.samples;
  j["options"] = {{"cutoff_hz", a.cutoff_hz},
                  {"tau_cutoff_hz", a.tau_cutoff_hz},
                  {"decimate", a.decimate},
                  {"smooth_sign_velocity_rad_per_s", a.v_s},
                  {"loss", a.loss},
                  {"loss_scale", a.loss_scale},
                  {"torque_offsets", !a.no_offsets}};
  j["ceres"] = {{"termination_type", fit::TerminationName(f.result.termination_type)},
                {"message", f.result.message},
                {"usable", f.result.IsSolutionUsable()},
                {"iterations", f.result.iterations},
                {"initial_cost", f.result.initial_cost},
                {"final_cost", f.result.final_cost},
                {"covariance", f.result.covariance_algorithm},
                {"covariance_ok", f.result.covariance_ok},
                {"solve_time_s", f.result.solve_time_s},
                {"brief_report", f.result.brief_report}};
  j["identifiability"] = {{"rank", id.rank},
                          {"columns", P},
                          {"condition_number", id.condition_number},
                          {"singular_values", std::vector<double>(id.singular_values.data(),
                                                                  id.singular_values.data() +
                                                                      id.singular_values.size())}};
  j["torque_rms_Nm"] = {{"fit_data", f.torque_rms_Nm},
                        {"fit_data_nominal", f.torque_rms_nominal_Nm},
                        {"validation", val_rms},
                        {"validation_nominal", val_rms_nom}};
  j["warnings"] = warnings;
  json params = json::array();
  for (int k = 0; k < P; ++k) {
    json p = {{"name", f.names[k]},
              {"nominal", f.nominal[k]},
              {"fitted", f.fitted[k]},
              {"identifiable", kept_pos[k] >= 0}};
    if (kept_pos[k] >= 0) {
      p["sigma"] = f.sigma[k];
      if (!combo_text[k].empty()) p["estimates"] = f.names[k] + combo_text[k];
      if (truth.size()) {
        p["truth"] = truth_combo[k];
        p["error_percent"] = 100 * (f.fitted[k] - truth_combo[k]) / std::abs(truth_combo[k]);
      }
    } else if (truth.size()) {
      p["truth"] = truth[k];
    }
    params.push_back(p);
  }
  j["parameters"] = params;
  std::ofstream(dir / "fit.json") << j.dump(2) << "\n";

  std::ostringstream md;
  md << "# Dynamics fit\n\n`rapr fit dynamics" << runs_text << " --robot " << a.robot << " --out "
     << a.out << "`\n\n- samples: " << f.samples << " (after a " << a.cutoff_hz
     << " Hz zero-phase filter, decimation " << a.decimate
     << ")\n- Ceres: " << fit::TerminationName(f.result.termination_type) << ", "
     << f.result.iterations << " iterations, " << f.result.message << "\n- regressor: rank "
     << id.rank << " of " << P << ", condition number (scaled, identifiable columns) "
     << G(id.condition_number, 4) << "\n- torque RMS per joint: fit data " << G(f.torque_rms_Nm, 4)
     << " N·m (nominal model " << G(f.torque_rms_nominal_Nm, 4) << ")";
  if (!val.empty())
    md << "; validation " << G(val_rms, 4) << " N·m (nominal " << G(val_rms_nom, 4) << ")";
  md << "\n- truth: "
     << (truth_file.empty() ? "unknown (the sidecar names no plant robot file)"
                            : "`" + truth_file + "`")
     << "\n\n| parameter | nominal | fitted | σ | σ % | truth | error % "
        "|\n|---|---|---|---|---|---|---|\n";
  for (int k = 0; k < P; ++k) {
    md << "| " << f.names[k] << " | " << G(f.nominal[k]) << " | ";
    if (kept_pos[k] >= 0) {
      md << G(f.fitted[k]) << " | " << G(f.sigma[k], 3) << " | "
         << G(100 * f.sigma[k] / std::abs(f.fitted[k]), 3) << " | "
         << (truth.size() ? G(truth_combo[k]) : "—") << " | "
         << (truth.size() ? G(100 * (f.fitted[k] - truth_combo[k]) / std::abs(truth_combo[k]), 3)
                          : "—")
         << " |\n";
    } else {
      md << "held | — | — | " << (truth.size() ? G(truth[k]) : "—") << " | not identifiable |\n";
    }
  }
  md << "\n## Identifiable combinations\n\nEach parameter below is held at its nominal value; the "
        "fitted ones "
        "on the right absorb it (rank from the column-scaled regressor):\n\n";
  for (size_t jn = 0; jn < id.dropped.size(); ++jn) {
    md << "- " << f.names[id.dropped[jn]] << ": ";
    std::string s;
    for (size_t c = 0; c < id.kept.size(); ++c)
      if (std::abs(id.beta[jn][c]) > 1e-6)
        s += (s.empty() ? "" : ", ") + f.names[id.kept[c]] + " (" + G(id.beta[jn][c], 4) + ")";
    md << (s.empty() ? "invisible in these logs" : "in " + s) << "\n";
  }
  if (!warnings.empty()) {
    md << "\n## Written with nominal values\n\n";
    for (const auto& w : warnings) md << "- " << w << "\n";
  }
  std::ofstream(dir / "fit.md") << md.str();

  std::cout << "rapr fit dynamics: " << f.samples << " samples, rank " << id.rank << "/" << P
            << ", cond " << G(id.condition_number, 4) << ", "
            << fit::TerminationName(f.result.termination_type) << "; torque RMS "
            << G(f.torque_rms_Nm, 4) << " N·m (nominal " << G(f.torque_rms_nominal_Nm, 4) << ")";
  if (!val.empty())
    std::cout << ", validation " << G(val_rms, 4) << " N·m (nominal " << G(val_rms_nom, 4) << ")";
  std::cout << "\n  wrote " << a.out << ", " << (dir / "fit.json").string() << ", "
            << (dir / "fit.md").string() << "\n";
  for (const auto& w : warnings) std::cout << "  note: " << w << "\n";
  *exit_code = kExitOk;
}

// `rapr bench fit`: a 60 s log at 2 kHz (written by the model itself along a smooth motion, 26
// columns as rapr run names them) fitted end to end, against one pass over the log (read +
// filtering + regressor build) measured in the same run; and the regressor's cost per sample
// against the double model it replaces (RobotDynamics::Compute + LinkInertia) and against
// differentiating that model numerically in the 53 parameters (what a Jet<53> pass would stand in
// for).
int BenchFit(int scale) {
  using clock = std::chrono::steady_clock;
  auto secs = [](clock::time_point a) {
    return std::chrono::duration<double>(clock::now() - a).count();
  };
  const robot::RobotDescription nominal = robot::LoadRobotDescription(DefaultRobotPath());
  const robot::RobotDescription truth_d = robot::LoadRobotDescription(
      (fs::path(SourceDir()) / "scenes/robot/asbuilt/rapr9_asbuilt.yaml").string());
  const auto joints = robot::JointNames(nominal);
  fit::DynamicsRegressor reg(nominal, 0.005);
  const Eigen::VectorXd truth = fit::DynamicsParametersOf(truth_d);
  const double h = 0.0005, duration = 60.0;
  const sim::Scenario sc = sim::LoadScenario(
      (fs::path(SourceDir()) / "scenes/scenarios/excite.yaml").string(), SourceDir());
  sim::FourierSpec fourier;
  for (const auto& ph : sc.phases)
    for (const auto& seg : ph.trajectory)
      if (seg.kind == sim::Segment::Kind::kFourier) fourier = seg.fourier;
  if (fourier.sin.empty())
    throw Exit{kExitInternal, "scenes/scenarios/excite.yaml has no fourier segment"};
  const double period = 1.0 / fourier.base_frequency_hz;
  const fs::path dir = fs::temp_directory_path() / ("rapr_bench_fit_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  {
    std::ofstream f(dir / "log.csv");
    f << "time_s";
    for (const auto& n : joints) f << ",q_meas_" << n << "_rad";
    for (const auto& n : joints) f << ",tau_applied_" << n << "_Nm";
    f << "\n";
    fit::RegressorRow Y;
    robot::KinematicState st;
    char buf[40];
    for (int n = 0; n * h <= duration; ++n) {
      const double t = n * h;
      // The shipped excitation's target (scenes/scenarios/excite.yaml), repeated for 60 s.
      control::Target tg;
      sim::SampleFourier(fourier, nominal.home, std::fmod(t, period), &tg);
      const robot::Pose& pose = tg.pose;
      const robot::Vector6d& tw = tg.twist;
      const robot::Vector6d& ta = tg.accel;
      robot::Vector9d q, qd, qdd;
      if (!reg.EvaluateAtPose(pose, tw, ta, &Y, &q, &qd, &qdd, &st)) continue;
      const robot::Vector9d tau = st.J * (st.J.transpose() * st.J).ldlt().solve(Y * truth);
      std::snprintf(buf, sizeof buf, "%.6f", t);
      f << buf;
      for (int k = 0; k < 9; ++k) std::snprintf(buf, sizeof buf, ",%.9g", q[k]), f << buf;
      for (int k = 0; k < 9; ++k) std::snprintf(buf, sizeof buf, ",%.7g", tau[k]), f << buf;
      f << "\n";
    }
  }
  fit::DynamicsFitOptions o;
  o.smooth_sign_velocity_rad_per_s = 0.005;
  const int reps = std::max(1, scale);
  double pass_s = 1e9, fit_s = 1e9;
  fit::DynamicsFit f;
  size_t rows = 0;
  for (int r = 0; r < reps + 1; ++r) {
    // One pass: read + samples + filter/differentiate + regressor rows.
    auto t0 = clock::now();
    sim::LogTable t = sim::ReadLog(dir.string());
    const auto samples = fit::SamplesFromColumns({t.path, &t.names, &t.columns}, joints);
    const auto p = fit::Preprocess(samples, o.preprocess);
    Eigen::MatrixXd A;
    Eigen::VectorXd b;
    int used = 0;
    fit::BuildRows(reg, {p}, &A, &b, &used);
    pass_s = std::min(pass_s, secs(t0));
    rows = t.rows();
    // The whole fit: read + preprocess + rows + identifiability + Ceres + covariance.
    t0 = clock::now();
    sim::LogTable t2 = sim::ReadLog(dir.string());
    const auto p2 = fit::Preprocess(
        fit::SamplesFromColumns({t2.path, &t2.names, &t2.columns}, joints), o.preprocess);
    f = fit::FitDynamics(nominal, {p2}, o);
    fit_s = std::min(fit_s, secs(t0));
  }
  // Per-sample costs: the analytic regressor vs the double model and a numerical Jacobian of it.
  const int N = 2000;
  robot::RobotDynamics dyn(nominal);
  fit::RegressorRow Y;
  robot::KinematicState st;
  robot::Vector9d q, qd, qdd;
  robot::Vector6d tw, ta;
  tw << 0.1, -0.05, 0.08, 0.5, -0.3, 0.7;
  ta << 1, 2, -1, 5, -3, 4;
  reg.EvaluateAtPose(nominal.home, tw, ta, &Y, &q, &qd, &qdd, &st);
  double sink = 0;
  auto t0 = clock::now();
  for (int n = 0; n < N; ++n) {
    reg.Evaluate(q, qd, qdd, &Y, &st);
    sink += Y(2, 0);
  }
  const double reg_us = secs(t0) / N * 1e6;
  robot::Matrix96d Jdot;
  robot::DynamicsTerms terms;
  robot::DynamicsOptions dopt;
  dopt.include_link_inertia = true;
  t0 = clock::now();
  for (int n = 0; n < N; ++n) {
    robot::Pose x;
    reg.kinematics().ForwardKinematics(q, &x);
    reg.kinematics().Evaluate(x, q, &st);
    const robot::Vector6d t = reg.kinematics().TwistFromJointVelocity(st, qd);
    reg.kinematics().JacobianDerivative(st, t, &Jdot);
    dyn.Compute(st, t, Jdot, dopt, &terms);
    sink += (terms.M * ta + terms.C * t + terms.g)[2];
  }
  const double model_us = secs(t0) / N * 1e6;
  // Numerical Jacobian in theta: 2 x 53 model evaluations per sample (central differences), each
  // needing a RobotDescription with one parameter moved: measured on the dynamics part alone.
  t0 = clock::now();
  const int Nn = 50;
  for (int n = 0; n < Nn; ++n)
    for (int k = 0; k < 2 * fit::kNumDynamicsParameters; ++k) {
      dyn.Compute(st, tw, Jdot, dopt, &terms);
      sink += terms.g[2];
    }
  const double numdiff_us = secs(t0) / Nn * 1e6;
  fs::remove_all(dir);
  std::printf(
      "rapr bench fit (%zu rows = %.0f s at 2 kHz, %d samples after decimation; best of %d)\n",
      rows, duration, f.samples, reps + 1);
  std::printf("  one pass (read + filter + regressor rows)   %8.3f s\n", pass_s);
  std::printf(
      "  full fit (the same + identifiability + Ceres + covariance)  %8.3f s  = %.2f x one pass "
      "(target <= 5 s: %s)\n",
      fit_s, fit_s / pass_s, fit_s <= 5.0 ? "met" : "NOT met");
  std::printf(
      "  Ceres: %s, %d iterations, solve %.3f s, covariance %.3f s (%s); torque RMS %.3g N m\n",
      fit::TerminationName(f.result.termination_type).c_str(), f.result.iterations,
      f.result.solve_time_s, f.result.covariance_time_s, f.result.covariance_algorithm.c_str(),
      f.torque_rms_Nm);
  std::printf(
      "  per sample: analytic regressor Y (6 x 53, FK + J + J_dot included) %.2f us; the double "
      "model "
      "(FK + J + J_dot + M, C, g with links) %.2f us = %.2f x; the model's dynamics differentiated "
      "numerically in theta (106 evaluations) %.1f us = %.0f x the regressor\n",
      reg_us, model_us, reg_us / model_us, numdiff_us, numdiff_us / reg_us);
  if (sink == 12345.678) std::printf(" \n");
  return fit_s <= 5.0 ? kExitOk : kExitFailed;
}

BenchRegistrar bench_fit(
    "fit",
    "rapr fit dynamics on a 60 s 2 kHz log: seconds, ratio to one pass over the log "
    "(read + regressor build); regressor vs model cost per sample",
    BenchFit);

CommandRegistrar reg_fit(75, [](CLI::App& app, int* exit_code) {
  auto* fit_cmd = app.add_subcommand("fit", "Identification from run logs (rapr::fit, Ceres)");
  fit_cmd->require_subcommand(1);
  auto a = std::make_shared<FitArgs>();
  auto* dyn = fit_cmd->add_subcommand(
      "dynamics",
      "Fit the dynamics (platform + payload, links, joint side, friction, torque offsets) to "
      "measured angles and applied torques; writes FITTED.yaml, fit.json, fit.md");
  dyn->add_option("runs", a->runs, "Run directories (or log.csv files) to fit")->required();
  dyn->add_option("--robot", a->robot,
                  "Nominal robot file (geometry, initial values, held parameters)");
  dyn->add_option("--out", a->out, "Fitted robot file to write (fit.json, fit.md beside it)")
      ->required();
  dyn->add_option("--validate", a->validate, "Held-out run(s): torque RMS of the fitted model");
  dyn->add_option("--truth", a->truth, "The plant's robot file (default: the sidecar's)");
  dyn->add_option("--cutoff", a->cutoff_hz, "Zero-phase low-pass of q, Hz")
      ->check(CLI::PositiveNumber)
      ->check(kFiniteNumber);
  dyn->add_option("--tau-cutoff", a->tau_cutoff_hz, "Zero-phase low-pass of tau, Hz (0: none)")
      ->check(kFiniteNumber);
  dyn->add_option("--decimate", a->decimate, "Keep every n-th sample after filtering")
      ->check(CLI::PositiveNumber)
      ->check(kFiniteNumber);
  dyn->add_option("--smooth-sign", a->v_s, "Coulomb term tanh(q_dot / v), v in rad/s")
      ->check(CLI::PositiveNumber)
      ->check(kFiniteNumber);
  dyn->add_option("--loss", a->loss, "Robust loss: none, huber, cauchy");
  dyn->add_option("--loss-scale", a->loss_scale, "Scale of the robust loss, N m")
      ->check(CLI::PositiveNumber)
      ->check(kFiniteNumber);
  dyn->add_flag("--no-offsets", a->no_offsets, "Do not fit per-joint torque offsets");
  dyn->callback([a, exit_code]() { RunFitDynamics(*a, exit_code); });
});

}  // namespace
}  // namespace rapr::cli
