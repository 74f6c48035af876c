// Pieces the lockstep runner (`rapr run`), the split processes (`rapr plant` / `rapr controller`)
// and the split reference run share, so that they cannot drift apart: the scenario's simulated
// operator, the CANopen drive configuration from the robot file, and the in-process HIL set-up.
#pragma once

#include <memory>
#include <string>

#include <mujoco/mujoco.h>

#include "drives/canopen_drive_system.h"
#include "hil/sim/scenario.h"
#include "plugin/mujoco/rapr_plugin.h"

namespace rapr::sim {

/// The hand's position on its path at phase time `t` (quintic between the cumulative waypoints,
/// offsets from `start`), with its velocity in *vel.
Vector3d HandPosition(const OperatorSpec& op, const Vector3d& start, double t, Vector3d* vel);

/// The operator's wrench on the handle at phase time `tp` (world frame, at the handle's centre of
/// mass): the push or hand force, and the grip's wrist torque holding the orientation `R_grip`.
/// Written into d->xfrc_applied of `handle_body` (a negative body: nothing is applied, zeros out).
void ApplyOperatorWrench(const mjModel* m, mjData* d, const OperatorSpec& op, int handle_body,
                         const Vector3d& handle_start, const Eigen::Matrix3d& R_grip, double tp,
                         Vector3d* force_N, Vector3d* torque_Nm);

/// Applies the scenario's plant settings to a loaded scene: the timestep (period / substeps), the
/// energy computation (for the passivity metric) and the joint-friction scale of the nine actuated
/// joints at `dof_adr` (robot order). Every plant of a scenario (in-process or split) goes through
/// this, before its first step.
void ConfigurePlantModel(const Scenario& scenario, const std::array<int, 9>& dof_adr, mjModel* m);

/// The emulated drives' configuration from the robot file (belt ratio, SGMCS motor figures).
drives::CanopenDriveSystemConfig CanopenConfigFor(const robot::RobotDescription& robot,
                                                  int period_us);

/// MuJoCo model + data + the installed rapr plugin for a scenario, with the scenario's drives.
class HilSession {
 public:
  /// @return null with the reason in *error (scene that does not load, bad plugin configuration,
  ///         drives that do not boot).
  static std::unique_ptr<HilSession> Create(const Scenario& scenario, std::string* error);
  ~HilSession();
  HilSession(const HilSession&) = delete;
  HilSession& operator=(const HilSession&) = delete;

  mjModel* model() const { return m_; }
  mjData* data() const { return d_; }
  plugin::HilPlugin& plugin() const { return *plugin::Instance(handle_); }

 private:
  HilSession() = default;
  mjModel* m_ = nullptr;
  mjData* d_ = nullptr;
  rapr_plugin* handle_ = nullptr;
};

}  // namespace rapr::sim
