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
#include "hil/fit/kinematics_fit.h"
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

// A run's sidecar (RUN_DIR/log.json), or null when it is missing or not JSON.
json ReadSidecar(const std::string& run_dir) {
  std::ifstream f(fs::path(run_dir) / "log.json");
  if (!f) return nullptr;
  try {
    json j;
    f >> j;
    return j;
  } catch (const std::exception&) {
    return nullptr;
  }
}

// j[key] (or j[outer][key] when `outer` is given) when it is a string, else "".
std::string StringAt(const json& j, const char* key, const char* outer = nullptr) {
  const json* o = &j;
  if (outer) {
    if (!j.is_object() || !j.contains(outer)) return {};
    o = &j[outer];
  }
  if (o->is_object() && o->contains(key) && (*o)[key].is_string()) return (*o)[key];
  return {};
}

// The plant's robot file named by a run's sidecar, or "" when none.
std::string PlantRobotFile(const std::string& run_dir) {
  const json j = ReadSidecar(run_dir);
  for (std::string f : {StringAt(j, "plant_robot_file"), StringAt(j, "robot_file", "plant"),
                        StringAt(j, "robot_file")})
    if (!f.empty()) return f;
  return {};
}

// The controller's robot file named by a run's sidecar, or "" when none.
std::string ControllerRobotFile(const std::string& run_dir) {
  return StringAt(ReadSidecar(run_dir), "controller_robot_file");
}

// q_meas of a run carries the encoder zero offsets of the run's controller file; the fit's joint
// angles are q_enc + the offsets of `robot` (a kinematically calibrated file, say): the difference
// per joint (zero when the sidecar names no controller file or the same offsets).
robot::Vector9d OffsetShift(const std::string& run, const robot::RobotDescription& robot) {
  robot::Vector9d d = robot::Vector9d::Zero();
  robot::RobotDescription ctrl = robot;
  const std::string file = ControllerRobotFile(run);
  if (!file.empty()) {
    try {
      ctrl = robot::LoadRobotDescription(file);
    } catch (const std::exception& e) {
      std::cerr << "rapr fit: the run's controller file " << file << " not used: " << e.what()
                << "\n";
    }
  }
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k)
      d[3 * i + k] = robot.legs[i].joints[k].encoder_zero_offset_rad -
                     ctrl.legs[i].joints[k].encoder_zero_offset_rad;
  return d;
}

fit::ProcessedSamples LoadRun(const std::string& run, const std::array<std::string, 9>& joints,
                              const fit::PreprocessOptions& pre,
                              const robot::Vector9d& q_shift = robot::Vector9d::Zero()) {
  sim::LogTable t;
  try {
    t = sim::ReadLog(run);
  } catch (const sim::LogReadError& e) {
    throw Exit{kExitBadInput, e.what()};
  }
  try {
    fit::JointSamples s = fit::SamplesFromColumns({t.path, &t.names, &t.columns}, joints);
    for (auto& q : s.q_rad) q += q_shift;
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
  for (const auto& r : a.runs)
    data.push_back(LoadRun(r, joints, o.preprocess, OffsetShift(r, nominal)));
  for (const auto& r : a.validate)
    val.push_back(LoadRun(r, joints, o.preprocess, OffsetShift(r, nominal)));
  fit::DynamicsFit f;
  try {
    f = fit::FitDynamics(nominal, data, o);
  } catch (const fit::FitInputError& e) {
    throw Exit{kExitBadInput, e.what()};
  } catch (const std::invalid_argument& e) {  // a robot file the regressor cannot take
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

// ---- rapr fit kinematics -------------------------------------------------------------------

struct KinArgs {
  std::vector<std::string> runs, validate;
  std::string robot = DefaultRobotPath(), out, truth;
  int poses = 200;
  uint64_t seed = 1;
  double sigma_p_um = 20, sigma_deg = 0.01, skip_s = 0.5;
  bool no_lengths = false;
};

// Poses of a run: the encoder angles (q_meas minus the offsets of the run's controller file, the
// sidecar's, else `ctrl`) and the tracker's measurement of the plant's true pose. q_meas of row n
// pairs with p_true of the same row: measured on the as-built excitation, the scatter of p_est -
// p_true about its pose-dependent bias is smallest at lag 0 (248 um; 274 um at lag +-1). `poses`
// rows evenly spread after `skip_s`.
std::vector<fit::PoseSample> PoseSamples(const std::string& run,
                                         const robot::RobotDescription& ctrl, const KinArgs& a,
                                         uint64_t seed_offset) {
  sim::LogTable t;
  try {
    t = sim::ReadLog(run);
  } catch (const sim::LogReadError& e) {
    throw Exit{kExitBadInput, e.what()};
  }
  const auto joints = robot::JointNames(ctrl);
  std::vector<const std::vector<double>*> q(9), pc(7);
  try {
    for (int k = 0; k < 9; ++k) q[k] = &t.col("q_meas_" + joints[k] + "_rad");
    const char* pn[7] = {"x_m", "y_m", "z_m", "qw", "qx", "qy", "qz"};
    for (int c = 0; c < 7; ++c) pc[c] = &t.col(std::string("p_true_") + pn[c]);
  } catch (const sim::LogReadError& e) {
    throw Exit{kExitBadInput, std::string(e.what()) +
                                  " (rapr fit kinematics needs q_meas_* and the p_true_* pose)"};
  }
  const std::vector<double>& time = t.col("time_s");
  const size_t rows = t.rows();
  size_t first = 1;
  while (first < rows && time[first] < time[0] + a.skip_s) ++first;
  if (rows < first + 4 || a.poses < 4)
    throw Exit{kExitBadInput, t.path + ": too short for " + std::to_string(a.poses) + " poses"};
  fit::TrackerNoise noise{a.sigma_p_um * 1e-6, a.sigma_deg * M_PI / 180, a.seed};
  const robot::Vector9d shift = OffsetShift(run, ctrl);  // the run's controller offsets, if named
  std::vector<fit::PoseSample> out;
  for (int n = 0; n < a.poses; ++n) {
    const size_t r = first + (rows - 1 - first) * static_cast<size_t>(n) / (a.poses - 1);
    fit::PoseSample s;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k)
        s.q_encoder_rad[3 * i + k] =
            (*q[3 * i + k])[r] + shift[3 * i + k] - ctrl.legs[i].joints[k].encoder_zero_offset_rad;
    robot::Pose truth;
    truth.p_WP_W = robot::Vector3d((*pc[0])[r], (*pc[1])[r], (*pc[2])[r]);
    Eigen::Quaterniond qt((*pc[3])[r], (*pc[4])[r], (*pc[5])[r], (*pc[6])[r]);
    truth.R_WB = qt.normalized().toRotationMatrix();
    if (!s.q_encoder_rad.allFinite() || !truth.p_WP_W.allFinite() || !truth.R_WB.allFinite())
      throw Exit{kExitBadInput, t.path + ": line " + std::to_string(r + 2) +
                                    ": a non-finite encoder angle or pose"};
    s.measured = fit::NoisyMeasurement(truth, noise, seed_offset + static_cast<uint64_t>(n));
    out.push_back(s);
  }
  return out;
}

void RunFitKinematics(const KinArgs& a, int* exit_code) {
  robot::RobotDescription nominal;
  try {
    nominal = robot::LoadRobotDescription(a.robot);
  } catch (const robot::RobotFileError& e) {
    throw Exit{kExitBadInput, e.what()};
  }
  std::vector<fit::PoseSample> data, val;
  uint64_t off = 0;
  for (const auto& r : a.runs) {
    auto s = PoseSamples(r, nominal, a, off);
    off += 1000003;
    data.insert(data.end(), s.begin(), s.end());
  }
  for (const auto& r : a.validate) {
    auto s = PoseSamples(r, nominal, a, off);
    off += 1000003;
    val.insert(val.end(), s.begin(), s.end());
  }
  fit::KinematicsFitOptions o;
  o.fit_lengths = !a.no_lengths;
  o.noise = {a.sigma_p_um * 1e-6, a.sigma_deg * M_PI / 180, a.seed};
  fit::KinematicsFit f;
  try {
    f = fit::FitKinematics(nominal, data, o);
  } catch (const std::invalid_argument& e) {
    throw Exit{kExitBadInput, e.what()};
  }
  if (!f.usable)
    throw Exit{kExitFailed, "the Ceres solve did not give a usable solution: " + f.message};
  const robot::RobotDescription fitted = fit::WithKinematicParameters(nominal, f.fitted);
  std::string truth_file = a.truth.empty() ? PlantRobotFile(a.runs.front()) : a.truth;
  Eigen::VectorXd truth;
  if (!truth_file.empty()) {
    try {
      truth = fit::KinematicParametersOf(robot::LoadRobotDescription(truth_file));
    } catch (const std::exception& e) {
      std::cerr << "rapr fit: truth file " << truth_file << " not used: " << e.what() << "\n";
      truth_file.clear();
    }
  }
  const fit::PoseErrors before = fit::PoseErrorsOf(nominal, data),
                        after = fit::PoseErrorsOf(fitted, data);
  const fit::PoseErrors vb = fit::PoseErrorsOf(nominal, val), va = fit::PoseErrorsOf(fitted, val);
  fs::path outp(a.out);
  const fs::path dir = outp.has_parent_path() ? outp.parent_path() : fs::path(".");
  fs::create_directories(dir);
  std::string runs_text;
  for (const auto& r : a.runs) runs_text += " " + r;
  {
    std::ofstream yf(outp);
    yf << robot::WriteRobotDescription(
        fitted, "Calibrated by `rapr fit kinematics" + runs_text + " --robot " + a.robot +
                    "`.\nEncoder zero offsets" +
                    std::string(o.fit_lengths ? " and leg lengths" : "") +
                    " fitted to the tracker poses; everything else is the --robot file's.");
    if (!yf) throw Exit{kExitInternal, "cannot write " + outp.string()};
  }
  json j;
  j["command"] = "rapr fit kinematics";
  j["runs"] = a.runs;
  j["validate"] = a.validate;
  j["robot"] = a.robot;
  j["truth"] = truth_file;
  j["poses"] = f.samples;
  j["tracker"] = {{"sigma_position_m", o.noise.sigma_position_m},
                  {"sigma_angle_deg", a.sigma_deg},
                  {"seed", a.seed}};
  j["ceres"] = {
      {"termination", f.termination}, {"message", f.message}, {"iterations", f.iterations}};
  j["reduced_chi2"] = f.reduced_chi2;
  j["rank"] = f.identifiability.rank;
  auto pe = [](const fit::PoseErrors& e) {
    return json{{"position_rms_m", e.position_rms_m},
                {"position_max_m", e.position_max_m},
                {"angle_rms_deg", e.angle_rms_rad * 180 / M_PI},
                {"angle_max_deg", e.angle_max_rad * 180 / M_PI},
                {"poses", e.samples}};
  };
  j["pose_error"] = {{"fit_before", pe(before)}, {"fit_after", pe(after)}};
  if (!val.empty())
    j["pose_error"]["validation_before"] = pe(vb), j["pose_error"]["validation_after"] = pe(va);
  std::ostringstream md;
  md << "# Kinematic calibration\n\n`rapr fit kinematics" << runs_text << " --robot " << a.robot
     << " --out " << a.out << "`\n\n- poses: " << f.samples << " (tracker noise " << a.sigma_p_um
     << " um, " << a.sigma_deg << " deg per axis, seed " << a.seed
     << ")\n- Ceres: " << f.termination << ", " << f.iterations << " iterations; reduced chi^2 "
     << G(f.reduced_chi2, 4) << "\n- rank " << f.identifiability.rank << " of "
     << fit::kNumKinematicParameters << " (held: the unidentifiable ones, at nominal)\n\n";
  auto row = [&](const char* what, const fit::PoseErrors& e) {
    md << "| " << what << " | " << e.samples << " | " << G(e.position_rms_m * 1e6, 4) << " | "
       << G(e.position_max_m * 1e6, 4) << " | " << G(e.angle_rms_rad * 180 / M_PI, 4) << " | "
       << G(e.angle_max_rad * 180 / M_PI, 4) << " |\n";
  };
  md << "| pose error (FK vs tracker) | poses | position RMS µm | max µm | angle RMS deg | max deg "
        "|\n"
        "|---|---|---|---|---|---|\n";
  row("fit poses, nominal", before);
  row("fit poses, calibrated", after);
  if (!val.empty()) {
    row("held-out poses, nominal", vb);
    row("held-out poses, calibrated", va);
  }
  md << "\n| parameter | nominal | fitted | σ | truth | error / σ |\n|---|---|---|---|---|---|\n";
  json params = json::array();
  for (int c = 0; c < fit::kNumKinematicParameters; ++c) {
    const double tv = truth.size() ? truth[c] : std::nan("");
    json pj = {{"name", f.names[c]},
               {"nominal", f.nominal[c]},
               {"fitted", f.fitted[c]},
               {"sigma", f.sigma[c]},
               {"held", bool(f.held[c])}};
    if (truth.size()) pj["truth"] = tv;
    params.push_back(pj);
    md << "| " << f.names[c] << " | " << G(f.nominal[c], 8) << " | "
       << (f.held[c] ? std::string("held") : G(f.fitted[c], 8)) << " | "
       << (f.held[c] ? std::string("—") : G(f.sigma[c], 3)) << " | " << G(tv, 8) << " | "
       << (f.held[c] || !truth.size() ? std::string("—") : G((f.fitted[c] - tv) / f.sigma[c], 3))
       << " |\n";
  }
  j["parameters"] = params;
  {
    std::ofstream jf(dir / "kinematics_fit.json");
    jf << j.dump(2) << "\n";
    std::ofstream mf(dir / "kinematics_fit.md");
    mf << md.str();
    if (!jf || !mf)
      throw Exit{kExitInternal, "cannot write kinematics_fit.json / .md in " + dir.string()};
  }
  std::printf("rapr fit kinematics: %d poses, rank %d of %d, reduced chi^2 %.3g (%s)\n", f.samples,
              f.identifiability.rank, fit::kNumKinematicParameters, f.reduced_chi2,
              f.termination.c_str());
  std::printf(
      "  pose error fit poses: %.1f um / %.4f deg RMS nominal -> %.1f um / %.4f deg calibrated\n",
      before.position_rms_m * 1e6, before.angle_rms_rad * 180 / M_PI, after.position_rms_m * 1e6,
      after.angle_rms_rad * 180 / M_PI);
  if (!val.empty())
    std::printf(
        "  held-out poses:       %.1f um / %.4f deg RMS nominal -> %.1f um / %.4f deg calibrated "
        "(max %.1f um)\n",
        vb.position_rms_m * 1e6, vb.angle_rms_rad * 180 / M_PI, va.position_rms_m * 1e6,
        va.angle_rms_rad * 180 / M_PI, va.position_max_m * 1e6);
  std::printf("  wrote %s, %s, %s\n", outp.string().c_str(),
              (dir / "kinematics_fit.json").string().c_str(),
              (dir / "kinematics_fit.md").string().c_str());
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
  auto k = std::make_shared<KinArgs>();
  auto* kin = fit_cmd->add_subcommand(
      "kinematics",
      "Calibrate the encoder zero offsets (and the leg lengths) to logged encoder angles and a "
      "tracker's pose measurement (the plant's true pose + seeded noise); writes CALIBRATED.yaml, "
      "kinematics_fit.json, kinematics_fit.md");
  kin->add_option("runs", k->runs, "Run directories (or log.csv files) to fit")->required();
  kin->add_option("--robot", k->robot,
                  "The controller's robot file of the runs (its offsets are taken out of q_meas)");
  kin->add_option("--out", k->out, "Calibrated robot file to write")->required();
  kin->add_option("--validate", k->validate, "Held-out run(s): pose error before and after");
  kin->add_option("--truth", k->truth, "The plant's robot file (default: the sidecar's)");
  kin->add_option("--poses", k->poses, "Tracker poses per run")->check(CLI::Range(4, 100000));
  kin->add_option("--seed", k->seed, "Seed of the tracker noise");
  kin->add_option("--sigma-position-um", k->sigma_p_um, "Tracker noise per axis, um")
      ->check(CLI::PositiveNumber);
  kin->add_option("--sigma-angle-deg", k->sigma_deg, "Tracker noise per axis, deg")
      ->check(CLI::PositiveNumber);
  kin->add_flag("--no-lengths", k->no_lengths, "Fit the encoder offsets only");
  kin->callback([k, exit_code]() { RunFitKinematics(*k, exit_code); });
});

}  // namespace
}  // namespace rapr::cli
