#include "hil/sim/scenario.h"
#include "hil/sim/trajectory.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <set>

#include "hil/bus/fault_transport.h"
#include "plugin/robot/workspace.h"
#include "plugin/robot/workspace_scan.h"

namespace rapr::sim {

ScenarioError::ScenarioError(const std::string& file, const std::string& key, int line,
                             const std::string& what)
    : std::runtime_error(file + (line > 0 ? ":" + std::to_string(line) : std::string()) +
                         (key.empty() ? std::string() : ": key '" + key + "'") + ": " + what) {}

const std::vector<std::string>& KnownMetrics() {
  static const std::vector<std::string> names = {
      "tracking_error_max_m", "tracking_error_rms_m", "orientation_error_max_deg",
      "final_position_error_m", "final_orientation_error_deg", "drift_max_m",
      "wall_penetration_max_m", "wall_force_max_N", "peak_torque_Nm", "saturation_share",
      "peak_linear_accel_mps2", "peak_angular_accel_rad_per_s2", "passivity_excess_J",
      "fault_ticks", "closure_violation_max_m", "fk_error_max_m", "replay_error_max_m",
      "hold_orientation_error_max_deg", "hold_position_error_max_m", "drift_rotation_max_deg",
      "force_velocity_phase_deg", "admittance_mass_kg", "admittance_damping_Ns_per_m",
      "max_tilt_reached_deg", "max_torsion_reached_deg", "max_horizontal_offset_m",
      "max_vertical_offset_m", "ticks",
      // fault_metrics.h
      "fault_detected", "fault_detect_cycles", "fault_safe", "fault_safe_cycles",
      "fault_zero_torque_cycles", "fault_travel_m", "fault_travel_100ms_m", "fault_peak_speed_mps",
      "fault_master_safe_stop", "fault_drives_faulted", "fault_peak_torque_after_Nm",
      "fault_peak_torque_ratio", "fault_degraded", "fault_degraded_cycles",
      "fault_dropped_actuators", "fault_dropped_sensors", "fault_encoder_named_joint",
      "fault_parity_peak_ratio"};
  return names;
}

namespace {

constexpr double kDeg = M_PI / 180.0;

class Node {
 public:
  Node(YAML::Node n, const std::string& file, std::string path)
      : n_(std::move(n)), file_(file), path_(std::move(path)) {}
  [[noreturn]] void Fail(const std::string& what, const std::string& sub = "") const {
    std::string key = sub.empty() ? path_ : (path_.empty() ? sub : path_ + "." + sub);
    throw ScenarioError(file_, key, n_.IsDefined() ? n_.Mark().line + 1 : 0, what);
  }
  bool Has(const std::string& k) const {
    return n_.IsMap() && n_[k].IsDefined() && !n_[k].IsNull();
  }
  Node operator[](const std::string& k) const {
    if (!n_.IsMap()) Fail("expected a mapping");
    YAML::Node c = n_[k];
    if (!c.IsDefined() || c.IsNull()) Fail("missing", k);
    return Node(c, file_, path_.empty() ? k : path_ + "." + k);
  }
  Node At(size_t i) const { return Node(n_[i], file_, path_ + "[" + std::to_string(i) + "]"); }
  size_t Size() const { return n_.size(); }
  bool IsSeq() const { return n_.IsSequence(); }
  bool IsMap() const { return n_.IsMap(); }
  double Num() const {
    if (!n_.IsScalar()) Fail("expected a number");
    try {
      double v = n_.as<double>();
      if (!std::isfinite(v)) Fail("not a finite number");
      return v;
    } catch (const YAML::Exception&) {
      Fail("expected a number, got '" + n_.as<std::string>() + "'");
    }
  }
  double Positive() const {
    double v = Num();
    if (!(v > 0)) Fail("must be > 0");
    return v;
  }
  double NonNeg() const {
    double v = Num();
    if (!(v >= 0)) Fail("must be >= 0");
    return v;
  }
  bool Bool() const {
    try {
      return n_.as<bool>();
    } catch (const YAML::Exception&) {
      Fail("expected true or false");
    }
  }
  std::string Str() const {
    if (!n_.IsScalar()) Fail("expected a string");
    return n_.as<std::string>();
  }
  template <int N>
  Eigen::Matrix<double, N, 1> Vec() const {
    if (!n_.IsSequence() || n_.size() != N)
      Fail("expected a list of " + std::to_string(N) + " numbers");
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) v[i] = At(i).Num();
    return v;
  }
  void Only(std::initializer_list<const char*> keys) const {
    if (!n_.IsMap()) Fail("expected a mapping");
    for (const auto& kv : n_) {
      // A complex key (`? [a]: 1`, `{[x]: 1}`) is not a name: an error, not yaml-cpp's exception.
      if (!kv.first.IsScalar()) Node(kv.first, file_, path_).Fail("a key must be a name");
      std::string k = kv.first.as<std::string>();
      bool ok = false;
      for (const char* a : keys) ok |= (k == a);
      if (!ok) Node(kv.first, file_, path_).Fail("unknown key", k);
    }
  }
  const std::string& path() const { return path_; }
  const YAML::Node& raw() const { return n_; }

 private:
  YAML::Node n_;
  const std::string& file_;
  std::string path_;
};

int Axis6(const Node& n) {
  std::string a = n.Str();
  const char* names[6] = {"x", "y", "z", "rx", "ry", "rz"};
  for (int k = 0; k < 6; ++k)
    if (a == names[k]) return k;
  n.Fail("expected one of x, y, z, rx, ry, rz");
}

control::ControlMode Mode(const Node& n) {
  std::string m = n.Str();
  if (m == "task") return control::ControlMode::kTask;
  if (m == "collaborative") return control::ControlMode::kCollaborative;
  if (m == "virtual_wall") return control::ControlMode::kVirtualWall;
  n.Fail("expected task, collaborative or virtual_wall");
}

Pose ReadPose(const Node& n, const Pose& home) {
  n.Only({"position_m", "offset_m", "tilt", "torsion_deg", "duration_s"});
  Pose p = home;
  if (n.Has("position_m") && n.Has("offset_m")) n.Fail("give position_m or offset_m, not both");
  if (n.Has("position_m")) p.p_WP_W = n["position_m"].Vec<3>();
  if (n.Has("offset_m")) p.p_WP_W = home.p_WP_W + n["offset_m"].Vec<3>();
  robot::Matrix3d R = home.R_WB;
  if (n.Has("torsion_deg"))
    R = robot::AxisAngle(Vector3d::UnitZ(), n["torsion_deg"].Num() * kDeg) * R;
  if (n.Has("tilt")) {
    Node t = n["tilt"];
    t.Only({"azimuth_deg", "angle_deg"});
    double az = t["azimuth_deg"].Num() * kDeg;
    R = robot::AxisAngle(Vector3d(std::cos(az), std::sin(az), 0), t["angle_deg"].Num() * kDeg) * R;
  }
  p.R_WB = R;
  return p;
}

void CheckReachable(const robot::WorkspaceAnalyzer& wa, const Pose& p, const Node& at) {
  robot::WorkspaceReport r = wa.Check(p);
  if (!r.in_workspace) at.Fail("target not reachable: " + r.reason);
}

OperatorSpec ReadOperator(const Node& n) {
  OperatorSpec o;
  std::string type = n["type"].Str();
  if (type == "none") {
    n.Only({"type"});
  } else if (type == "constant") {
    n.Only({"type", "force_N", "start_s", "stop_s", "wrist_stiffness_Nm_per_rad",
            "wrist_damping_Nms_per_rad"});
    o.kind = OperatorSpec::Kind::kConstant;
    o.force_N = n["force_N"].Vec<3>();
  } else if (type == "sinusoid") {
    n.Only({"type", "axis", "amplitude_N", "frequency_hz", "phase_deg", "start_s", "stop_s",
            "wrist_stiffness_Nm_per_rad", "wrist_damping_Nms_per_rad"});
    o.kind = OperatorSpec::Kind::kSinusoid;
    int a = Axis6(n["axis"]);
    if (a > 2) n["axis"].Fail("the operator pushes along x, y or z");
    o.axis = a;
    o.amplitude_N = n["amplitude_N"].Num();
    o.frequency_hz = n["frequency_hz"].Positive();
    if (n.Has("phase_deg")) o.phase_deg = n["phase_deg"].Num();
  } else if (type == "hand") {
    n.Only({"type", "stiffness_N_per_m", "damping_Ns_per_m", "path", "start_s", "stop_s",
            "wrist_stiffness_Nm_per_rad", "wrist_damping_Nms_per_rad"});
    o.kind = OperatorSpec::Kind::kHand;
    o.stiffness_N_per_m = n["stiffness_N_per_m"].Positive();
    o.damping_Ns_per_m = n["damping_Ns_per_m"].NonNeg();
    Node path = n["path"];
    if (!path.IsSeq() || path.Size() == 0) path.Fail("expected a list of {offset_m, duration_s}");
    for (size_t i = 0; i < path.Size(); ++i) {
      Node w = path.At(i);
      w.Only({"offset_m", "rotation_deg", "duration_s"});
      o.hand_path.emplace_back(w["offset_m"].Vec<3>(), w["duration_s"].Positive());
      o.hand_rotation_rad.push_back(w.Has("rotation_deg")
                                        ? Vector3d(w["rotation_deg"].Vec<3>() * (M_PI / 180))
                                        : Vector3d::Zero());
    }
  } else {
    n["type"].Fail("expected none, constant, sinusoid or hand");
  }
  if (n.Has("wrist_stiffness_Nm_per_rad"))
    o.wrist_stiffness_Nm_per_rad = n["wrist_stiffness_Nm_per_rad"].NonNeg();
  if (n.Has("wrist_damping_Nms_per_rad"))
    o.wrist_damping_Nms_per_rad = n["wrist_damping_Nms_per_rad"].NonNeg();
  if (n.Has("start_s")) o.start_s = n["start_s"].NonNeg();
  if (n.Has("stop_s")) o.stop_s = n["stop_s"].NonNeg();
  return o;
}

// `target:` of a fault: joint:K (0..8) or a joint name, leg:L (0..2), all, master.
void ReadTarget(const Node& n, const std::array<std::string, 9>& names, FaultSpec* f) {
  const std::string t = n.Str();
  auto index = [&](const std::string& v, int hi) {
    char* end = nullptr;
    const long k = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end != '\0' || k < 0 || k > hi)
      n.Fail("expected " + t.substr(0, t.find(':')) + ":0.." + std::to_string(hi));
    return static_cast<int>(k);
  };
  if (t == "all") return;
  if (t == "master") {
    f->master = true;
    return;
  }
  if (t.rfind("joint:", 0) == 0) {
    f->joint = index(t.substr(6), 8);
    f->leg = f->joint / 3;
    return;
  }
  if (t.rfind("leg:", 0) == 0) {
    f->leg = index(t.substr(4), 2);
    return;
  }
  for (int k = 0; k < 9; ++k)
    if (t == names[k]) {
      f->joint = k;
      f->leg = k / 3;
      return;
    }
  n.Fail("expected all, master, joint:0..8, leg:0..2 or a joint name (" + names[0] + " ...)");
}

uint32_t ReadFrameClasses(const Node& n) {
  const std::string v = n.Str();
  if (v == "any") return bus::kAllFrameClasses;
  if (v == "sync") return bus::ClassBit(bus::FrameClass::kSync);
  if (v == "rpdo") return bus::ClassBit(bus::FrameClass::kRpdo);
  if (v == "tpdo") return bus::ClassBit(bus::FrameClass::kTpdo);
  if (v == "pdo")
    return bus::ClassBit(bus::FrameClass::kRpdo) | bus::ClassBit(bus::FrameClass::kTpdo);
  if (v == "heartbeat") return bus::ClassBit(bus::FrameClass::kHeartbeat);
  if (v == "emcy") return bus::ClassBit(bus::FrameClass::kEmcy);
  n.Fail("expected any, sync, rpdo, tpdo, pdo, heartbeat or emcy");
}

void ReadFaults(const Node& list, Scenario& s, const std::array<std::string, 9>& names) {
  if (!list.IsSeq()) list.Fail("expected a list of faults {at_s | at_tick, kind, ...}");
  const double T = s.period_us * 1e-6;
  const uint64_t total = static_cast<uint64_t>(std::llround(s.duration_s() / T));
  for (size_t i = 0; i < list.Size(); ++i) {
    Node n = list.At(i);
    if (!n.IsMap()) n.Fail("expected a fault {at_s | at_tick, kind, ...}");
    FaultSpec f;
    f.key = n.path();
    f.kind_name = n["kind"].Str();
    using K = FaultSpec::Kind;
    struct KindInfo {
      const char* name;
      K kind;
      bool canopen;
      std::initializer_list<const char*> keys;
    };
    static const KindInfo kinds[] = {
        {"drive_fault", K::kDriveFault, true, {"cause", "code"}},
        {"drive_power_loss", K::kDrivePowerLoss, true, {}},
        {"encoder_freeze", K::kEncoderFreeze, false, {}},
        {"encoder_noise", K::kEncoderNoise, false, {"sigma_counts"}},
        {"encoder_spike", K::kEncoderSpike, false, {"counts"}},
        {"encoder_jump", K::kEncoderJump, false, {"counts"}},
        {"frame_loss", K::kFrameLoss, true, {"rate", "frames"}},
        {"frame_corruption", K::kFrameCorruption, true, {"rate", "frames"}},
        {"bus_off", K::kBusOff, true, {}},
        {"sync_jitter", K::kSyncJitter, true, {"jitter_us"}},
        {"sync_loss", K::kSyncLoss, true, {}},
        {"heartbeat_loss", K::kHeartbeatLoss, true, {}},
        {"overrun", K::kOverrun, false, {"ticks"}},
        {"torque_limit", K::kTorqueLimit, true, {"max_torque_per_mille"}},
        {"payload", K::kPayload, false, {"mass_kg"}},
        {"impulse", K::kImpulse, false, {"force_N"}},
        {"nan", K::kNan, false, {"into"}},
    };
    const KindInfo* info = nullptr;
    for (const KindInfo& k : kinds)
      if (f.kind_name == k.name) info = &k;
    if (!info) {
      std::string all;
      for (const KindInfo& k : kinds) all += std::string(all.empty() ? "" : ", ") + k.name;
      n["kind"].Fail("unknown fault kind; expected one of " + all);
    }
    f.kind = info->kind;
    // Only the common keys and the kind's own.
    if (!n.IsMap()) n.Fail("expected a mapping");
    {
      YAML::Node raw = n.raw();
      for (const auto& kv : raw) {
        const std::string k = kv.first.as<std::string>();
        bool ok = k == "kind" || k == "at_s" || k == "at_tick" || k == "duration_s" ||
                  k == "duration_ticks" || k == "target" || k == "expect";
        for (const char* a : info->keys) ok |= (k == a);
        if (!ok) n.Fail("unknown key for kind " + f.kind_name, k);
      }
    }
    if (info->canopen && s.drives != "canopen")
      n["kind"].Fail(f.kind_name +
                     " acts on the CANopen drives or their bus: needs `drives: canopen`");
    if (n.Has("at_s") == n.Has("at_tick")) n.Fail("give at_s or at_tick (one of them)");
    if (n.Has("at_s")) {
      const double t = n["at_s"].NonNeg();
      f.start_tick = static_cast<uint64_t>(std::ceil(t / T - 1e-9)) + 1;
    } else {
      const double v = n["at_tick"].Positive();
      if (v != std::floor(v)) n["at_tick"].Fail("expected a whole number >= 1");
      f.start_tick = static_cast<uint64_t>(v);
    }
    if (f.start_tick > total)
      n.Fail("after the end of the run (" + std::to_string(total) + " ticks)");
    if (n.Has("duration_s") && n.Has("duration_ticks"))
      n.Fail("give duration_s or duration_ticks, not both");
    if (n.Has("duration_s"))
      f.duration_ticks =
          static_cast<uint64_t>(std::max(1.0, std::round(n["duration_s"].Positive() / T)));
    if (n.Has("duration_ticks")) {
      const double v = n["duration_ticks"].Positive();
      if (v != std::floor(v)) n["duration_ticks"].Fail("expected a whole number >= 1");
      f.duration_ticks = static_cast<uint64_t>(v);
    }
    if (n.Has("expect")) f.expect = n["expect"].Str();
    if (n.Has("target")) ReadTarget(n["target"], names, &f);
    switch (f.kind) {
      case K::kDriveFault:
        if (n.Has("cause") == n.Has("code")) n.Fail("give cause or code (one of them)");
        if (n.Has("cause")) {
          const std::string c = n["cause"].Str();
          if (c == "overcurrent")
            f.code = 0x2300;
          else if (c == "i2t")
            f.code = 0x2310;
          else if (c == "overtemperature")
            f.code = 0x4310;
          else
            n["cause"].Fail("expected overcurrent, i2t or overtemperature");
        } else {
          const double v = n["code"].Positive();
          if (v != std::floor(v) || v > 0xFFFF) n["code"].Fail("expected an EMCY code 1..0xFFFF");
          f.code = static_cast<uint16_t>(v);
        }
        break;
      case K::kEncoderNoise:
        f.sigma_counts = n["sigma_counts"].Positive();
        break;
      case K::kEncoderSpike:
      case K::kEncoderJump:
        f.counts = n["counts"].Num();
        if (f.counts == 0 || std::abs(f.counts) > 1e12)
          n["counts"].Fail("expected a non-zero count below 1e12");
        if (f.kind == K::kEncoderSpike && f.duration_ticks == 0) f.duration_ticks = 1;
        break;
      case K::kFrameLoss:
      case K::kFrameCorruption:
        if (n.Has("rate")) {
          f.rate = n["rate"].Num();
          if (!(f.rate > 0 && f.rate <= 1)) n["rate"].Fail("expected a probability in (0, 1]");
        }
        if (n.Has("frames")) f.frame_classes = ReadFrameClasses(n["frames"]);
        break;
      case K::kSyncJitter:
        f.jitter_us = n["jitter_us"].Positive();
        if (f.jitter_us >= s.period_us)
          n["jitter_us"].Fail("must be below the period (" + std::to_string(s.period_us) + " us)");
        break;
      case K::kOverrun: {
        const double v = n["ticks"].Positive();
        if (v != std::floor(v) || v > 100000) n["ticks"].Fail("expected a whole number 1..100000");
        f.ticks = static_cast<int>(v);
        f.duration_ticks = static_cast<uint64_t>(f.ticks);
        break;
      }
      case K::kTorqueLimit: {
        const double v = n["max_torque_per_mille"].NonNeg();
        if (v != std::floor(v) || v > 3000)
          n["max_torque_per_mille"].Fail("expected a whole number 0..3000 (per mille of rated)");
        f.max_torque_per_mille = static_cast<int>(v);
        break;
      }
      case K::kPayload:
        f.mass_kg = n["mass_kg"].Num();
        if (f.mass_kg == 0 || std::abs(f.mass_kg) > 100)
          n["mass_kg"].Fail("expected a non-zero mass within +-100 kg");
        break;
      case K::kImpulse:
        f.force_N = n["force_N"].Vec<3>();
        if (f.duration_ticks == 0)
          f.duration_ticks = static_cast<uint64_t>(std::max(1.0, std::round(0.02 / T)));
        break;
      case K::kNan: {
        const std::string v = n["into"].Str();
        if (v == "target")
          f.nan_target = true;
        else if (v != "encoder")
          n["into"].Fail("expected encoder or target");
        if (!f.nan_target && f.joint < 0) n.Fail("a NaN encoder sample needs target: joint:K");
        break;
      }
      default:
        break;
    }
    // Targets each kind takes.
    const bool one_joint =
        f.kind == K::kEncoderFreeze || f.kind == K::kEncoderSpike || f.kind == K::kEncoderJump;
    if (one_joint && f.joint < 0) n.Fail(f.kind_name + " needs target: joint:K");
    if (f.kind == K::kBusOff && f.leg < 0) n.Fail("bus_off needs target: leg:L");
    if (f.kind == K::kHeartbeatLoss && !f.master && f.joint < 0)
      n.Fail("heartbeat_loss needs target: master or joint:K");
    if (f.master && f.kind != K::kHeartbeatLoss)
      n["target"].Fail("only heartbeat_loss takes target: master");
    if (f.joint < 0 && f.leg >= 0 &&
        (f.kind == K::kDriveFault || f.kind == K::kTorqueLimit || f.kind == K::kEncoderNoise))
      n["target"].Fail(f.kind_name + " takes all or joint:K");
    s.faults.push_back(f);
  }
  if (s.faults.size() > 16) list.Fail("at most 16 faults per scenario");
}
}  // namespace

namespace {
// The plant's scene when the scenario names none: the committed scenes/rapr9.xml for the project's
// robot file, else "" (generated from the plant's robot file when the run starts).
void SceneFollowsPlant(Scenario* s, const std::string& source_dir) {
  namespace fs = std::filesystem;
  if (s->scene_given) return;
  std::error_code ec;
  const bool default_plant =
      fs::equivalent(s->plant_robot_file, fs::path(source_dir) / "scenes/robot/rapr9.yaml", ec);
  s->scene_file =
      default_plant ? (fs::path(source_dir) / "scenes/rapr9.xml").lexically_normal().string() : "";
}
}  // namespace

void SetPlantRobotFile(Scenario* s, const std::string& path, const std::string& source_dir) {
  namespace fs = std::filesystem;
  if (!fs::exists(path)) throw ScenarioError(path, "", 0, "plant robot file not found");
  try {
    robot::LoadRobotDescription(path);
  } catch (const robot::RobotFileError& e) {
    throw ScenarioError(path, "", 0, e.what());
  }
  s->plant_robot_file = fs::absolute(path).lexically_normal().string();
  SceneFollowsPlant(s, source_dir);
}

Scenario LoadScenario(const std::string& path, const std::string& source_dir) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ScenarioError(path, "", 0, "cannot open the scenario file");
  } catch (const YAML::Exception& e) {
    throw ScenarioError(path, "", e.mark.line + 1, "malformed YAML: " + e.msg);
  }
  Scenario s;
  s.file = path;
  Node top(root, path, "");
  if (!top.IsMap()) top.Fail("expected a mapping at the top level");
  top.Only({"name", "description", "robot", "scene", "period_us", "substeps", "seed", "drives",
            "controller", "plant", "phases", "assertions", "faults"});
  namespace fs = std::filesystem;
  fs::path dir = fs::path(path).parent_path();
  s.name = top["name"].Str();
  if (top.Has("description")) s.description = top["description"].Str();
  // A file named by `key` of node `n`: relative to the scenario file, and it must exist.
  auto resolve_in = [&](Node n, const std::string& key) {
    fs::path p = n[key].Str();
    if (p.is_relative()) p = dir / p;
    if (!fs::exists(p)) n[key].Fail("file not found: " + p.string());
    return p.lexically_normal().string();
  };
  auto resolve = [&](const std::string& key, const std::string& def) {
    if (!top.Has(key)) return (fs::path(source_dir) / def).lexically_normal().string();
    return resolve_in(top, key);
  };
  s.robot_file = resolve("robot", "scenes/robot/rapr9.yaml");
  s.plant_robot_file = s.robot_file;
  s.scene_given = top.Has("scene");
  s.scene_file = resolve("scene", "scenes/rapr9.xml");
  if (top.Has("period_us")) s.period_us = static_cast<int>(top["period_us"].Positive());
  if (top.Has("substeps")) {
    double v = top["substeps"].Positive();
    if (v != std::floor(v) || v > 50) top["substeps"].Fail("expected a whole number 1..50");
    s.substeps = static_cast<int>(v);
  }
  if (top.Has("seed")) s.seed = static_cast<uint64_t>(top["seed"].NonNeg());
  if (top.Has("drives")) {
    s.drives = top["drives"].Str();
    if (s.drives != "ideal" && s.drives != "canopen")
      top["drives"].Fail("expected ideal or canopen");
  }

  // A robot file of the plant's or the controller's own (as-built plant vs nominal model).
  if (top.Has("plant")) {
    Node pl = top["plant"];
    pl.Only({"joint_friction_scale", "robot_file", "drive_latency_cycles", "torque_constant_scale",
             "encoder_noise_counts"});
    if (pl.Has("joint_friction_scale"))
      s.joint_friction_scale = pl["joint_friction_scale"].NonNeg();
    if (pl.Has("drive_latency_cycles")) {
      double v = pl["drive_latency_cycles"].NonNeg();
      if (v != std::floor(v) || v > 40)
        pl["drive_latency_cycles"].Fail("expected a whole number 0..40");
      s.drive_latency_cycles = static_cast<int>(v);
    }
    if (pl.Has("torque_constant_scale")) {
      Node t = pl["torque_constant_scale"];
      if (t.IsSeq()) {
        if (t.Size() != 9) t.Fail("expected one number or a list of nine");
        for (size_t k = 0; k < 9; ++k) s.torque_constant_scale[k] = t.At(k).Positive();
      } else {
        s.torque_constant_scale.fill(t.Positive());
      }
    }
    if (pl.Has("encoder_noise_counts"))
      s.encoder_noise_counts = pl["encoder_noise_counts"].NonNeg();
    bool imperfect = s.drive_latency_cycles >= 0 || s.encoder_noise_counts > 0;
    for (double v : s.torque_constant_scale) imperfect = imperfect || v != 1.0;
    if (imperfect && s.drives != "ideal")
      pl.Fail(
          "drive_latency_cycles, torque_constant_scale and encoder_noise_counts need drives: "
          "ideal");
    if (pl.Has("robot_file")) s.plant_robot_file = resolve_in(pl, "robot_file");
  }
  if (top.Has("controller") && top["controller"].Has("robot_file"))
    s.robot_file = resolve_in(top["controller"], "robot_file");
  SceneFollowsPlant(&s, source_dir);

  robot::RobotDescription robot;
  try {
    robot = robot::LoadRobotDescription(s.robot_file);
  } catch (const robot::RobotFileError& e) {
    throw ScenarioError(path, "robot", 0, e.what());
  }
  if (s.plant_robot_file != s.robot_file) {
    try {
      robot::LoadRobotDescription(s.plant_robot_file);
    } catch (const robot::RobotFileError& e) {
      throw ScenarioError(path, "plant.robot_file", 0, e.what());
    }
  }
  s.controller = control::ControllerConfig::FromDescription(robot);
  if (top.Has("controller")) {
    Node c = top["controller"];
    c.Only({"robot_file", "include_link_gravity", "include_link_inertia", "saturation",
            "velocity_filter_hz", "collaborative_damping", "gains", "wall", "tau0_Nm",
            "friction_compensation", "friction_smoothing_rad_per_s", "friction_velocity",
            "on_drive_fault", "on_encoder_fault", "degraded_min_conditioning_ratio",
            "encoder_monitor"});
    control::DegradedConfig& dg = s.controller.degraded;
    if (c.Has("on_drive_fault")) {
      const std::string v = c["on_drive_fault"].Str();
      if (v == "degraded")
        dg.on_drive_fault = control::DriveFaultPolicy::kDegraded;
      else if (v == "quick_stop")
        dg.on_drive_fault = control::DriveFaultPolicy::kQuickStop;
      else
        c["on_drive_fault"].Fail("expected degraded or quick_stop");
    }
    if (c.Has("on_encoder_fault")) {
      const std::string v = c["on_encoder_fault"].Str();
      if (v == "degraded")
        dg.on_encoder_fault = control::EncoderFaultPolicy::kDegraded;
      else if (v == "stop")
        dg.on_encoder_fault = control::EncoderFaultPolicy::kStop;
      else
        c["on_encoder_fault"].Fail("expected degraded or stop");
    }
    if (c.Has("degraded_min_conditioning_ratio")) {
      dg.min_conditioning_ratio = c["degraded_min_conditioning_ratio"].Positive();
      if (!(dg.min_conditioning_ratio < 1))
        c["degraded_min_conditioning_ratio"].Fail("must be in (0, 1)");
    }
    if (c.Has("encoder_monitor")) {
      Node m = c["encoder_monitor"];
      m.Only({"enabled", "window_ticks", "threshold_rad", "relative", "confirm_ticks"});
      auto count = [&](const char* key, int lo, int hi) {
        const double v = m[key].Num();
        if (!(v >= lo && v <= hi) || v != std::floor(v))
          m[key].Fail("expected a whole number in [" + std::to_string(lo) + ", " +
                      std::to_string(hi) + "]");
        return static_cast<int>(v);
      };
      if (m.Has("enabled")) dg.encoder_monitor = m["enabled"].Bool();
      if (m.Has("window_ticks")) dg.monitor_window_ticks = count("window_ticks", 1, 100);
      if (m.Has("threshold_rad")) dg.monitor_threshold_rad = m["threshold_rad"].Positive();
      if (m.Has("relative")) dg.monitor_relative = m["relative"].NonNeg();
      if (m.Has("confirm_ticks")) dg.monitor_confirm_ticks = count("confirm_ticks", 1, 1000);
    }
    if (c.Has("friction_compensation"))
      s.controller.friction.enabled = c["friction_compensation"].Bool();
    if (c.Has("friction_smoothing_rad_per_s"))
      s.controller.friction.smoothing_rad_per_s = c["friction_smoothing_rad_per_s"].Positive();
    if (c.Has("friction_velocity")) {
      std::string v = c["friction_velocity"].Str();
      if (v == "target_in_task")
        s.controller.friction.velocity = control::FrictionVelocity::kTargetInTask;
      else if (v == "measured")
        s.controller.friction.velocity = control::FrictionVelocity::kMeasured;
      else
        c["friction_velocity"].Fail("expected target_in_task or measured");
    }
    if (c.Has("include_link_gravity"))
      s.controller.dynamics.include_link_gravity = c["include_link_gravity"].Bool();
    if (c.Has("include_link_inertia"))
      s.controller.dynamics.include_link_inertia = c["include_link_inertia"].Bool();
    if (c.Has("saturation")) {
      std::string v = c["saturation"].Str();
      if (v == "scale")
        s.controller.saturation = control::SaturationPolicy::kScaleUniform;
      else if (v == "clip")
        s.controller.saturation = control::SaturationPolicy::kClipPerJoint;
      else
        c["saturation"].Fail("expected scale or clip");
    }
    if (c.Has("velocity_filter_hz")) s.velocity_filter_hz = c["velocity_filter_hz"].NonNeg();
    if (c.Has("collaborative_damping")) {
      Eigen::Vector2d dd = c["collaborative_damping"].Vec<2>();
      if (!(dd.minCoeff() >= 0)) c["collaborative_damping"].Fail("must be >= 0");
      s.controller.collaborative_D.diagonal() << dd[0], dd[0], dd[0], dd[1], dd[1], dd[1];
    }
    if (c.Has("gains")) {
      Node g = c["gains"];
      g.Only({"K_translational_N_per_m", "K_rotational_Nm", "D_translational_Ns_per_m",
              "D_rotational_Nms_per_rad"});
      auto& G = robot.gains;
      if (g.Has("K_translational_N_per_m"))
        G.K_translational_N_per_m = g["K_translational_N_per_m"].NonNeg();
      if (g.Has("K_rotational_Nm")) G.K_rotational_Nm = g["K_rotational_Nm"].NonNeg();
      if (g.Has("D_translational_Ns_per_m"))
        G.D_translational_Ns_per_m = g["D_translational_Ns_per_m"].NonNeg();
      if (g.Has("D_rotational_Nms_per_rad"))
        G.D_rotational_Nms_per_rad = g["D_rotational_Nms_per_rad"].NonNeg();
      s.controller.task_gains =
          control::ImpedanceGains::Diagonal(G.K_translational_N_per_m, G.K_rotational_Nm,
                                            G.D_translational_Ns_per_m, G.D_rotational_Nms_per_rad);
    }
    if (c.Has("wall")) {
      Node w = c["wall"];
      w.Only({"centre_xy_m", "radius_m"});
      s.controller.wall.centre_xy_m = w["centre_xy_m"].Vec<2>();
      s.controller.wall.radius_m = w["radius_m"].Positive();
    }
    if (c.Has("tau0_Nm")) s.controller.tau0_Nm = c["tau0_Nm"].Vec<9>();
  }

  robot::RobotKinematics kin(robot);
  robot::WorkspaceAnalyzer wa(kin);
  Node phases = top["phases"];
  if (!phases.IsSeq() || phases.Size() == 0) phases.Fail("expected a non-empty list of phases");
  Pose last = robot.home;
  int recorded = 0;
  for (size_t i = 0; i < phases.Size(); ++i) {
    Node pn = phases.At(i);
    pn.Only({"name", "mode", "duration_s", "trajectory", "operator", "record_at_s"});
    Phase ph;
    ph.name = pn.Has("name") ? pn["name"].Str() : "phase" + std::to_string(i);
    ph.mode = Mode(pn["mode"]);
    ph.duration_s = pn["duration_s"].Positive();
    // A bound, so that a typo (1e9) is an error rather than a run that never ends: one day.
    if (ph.duration_s > 86400.0) pn["duration_s"].Fail("longer than one day (86400 s)");
    if (pn.Has("trajectory")) {
      if (ph.mode != control::ControlMode::kTask)
        pn["trajectory"].Fail("only task-mode phases follow a trajectory");
      Node tr = pn["trajectory"];
      if (!tr.IsSeq()) tr.Fail("expected a list of segments");
      double total = 0;
      for (size_t k = 0; k < tr.Size(); ++k) {
        Node sn = tr.At(k);
        if (!sn.IsMap()) sn.Fail("expected a segment");
        Segment seg;
        seg.key = sn.path();
        if (sn.Has("move")) {
          sn.Only({"move"});
          Node m = sn["move"];
          seg.kind = Segment::Kind::kMove;
          seg.to = ReadPose(m, robot.home);
          seg.duration_s = m["duration_s"].Positive();
          CheckReachable(wa, seg.to, m);
          last = seg.to;
        } else if (sn.Has("hold")) {
          sn.Only({"hold"});
          seg.kind = Segment::Kind::kHold;
          seg.duration_s = sn["hold"].Positive();
        } else if (sn.Has("sinusoid")) {
          sn.Only({"sinusoid"});
          Node m = sn["sinusoid"];
          m.Only({"axis", "amplitude", "frequency_hz", "cycles"});
          seg.kind = Segment::Kind::kSinusoid;
          seg.axis = Axis6(m["axis"]);
          seg.amplitude = m["amplitude"].Num() * (seg.axis >= 3 ? kDeg : 1.0);
          seg.frequency_hz = m["frequency_hz"].Positive();
          seg.duration_s = m["cycles"].Positive() / seg.frequency_hz;
          Pose peak = last;
          if (seg.axis < 3)
            peak.p_WP_W[seg.axis] += seg.amplitude;
          else
            peak.R_WB = robot::AxisAngle(Vector3d::Unit(seg.axis - 3), seg.amplitude) * last.R_WB;
          CheckReachable(wa, peak, m);
        } else if (sn.Has("fourier")) {
          sn.Only({"fourier"});
          Node m = sn["fourier"];
          m.Only({"base_frequency_hz", "cycles", "sin", "cos"});
          seg.kind = Segment::Kind::kFourier;
          seg.fourier.base_frequency_hz = m["base_frequency_hz"].Positive();
          const double cycles = m["cycles"].Positive();
          if (cycles != std::floor(cycles)) m["cycles"].Fail("expected a whole number of periods");
          seg.duration_s = cycles / seg.fourier.base_frequency_hz;
          for (const char* part : {"sin", "cos"}) {
            Node c = m[part];
            if (!c.IsSeq() || c.Size() == 0) c.Fail("expected a list of harmonics, 6 numbers each");
            auto& dst = std::string(part) == "sin" ? seg.fourier.sin : seg.fourier.cos;
            for (size_t l = 0; l < c.Size(); ++l) {
              const auto v = c.At(l).Vec<6>();
              dst.push_back({v[0], v[1], v[2], v[3], v[4], v[5]});
            }
          }
          if (seg.fourier.sin.size() != seg.fourier.cos.size())
            m["cos"].Fail("needs as many harmonics as sin");
          for (int c = 0; c < 6; ++c) {
            double v0 = 0, a0 = 0, scale = 0;
            for (size_t l = 0; l < seg.fourier.sin.size(); ++l) {
              const double L = static_cast<double>(l + 1);
              v0 += L * seg.fourier.sin[l][c];
              a0 += L * L * seg.fourier.cos[l][c];
              scale += L * L * (std::abs(seg.fourier.sin[l][c]) + std::abs(seg.fourier.cos[l][c]));
            }
            if (std::abs(v0) > 1e-9 * (1 + scale) || std::abs(a0) > 1e-9 * (1 + scale))
              m["sin"].Fail("not at rest at the ends: DoF " + std::to_string(c) +
                            " needs sum l sin[l] = 0 and sum l^2 cos[l] = 0");
          }
          // Reachable all along (sampled at 200 points per period).
          const int n = static_cast<int>(200 * cycles);
          for (int k = 0; k <= n; ++k) {
            control::Target tg;
            SampleFourier(seg.fourier, last, k * seg.duration_s / n, &tg);
            CheckReachable(wa, tg.pose, m);
          }
        } else if (sn.Has("replay")) {
          sn.Only({"replay"});
          Node m = sn["replay"];
          m.Only({"segment_duration_s", "hold_s"});
          if (recorded == 0) m.Fail("nothing was recorded before this replay (record_at_s)");
          seg.kind = Segment::Kind::kReplay;
          seg.replay_segment_s = m["segment_duration_s"].Positive();
          seg.replay_hold_s = m["hold_s"].NonNeg();
          seg.duration_s = recorded * (seg.replay_segment_s + seg.replay_hold_s);
        } else {
          sn.Fail("expected one of move, hold, sinusoid, fourier, replay");
        }
        total += seg.duration_s;
        ph.trajectory.push_back(seg);
      }
      if (total > ph.duration_s + 1e-9)
        pn["duration_s"].Fail("shorter than its trajectory (" + std::to_string(total) + " s)");
    }
    if (pn.Has("operator")) ph.op = ReadOperator(pn["operator"]);
    if (pn.Has("record_at_s")) {
      Node r = pn["record_at_s"];
      if (!r.IsSeq()) r.Fail("expected a list of times");
      for (size_t k = 0; k < r.Size(); ++k) {
        double t = r.At(k).NonNeg();
        if (t > ph.duration_s) r.At(k).Fail("after the end of the phase");
        ph.record_at_s.push_back(t);
      }
      recorded += static_cast<int>(r.Size());
    }
    s.phases.push_back(ph);
  }
  if (top.Has("faults")) ReadFaults(top["faults"], s, robot::JointNames(robot));
  if (top.Has("assertions")) {
    Node a = top["assertions"];
    if (!a.IsMap()) a.Fail("expected a mapping metric: {min: v, max: v}");
    for (const auto& kv : root["assertions"]) {
      std::string metric = kv.first.as<std::string>();
      Node m = a[metric];
      bool known = false;
      for (const auto& k : KnownMetrics()) known |= (k == metric);
      if (!known) m.Fail("unknown metric (see rapr run --list-metrics)");
      m.Only({"min", "max"});
      Assertion as;
      as.metric = metric;
      if (m.Has("min")) as.min = m["min"].Num();
      if (m.Has("max")) as.max = m["max"].Num();
      s.assertions.push_back(as);
    }
  }
  return s;
}

}  // namespace rapr::sim
