// The rapr HIL plugin: owns the 2 kHz tick and hosts the controller and the drives inside MuJoCo.
//
// Shaped as MuJoCo >= 2.3 plugins are (Config::FromModel, Create returning null on bad config,
// Compute, Reset, per-instance state); plugin/README.md maps it onto mjpPlugin. On MuJoCo 2.2 it
// runs from the global mjcb_control callback (see rapr_plugin.h), so one instance per process.
//
// One tick, every `substeps` mj_step calls, with one cycle of latency as on the real robot:
//   encoders sampled from the plant state (after the previous step) -> feedback -> controller
//   (FK of the quantised encoder angles, filtered differentiated velocities; never MuJoCo's truth)
//   -> command -> drives -> MuJoCo ctrl (the torque the drives apply during this step).
// Compute() is noexcept and allocates nothing.
#pragma once

#include <array>
#include <memory>
#include <string>

#include <mujoco/mujoco.h>

#include "drives/joint_io.h"
#include "plugin/control/controller.h"
#include "plugin/mujoco/plugin_config.h"
#include "plugin/tick/controller_side.h"

namespace rapr::plugin {

/// Supplies the controller's target (task mode) each tick. Called from the tick: noexcept, no
/// allocation.
class TargetSource {
 public:
  virtual ~TargetSource() = default;
  virtual void Sample(double t_s, control::Target* target) noexcept = 0;
};

/// What one tick saw and did. The session loop (hil/sim) measures the plant itself (PlantHalf: F/T,
/// twists, closure); the record keeps the encoders' true angles and the platform pose for a host
/// that runs the plugin alone.
struct TickRecord {
  uint64_t tick = 0;
  double time_s = 0;
  std::array<double, 9> q_meas_rad{};  ///< from the encoders
  std::array<double, 9> qdot_est_rad_per_s{};
  std::array<double, 9> q_true_rad{};      ///< MuJoCo (validation only)
  std::array<double, 9> tau_cmd_Nm{};      ///< what the controller commanded
  std::array<double, 9> tau_applied_Nm{};  ///< what the drives apply during this step
  robot::Pose pose_est;                    ///< FK of the encoder angles
  robot::Pose pose_true;                   ///< MuJoCo's platform body (validation only)
  robot::Vector6d twist_est = robot::Vector6d::Zero();  ///< [v; ω], W (the controller's)
  control::Target target;
  double saturation_scale = 0;
  control::ControlMode mode = control::ControlMode::kTask;
  uint32_t controller_flags = 0;
  uint32_t drive_fault_mask = 0;  ///< the feedback's: bit k stale or in Fault
  bool all_fresh = false;         ///< every drive's feedback arrived for this tick
};

class HilPlugin {
 public:
  /// @return null with the reason in *error when the model lacks the rapr joints/actuators/bodies,
  ///         or the robot file is bad.
  static std::unique_ptr<HilPlugin> Create(const mjModel* m, mjData* d, const PluginConfig& config,
                                           const control::ControllerConfig* controller_config,
                                           std::string* error);

  /// Called on every mj_step (mjcb_control). Runs a tick every `substeps` calls, holds ctrl
  /// between.
  void Compute(const mjModel* m, mjData* d) noexcept;
  /// Back to the power-on state (drives, filters, tick counter).
  void Reset(const mjModel* m, mjData* d) noexcept;

  /// Swaps the drives (by default the ideal drive with the encoders of the plugin's robot file).
  /// A session with a plant robot file of its own builds the drives from that file. Not on the
  /// tick path.
  void SetDriveSystem(std::unique_ptr<drives::DriveSystem> drives) { drives_ = std::move(drives); }
  void SetTargetSource(TargetSource* source) noexcept { target_source_ = source; }
  control::Controller& controller() noexcept { return side_->controller(); }
  tick::ControllerSide& controller_side() noexcept { return *side_; }
  drives::DriveSystem& drive_system() noexcept { return *drives_; }
  const robot::RobotDescription& robot() const noexcept { return robot_; }
  const PluginConfig& config() const noexcept { return config_; }
  const TickRecord& last_tick() const noexcept { return record_; }
  uint64_t ticks() const noexcept { return record_.tick; }
  bool tick_ran_last_step() const noexcept { return ticked_; }

  /// MuJoCo addresses of the robot's joints (robot joint order).
  const std::array<int, 9>& qpos_adr() const noexcept { return qpos_adr_; }
  const std::array<int, 9>& dof_adr() const noexcept { return dof_adr_; }
  int platform_body() const noexcept { return platform_body_; }
  int handle_body() const noexcept { return handle_body_; }

 private:
  HilPlugin() = default;

  PluginConfig config_;
  robot::RobotDescription robot_;
  std::unique_ptr<tick::ControllerSide> side_;
  std::unique_ptr<drives::DriveSystem> drives_;
  TargetSource* target_source_ = nullptr;
  std::array<int, 9> qpos_adr_{}, dof_adr_{}, actuator_{};
  int platform_body_ = -1, handle_body_ = -1;
  uint64_t step_count_ = 0;
  bool ticked_ = false;
  TickRecord record_;
};

}  // namespace rapr::plugin
