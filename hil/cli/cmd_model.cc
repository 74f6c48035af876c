// `rapr model`, `rapr workspace`, `rapr accel`: the robot model from the command line.
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "hil/cli/command_registry.h"
#include "hil/cli/json_eigen.h"
#include "hil/cli/robot_analysis.h"
#include "plugin/control/acceleration_capability.h"
#include "plugin/control/controller.h"
#include "plugin/robot/workspace.h"
#include "plugin/robot/workspace_scan.h"

namespace rapr::cli {
namespace {

using json = nlohmann::json;
using namespace rapr::robot;
using rapr::control::Controller;
using rapr::control::ControllerConfig;
using rapr::control::ControllerOutput;
using rapr::control::Target;

void RejectUnknownKeys(const json& j, const std::string& path,
                       std::initializer_list<const char*> keys) {
  if (!j.is_object())
    throw JsonInputError{path.empty() ? "(top level)" : path, "expected an object"};
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool ok = false;
    for (const char* k : keys) ok |= it.key() == k;
    if (!ok) throw JsonInputError{(path.empty() ? "" : path + ".") + it.key(), "unknown key"};
  }
}

Pose PoseFromJson(const json& j, const std::string& path) {
  RejectUnknownKeys(j, path, {"position_m", "quaternion_wxyz"});
  if (!j.contains("position_m")) throw JsonInputError{path + ".position_m", "missing"};
  if (!j.contains("quaternion_wxyz")) throw JsonInputError{path + ".quaternion_wxyz", "missing"};
  Vector3d p = VectorFromJson<3>(j["position_m"], path + ".position_m");
  Eigen::Vector4d q = VectorFromJson<4>(j["quaternion_wxyz"], path + ".quaternion_wxyz");
  if (!(q.norm() > 1e-9)) throw JsonInputError{path + ".quaternion_wxyz", "zero quaternion"};
  return Pose::FromQuaternion(p, q);
}

json RunModel(const RobotDescription& desc, const json& in) {
  RejectUnknownKeys(in, "", {"pose", "twist", "target", "gains", "W", "tau0", "options"});
  if (!in.contains("pose")) throw JsonInputError{"pose", "missing"};
  Pose pose = PoseFromJson(in["pose"], "pose");
  Vector6d twist =
      in.contains("twist") ? VectorFromJson<6>(in["twist"], "twist") : Vector6d::Zero();
  Target target;
  target.pose = pose;
  if (in.contains("target")) {
    const json& t = in["target"];
    RejectUnknownKeys(t, "target", {"pose", "twist", "accel"});
    if (t.contains("pose")) target.pose = PoseFromJson(t["pose"], "target.pose");
    if (t.contains("twist")) target.twist = VectorFromJson<6>(t["twist"], "target.twist");
    if (t.contains("accel")) target.accel = VectorFromJson<6>(t["accel"], "target.accel");
  }
  ControllerConfig cfg = ControllerConfig::FromDescription(desc);
  cfg.mode = control::ControlMode::kTask;
  if (in.contains("gains")) {
    const json& g = in["gains"];
    RejectUnknownKeys(g, "gains", {"K", "D"});
    if (g.contains("K")) cfg.task_gains.K = MatrixFromJson<6>(g["K"], "gains.K");
    if (g.contains("D")) cfg.task_gains.D = MatrixFromJson<6>(g["D"], "gains.D");
  }
  if (in.contains("W")) cfg.W = MatrixFromJson<9>(in["W"], "W");
  if (in.contains("tau0")) cfg.tau0_Nm = VectorFromJson<9>(in["tau0"], "tau0");
  if (in.contains("options")) {
    const json& o = in["options"];
    RejectUnknownKeys(o, "options", {"include_link_gravity", "include_link_inertia"});
    if (o.contains("include_link_gravity")) {
      if (!o["include_link_gravity"].is_boolean())
        throw JsonInputError{"options.include_link_gravity", "expected true or false"};
      cfg.dynamics.include_link_gravity = o["include_link_gravity"].get<bool>();
    }
    if (o.contains("include_link_inertia")) {
      if (!o["include_link_inertia"].is_boolean())
        throw JsonInputError{"options.include_link_inertia", "expected true or false"};
      cfg.dynamics.include_link_inertia = o["include_link_inertia"].get<bool>();
    }
  }
  std::unique_ptr<Controller> ctl;
  try {
    ctl = std::make_unique<Controller>(desc, cfg);
  } catch (const std::invalid_argument& e) {
    throw JsonInputError{"W", e.what()};
  }
  const RobotKinematics& kin = ctl->kinematics();
  Vector9d q;
  IkStatus ik = kin.InverseKinematics(pose, &q);
  if (ik == IkStatus::kUnreachable || ik == IkStatus::kNotFinite)
    return json{{"ok", false},
                {"error", std::string("pose has no inverse-kinematics solution: ") + ToString(ik)}};
  ControllerOutput out;
  ctl->StepFromPose(pose, twist, q, target, &out);
  const KinematicState& st = ctl->kinematic_state();
  if (out.flags & control::kFlagFault)
    return json{{"ok", false},
                {"error", "the controller faulted at this pose (singular K_l or J)"}};

  WorkspaceAnalyzer wa(kin);
  WorkspaceReport wr = wa.Check(st, ik);
  const auto& dyn = ctl->dynamics_terms();
  control::TorqueDistribution dist;
  dist.SetWeight(cfg.W);
  Vector9d tau;
  Matrix9d N;
  dist.Distribute(st.J, out.u, cfg.tau0_Nm, &tau, &N);
  Vector6d e = target.twist - twist;
  double V = 0.5 * e.dot(dyn.M * e) + 0.5 * out.zeta.dot(cfg.task_gains.K * out.zeta);
  json sj = json::array();
  for (int i = 0; i < 3; ++i) sj.push_back(ToJson(st.legs[i].s_W_m));
  json r;
  r["ok"] = true;
  r["ik_status"] = ToString(ik);
  r["q"] = ToJson(q);
  r["s"] = sj;
  r["J"] = ToJson(st.J);
  r["Jl"] = ToJson(RobotKinematics::BlockJl(st));
  r["Kl"] = ToJson(RobotKinematics::BlockKl(st));
  r["Jp"] = ToJson(st.Jp);
  r["Jdot"] = ToJson(ctl->Jdot());
  r["M"] = ToJson(dyn.M);
  r["C"] = ToJson(dyn.C);
  r["g"] = ToJson(dyn.g);
  r["u"] = ToJson(out.u);
  r["zeta"] = ToJson(out.zeta);
  r["eta"] = out.eta;
  r["Ktilde"] = ToJson(ctl->impedance().Ktilde);
  r["tau"] = ToJson(tau);
  r["tau_saturated"] = ToJson(out.tau_Nm);
  r["saturated"] = (out.flags & control::kFlagSaturated) != 0;
  r["N_J"] = ToJson(N);
  r["V"] = V;
  const SingularityReport& sr = wr.singularity;
  r["cond"] = {{"J", sr.cond_J},
               {"J_homogenized", sr.cond_J_homogenized},
               {"JlJp", sr.cond_JlJp},
               {"JlJp_homogenized", sr.cond_JlJp_homogenized},
               {"Kl", sr.cond_Kl}};
  json legs = json::array();
  for (int i = 0; i < 3; ++i)
    legs.push_back({{"sv_Jl", ToJson(sr.legs[i].sv_Jl)},
                    {"det_Kl", sr.legs[i].det_Kl},
                    {"Jl_singular", sr.legs[i].Jl_singular},
                    {"kernel_alignment_with_normal", sr.legs[i].kernel_alignment_with_normal},
                    {"transmission_sine", sr.legs[i].transmission_sine}});
  r["singularity"] = {{"rank_JlJp", sr.rank_JlJp}, {"sv_JlJp", ToJson(sr.sv_JlJp)}, {"legs", legs}};
  r["spherical_joint_angles_deg"] = wr.spherical_joint_angle_deg;
  r["u_joint_lateral_deg"] = wr.u_joint_lateral_deg;
  r["rod_spherical_joint_deg"] = wr.rod_spherical_joint_deg;
  r["min_interleg_link_distance_m"] = wr.min_interleg_link_distance_m;
  r["min_link_platform_distance_m"] = wr.min_link_platform_distance_m;
  r["in_workspace"] = wr.in_workspace;
  r["workspace_reason"] = wr.reason;
  return r;
}

std::string ReadAll(std::istream& in) {
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

CommandRegistrar reg_model(10, [](CLI::App& app, int* exit_code) {
  auto* sub = app.add_subcommand(
      "model", "Evaluate the robot model and controller at one state (JSON in, JSON out)");
  auto robot = std::make_shared<std::string>(DefaultRobotPath());
  auto file = std::make_shared<std::string>();
  sub->add_option("--robot", *robot, "Robot file (rapr9.yaml format)");
  sub->add_option("state", *file, "State JSON file (stdin when omitted)");
  sub->callback([=]() {
    RobotDescription desc = LoadRobotOrExit(*robot);
    std::string text, name = file->empty() ? "<stdin>" : *file;
    if (file->empty()) {
      text = ReadAll(std::cin);
    } else {
      std::ifstream f(*file);
      if (!f) throw Exit{kExitBadInput, name + ": cannot open the state file"};
      text = ReadAll(f);
    }
    json in;
    try {
      in = json::parse(text);
    } catch (const json::parse_error& e) {
      auto [line, col] = LineColumn(text, e.byte > 0 ? e.byte - 1 : 0);
      throw Exit{kExitBadInput, name + ":" + std::to_string(line) + ":" + std::to_string(col) +
                                    ": malformed JSON: " + e.what()};
    } catch (const json::out_of_range& e) {  // e.g. a number that overflows a double (1e400)
      throw Exit{kExitBadInput, name + ": bad JSON number: " + e.what()};
    }
    json out;
    try {
      out = RunModel(desc, in);
    } catch (const JsonInputError& e) {
      throw Exit{kExitBadInput, name + ": key '" + e.path + "': " + e.what};
    }
    std::cout << out.dump(2) << "\n";
    *exit_code = out["ok"].get<bool>() ? kExitOk : kExitFailed;
  });
});

json SummaryJson(const WorkspaceSummary& s) {
  json tilt = json::array();
  for (size_t k = 0; k < s.azimuth_deg.size(); ++k)
    tilt.push_back({{"azimuth_deg", s.azimuth_deg[k]},
                    {"max_tilt_deg", s.max_tilt_deg[k]},
                    {"limited_by", s.tilt_limit_reason[k]},
                    {"horizontal_reach_m", s.horizontal_reach_m[k]}});
  return {{"per_azimuth", tilt},
          {"min_max_tilt_deg", s.min_max_tilt_deg},
          {"torsion_range_deg", {s.torsion_min_deg, s.torsion_max_deg}},
          {"torsion_limited_by", {s.torsion_min_reason, s.torsion_max_reason}},
          {"vertical_range_m", {s.z_min_m, s.z_max_m}},
          {"min_horizontal_reach_m", s.min_horizontal_reach_m}};
}

CommandRegistrar reg_workspace(11, [](CLI::App& app, int* exit_code) {
  auto* sub = app.add_subcommand("workspace",
                                 "Scan tilt, torsion and translation reach around the home pose");
  auto robot = std::make_shared<std::string>(DefaultRobotPath());
  auto json_out = std::make_shared<std::string>();
  auto az_step = std::make_shared<double>(15.0);
  sub->add_option("--robot", *robot, "Robot file");
  sub->add_option("--json", *json_out,
                  "Also write the summary as JSON to this file ('-' for stdout)");
  sub->add_option("--azimuth-step-deg", *az_step, "Azimuth step of the tilt scan")
      ->check(CLI::Range(1.0, 180.0));
  sub->callback([=]() {
    RobotDescription desc = LoadRobotOrExit(*robot);
    RobotKinematics kin(desc);
    WorkspaceAnalyzer wa(kin);
    ScanOptions opt;
    opt.azimuth_step_deg = *az_step;
    WorkspaceSummary s = ScanWorkspace(wa, desc.home, opt);
    std::ostream& os = (*json_out == "-") ? std::cerr : std::cout;
    os << std::fixed << std::setprecision(2);
    os << "workspace of " << desc.source_file << " around home p = ("
       << desc.home.p_WP_W.transpose() << ") m\n";
    os << "  azimuth_deg  max_tilt_deg  horiz_reach_mm  tilt limited by\n";
    for (size_t k = 0; k < s.azimuth_deg.size(); ++k)
      os << "  " << std::setw(11) << s.azimuth_deg[k] << "  " << std::setw(12) << s.max_tilt_deg[k]
         << "  " << std::setw(14) << s.horizontal_reach_m[k] * 1000 << "  "
         << s.tilt_limit_reason[k] << "\n";
    os << "  largest tilt reachable in every direction: " << s.min_max_tilt_deg << " deg\n";
    os << "  torsion range: [" << s.torsion_min_deg << ", " << s.torsion_max_deg << "] deg ("
       << s.torsion_max_reason << ")\n";
    os << "  vertical range: [" << s.z_min_m << ", " << s.z_max_m << "] m\n";
    os << "  horizontal reach in every direction: " << s.min_horizontal_reach_m * 1000 << " mm\n";
    json j = SummaryJson(s);
    if (*json_out == "-") {
      std::cout << j.dump(2) << "\n";
    } else if (!json_out->empty()) {
      std::ofstream f(*json_out);
      if (!f) throw Exit{kExitInternal, *json_out + ": cannot write"};
      f << j.dump(2) << "\n";
      os << "  json: " << *json_out << "\n";
    }
    *exit_code = kExitOk;
  });
});

CommandRegistrar reg_accel(12, [](CLI::App& app, int* exit_code) {
  auto* sub =
      app.add_subcommand("accel", "Worst-direction acceleration under the per-joint torque limit");
  auto robot = std::make_shared<std::string>(DefaultRobotPath());
  auto state = std::make_shared<std::string>();
  auto samples = std::make_shared<int>(4000);
  auto no_links = std::make_shared<bool>(false);
  sub->add_option("--robot", *robot, "Robot file");
  sub->add_option("state", *state, "JSON with a pose (as for rapr model); home when omitted");
  sub->add_option("--samples", *samples, "Directions searched")->check(CLI::Range(6, 1000000));
  sub->add_flag("--no-link-gravity", *no_links, "Leave the links' weight out of g");
  sub->callback([=]() {
    RobotDescription desc = LoadRobotOrExit(*robot);
    Pose pose = desc.home;
    if (!state->empty()) {
      std::ifstream f(*state);
      if (!f) throw Exit{kExitBadInput, *state + ": cannot open"};
      std::string text = ReadAll(f);
      try {
        json in = json::parse(text);
        RejectUnknownKeys(in, "", {"pose", "twist", "target", "gains", "W", "tau0", "options"});
        if (!in.contains("pose")) throw JsonInputError{"pose", "missing"};
        pose = PoseFromJson(in["pose"], "pose");
      } catch (const json::parse_error& e) {
        auto [line, col] = LineColumn(text, e.byte > 0 ? e.byte - 1 : 0);
        throw Exit{kExitBadInput, *state + ":" + std::to_string(line) + ":" + std::to_string(col) +
                                      ": malformed JSON: " + e.what()};
      } catch (const json::out_of_range& e) {  // a number that overflows a double
        throw Exit{kExitBadInput, *state + ": bad JSON number: " + e.what()};
      } catch (const JsonInputError& e) {
        throw Exit{kExitBadInput, *state + ": key '" + e.path + "': " + e.what};
      }
    }
    ControllerConfig cfg = ControllerConfig::FromDescription(desc);
    cfg.dynamics.include_link_gravity = !*no_links;
    control::AccelerationCapability a;
    try {
      a = control::ComputeAccelerationCapability(desc, cfg, pose, *samples);
    } catch (const std::runtime_error& e) {
      throw Exit{kExitFailed, e.what()};
    }
    const double g0 = 9.80665;
    json j = {{"pose",
               {{"position_m", ToJson(pose.p_WP_W)},
                {"quaternion_wxyz", ToJson(pose.quaternion_wxyz())}}},
              {"torque_limit_Nm", desc.actuation.joint_torque_limit_Nm},
              {"holds_gravity", a.holds_gravity},
              {"worst_linear_mps2", a.worst_linear_mps2},
              {"worst_linear_g", a.worst_linear_mps2 / g0},
              {"worst_linear_direction", ToJson(a.worst_linear_direction)},
              {"worst_angular_rad_per_s2", a.worst_angular_rad_per_s2},
              {"worst_angular_direction", ToJson(a.worst_angular_direction)},
              {"linear_axis_mps2_pxnxpynypznz", a.linear_axis_mps2},
              {"angular_axis_rad_per_s2_pxnxpynypznz", a.angular_axis_rad_per_s2},
              {"meets_2g", a.worst_linear_mps2 >= 2 * g0},
              {"meets_200_rad_per_s2", a.worst_angular_rad_per_s2 >= 200}};
    std::cout << j.dump(2) << "\n";
    *exit_code = a.holds_gravity ? kExitOk : kExitFailed;
  });
});

}  // namespace
}  // namespace rapr::cli
