// Scenario files (scenes/scenarios/*.yaml): a sequence of phases, each with a control mode, a
// target trajectory (task mode), a simulated operator and what to record; plus the metrics'
// assertions. Validated like the robot file: unknown keys, wrong types and unreachable targets are
// errors that name the file, the key path and the line.
#pragma once

#include <array>

#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "hil/sim/fault_spec.h"
#include "plugin/control/controller.h"

namespace rapr::sim {

using robot::Pose;
using robot::Vector3d;
using robot::Vector6d;

class ScenarioError : public std::runtime_error {
 public:
  ScenarioError(const std::string& file, const std::string& key, int line, const std::string& what);
};

/// One piece of a task-mode trajectory.
/// A finite Fourier series per DoF (Swevers et al.), the excitation trajectory of `rapr excite`:
/// offset_c(t) = sum_l sin[l][c] sin(l w t) + cos[l][c] (cos(l w t) - 1), w = 2 pi base_frequency,
/// l = 1..L, for c = x y z (m) and rx ry rz (rad); the orientation is Rz(rz) Ry(ry) Rx(rx) R_start
/// (base-frame axes). Offset 0 at t = 0 by construction; at rest (velocity and acceleration 0) at
/// both ends of every period when sum_l l sin[l][c] = 0 and sum_l l^2 cos[l][c] = 0 (checked).
struct FourierSpec {
  double base_frequency_hz = 0;
  std::vector<std::array<double, 6>> sin, cos;  ///< [harmonic l - 1][DoF c]
};

struct Segment {
  enum class Kind { kMove, kHold, kSinusoid, kReplay, kFourier };
  Kind kind = Kind::kHold;
  std::string key;  ///< e.g. phases[1].trajectory[0] (for messages)
  double duration_s = 0;
  Pose to;               ///< kMove: target pose (absolute)
  int axis = 0;          ///< kSinusoid: 0..5 = x y z rx ry rz (base frame)
  double amplitude = 0;  ///< kSinusoid: m or rad; offset = A (1 - cos(2 pi f t)) / 2
  double frequency_hz = 0;
  double replay_segment_s = 1.0, replay_hold_s = 0.5;  ///< kReplay
  FourierSpec fourier;                                 ///< kFourier
};

struct OperatorSpec {
  enum class Kind { kNone, kConstant, kSinusoid, kHand };
  Kind kind = Kind::kNone;
  Vector3d force_N = Vector3d::Zero();  ///< kConstant (world frame, at the handle)
  double start_s = 0, stop_s = std::numeric_limits<double>::infinity();  ///< phase time
  int axis = 0;                                                          ///< kSinusoid: 0..2
  double amplitude_N = 0, frequency_hz = 0, phase_deg = 0;  ///< kSinusoid: A sin(2 pi f t + phase)
  double stiffness_N_per_m = 0, damping_Ns_per_m = 0;       ///< kHand
  std::vector<std::pair<Vector3d, double>> hand_path;  ///< kHand: (offset_m from start, duration_s)
  /// kHand, one per hand_path waypoint: the hand's rotation at that waypoint, a rotation vector
  /// (rad, base frame) applied to the grip's start orientation (`rotation_deg` of the waypoint,
  /// default none). Interpolated like the offsets (quintic in the rotation vector).
  std::vector<Vector3d> hand_rotation_rad;
  /// The operator's grip on the handle holds its orientation (any kind but kNone): a torque
  /// k (rotation vector of R_start R^T) - c w about the handle, as a wrist would.
  double wrist_stiffness_Nm_per_rad = 2.0, wrist_damping_Nms_per_rad = 0.1;
};

struct Phase {
  std::string name;
  control::ControlMode mode = control::ControlMode::kTask;
  double duration_s = 0;
  std::vector<Segment> trajectory;
  OperatorSpec op;
  std::vector<double> record_at_s;  ///< teach: record the estimated pose at these phase times
};

struct Assertion {
  std::string metric;
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
};

struct Scenario {
  std::string file, name, description;
  /// The controller's robot file (resolved): `controller.robot_file`, else `robot`, else the
  /// project's scenes/robot/rapr9.yaml. Its model, gains and encoder zero offsets are the
  /// controller's.
  std::string robot_file;
  /// The plant's robot file (resolved): `plant.robot_file`, else `robot`. The MuJoCo plant, the
  /// drives' encoders (zero offsets) and torque limits come from it.
  std::string plant_robot_file;
  /// The plant's MJCF (resolved): `scene`, else scenes/rapr9.xml for the default robot file; empty
  /// when the scene is generated from plant_robot_file at the start of the run.
  std::string scene_file;
  bool scene_given = false;  ///< the file names its `scene` (else it follows the plant robot file)
  int period_us = 500;
  int substeps = 1;
  uint64_t seed = 1;
  std::string drives = "ideal";
  double velocity_filter_hz = 400;
  /// Plant only: scales the robot file's joint friction (MuJoCo frictionloss and damping of the
  /// nine actuated joints); 1 = as the file says, 0 = frictionless (what-if runs).
  double joint_friction_scale = 1.0;
  /// Plant only, ideal drives only (bench imperfections for robustness sweeps): the drives'
  /// command-to-torque latency in cycles (`plant.drive_latency_cycles`, 0..40; -1 = the scene's
  /// rapr_latency_cycles), the actual / nominal torque constant per joint
  /// (`plant.torque_constant_scale`: one number or nine) and the standard deviation of Gaussian
  /// encoder noise in counts (`plant.encoder_noise_counts`, seeded by `seed`).
  int drive_latency_cycles = -1;
  std::array<double, 9> torque_constant_scale{1, 1, 1, 1, 1, 1, 1, 1, 1};
  double encoder_noise_counts = 0;
  control::ControllerConfig controller;
  std::vector<Phase> phases;
  std::vector<Assertion> assertions;
  /// Faults injected during the run (`faults:`; faults.h). Bus and drive faults need
  /// `drives: canopen`; in-process runs (`rapr run`) only.
  std::vector<FaultSpec> faults;
  double duration_s() const {
    double t = 0;
    for (const auto& p : phases) t += p.duration_s;
    return t;
  }
};

/// The metric names assertions may use (see metrics.h).
const std::vector<std::string>& KnownMetrics();

/// Replaces the plant's robot file (`rapr run --plant-robot FILE`): validated; the plant's scene is
/// then generated from it unless the scenario names its `scene`.
/// @throws ScenarioError naming the file when it cannot be loaded.
void SetPlantRobotFile(Scenario* scenario, const std::string& path, const std::string& source_dir);

/// Loads and validates a scenario; `source_dir` is the repository root (for default robot/scene).
/// @throws ScenarioError
Scenario LoadScenario(const std::string& path, const std::string& source_dir);

}  // namespace rapr::sim
