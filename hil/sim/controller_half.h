// The controller's half of the session loop (no MuJoCo): what the scenario asks of the controller
// phase by phase — the control mode, the task-mode target trajectory (after a collaborative phase
// it starts where the controller estimates the robot is), the taught poses of a teach phase — and
// the controller columns of the log row. The in-process run hands it to the plugin as its
// TargetSource (the plugin's tick calls ControllerSide::Tick inside mj_step); the split `rapr
// controller` calls Tick() itself on the feedback from the bus. Either way ControllerSide::Tick is
// the tick, with the same target.
#pragma once

#include <memory>
#include <vector>

#include "hil/sim/log_schema.h"
#include "hil/sim/scenario.h"
#include "hil/sim/trajectory.h"
#include "plugin/tick/controller_side.h"

namespace rapr::sim {

class ControllerHalf final : public plugin::TargetSource {
 public:
  /// `side` outlives this object (owned by the plugin in-process, by the split controller
  /// otherwise). `home`: the controller robot file's home pose (the first trajectory's start).
  ControllerHalf(const Scenario& scenario, tick::ControllerSide* side, const Pose& home);

  /// Phase `pi` starts at bench time `t0_s`: its trajectory and control mode. Not on the tick path
  /// (builds the trajectory).
  void BeginPhase(size_t pi, double t0_s);
  /// The phase's target at bench time t_s (TargetSource). noexcept, no allocation.
  void Sample(double t_s, control::Target* target) noexcept override;
  /// One controller tick on `feedback` at bench time `t_s` (the split controller; in-process the
  /// plugin runs the same ControllerSide::Tick with Sample() as its target). noexcept.
  void Tick(const drives::JointFeedback& feedback, double t_s,
            drives::JointCommand* command) noexcept;
  /// After the tick: records the taught poses due at `phase_time_s` and fills the row's controller
  /// columns (`feedback_fault_mask`: the drive_fault_mask the controller saw). noexcept, no
  /// allocation (the taught poses' capacity is reserved up front).
  void AfterTick(double phase_time_s, uint32_t feedback_fault_mask, TickRow* row) noexcept;
  /// The phase is over: the next trajectory starts at this one's end.
  void EndPhase();

  tick::ControllerSide& side() noexcept { return *side_; }
  const std::vector<Pose>& taught() const noexcept { return taught_; }

 private:
  const Scenario& sc_;
  tick::ControllerSide* side_;
  Pose start_pose_;
  control::ControlMode prev_mode_ = control::ControlMode::kTask;
  std::unique_ptr<Trajectory> traj_;
  std::vector<Pose> taught_;
  size_t phase_ = 0, rec_idx_ = 0;
};

}  // namespace rapr::sim
