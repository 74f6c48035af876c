// The plant's half of the session loop: the MuJoCo scene of the scenario's plant (the given MJCF,
// or one generated from the plant's robot file), the simulated operator, one HIL step, and the
// plant columns of the log row (validation data: the controller never sees it). The in-process run
// installs the rapr plugin on it (the tick runs inside mj_step's mjcb_control); the split `rapr
// plant` steps it with the torque of its drive bank.
//
// Step order (one tick = `substeps` mj_step calls), identical in both:
//   ApplyOperator (xfrc_applied from the state after the previous step) -> JointState (what the
//   encoders sample) -> [drives] -> Step(applied): ctrl, the F/T reading of the previous step,
//   mj_step, the platform pose and twist of this step's kinematics, the remaining substeps, then
//   the closure, accelerations, energy and handle twist of the last substep's forward pass (the
//   state before its integration, as MuJoCo leaves them after mj_step).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "drives/joint_io.h"
#include "hil/sim/log_schema.h"
#include "hil/sim/scenario.h"
#include "plugin/mujoco/hil_plugin.h"

struct rapr_plugin;

namespace rapr::sim {

class FaultInjection;

/// Applies the scenario's plant settings to a loaded scene: the timestep (period / substeps), the
/// energy computation (for the passivity metric) and the joint-friction scale of the nine actuated
/// joints at `dof_adr` (robot order).
void ConfigurePlantModel(const Scenario& scenario, const std::array<int, 9>& dof_adr, mjModel* m);

class PlantHalf {
 public:
  struct Options {
    bool install_plugin = false;  ///< in-process: the plugin runs the tick inside mj_step
    /// Where a generated plant scene is written (plant_scene.xml); "" = a temporary folder.
    std::string scene_out_dir;
    /// Without the plugin: the caller injects the scenario's faults (the split `rapr plant`,
    /// hil/sim/faults.h's AttachDrives); else a scenario with faults is refused.
    bool caller_injects_faults = false;
  };

  /// @return null with the reason in *error (a scene that does not load or lacks the robot's
  ///         joints and motors, a plant robot file that cannot be turned into a scene, a bad
  ///         plugin configuration). Disagreements between the scene's own settings and the
  ///         scenario (the scenario wins) are in warnings().
  static std::unique_ptr<PlantHalf> Create(const Scenario& scenario, const Options& options,
                                           std::string* error);
  ~PlantHalf();
  PlantHalf(const PlantHalf&) = delete;
  PlantHalf& operator=(const PlantHalf&) = delete;

  mjModel* model() const noexcept { return m_; }
  mjData* data() const noexcept { return d_; }
  /// The installed plugin (Options::install_plugin), else null.
  plugin::HilPlugin* plugin() const noexcept;
  /// The plant's robot file (scenario plant_robot_file).
  const robot::RobotDescription& robot() const noexcept { return robot_; }
  const std::string& scene_file() const noexcept { return scene_file_; }
  const std::vector<std::string>& warnings() const noexcept { return warnings_; }
  const std::array<int, 9>& qpos_adr() const noexcept { return qpos_adr_; }
  const std::array<int, 9>& dof_adr() const noexcept { return dof_adr_; }
  int platform_body() const noexcept { return platform_body_; }
  int handle_body() const noexcept { return handle_body_; }
  double time_s() const noexcept { return d_->time; }
  /// The scenario's fault injection (faults.h), null when it lists no faults.
  FaultInjection* faults() const noexcept { return faults_.get(); }

  /// A phase begins: the operator's grip holds the handle's present orientation.
  void BeginPhase(const Phase& phase) noexcept;
  /// The operator's wrench at phase time `tp` (into xfrc_applied); the row's op_* columns. With
  /// faults: then FaultInjection::BeginTick(row->tick) (faults start and end, plant faults).
  void ApplyOperator(double tp, TickRow* row) noexcept;
  /// The joint state the encoders sample (the state after the previous step).
  void JointState(drives::PlantJointState* state) const noexcept;
  /// One HIL step: ctrl = *applied (null: the installed plugin sets ctrl inside the step), then
  /// `substeps` mj_step; fills the row's plant columns and time_after_s. @return false when the
  /// simulation diverged: any non-finite qpos or qvel, or MuJoCo 2.2 found a bad qpos/qvel/qacc
  /// during these steps (it warns, mjWARN_BADQPOS/BADQVEL/BADQACC, and resets the state to qpos0).
  bool Step(const drives::PlantJointTorque* applied, TickRow* row) noexcept;

 private:
  PlantHalf() = default;
  const Scenario* sc_ = nullptr;
  mjModel* m_ = nullptr;
  mjData* d_ = nullptr;
  rapr_plugin* plugin_ = nullptr;
  robot::RobotDescription robot_;
  std::string scene_file_;
  std::vector<std::string> warnings_;
  std::array<int, 9> qpos_adr_{}, dof_adr_{}, actuator_{};
  int platform_body_ = -1, handle_body_ = -1, platform_dof_ = -1;
  int force_adr_ = -1, torque_adr_ = -1, ft_site_ = -1;
  /// Scenes without MuJoCo's F/T sensors (the default since issue 13): the handle's [f; τ] in the
  /// site frame as the sensors would read it, computed after the previous step along the handle's
  /// chain (scene::LeafSiteForceTorque).
  mjtNum ft_prev_[6] = {0, 0, 0, 0, 0, 0};
  std::vector<mjtNum> qvel_step_;  ///< qvel before the last mj_step (sized nv at creation)
  const OperatorSpec* op_ = nullptr;
  Vector3d handle_start_ = Vector3d::Zero();
  Eigen::Matrix3d R_grip_ = Eigen::Matrix3d::Identity();
  std::unique_ptr<FaultInjection> faults_;
};

}  // namespace rapr::sim
