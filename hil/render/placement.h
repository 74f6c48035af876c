// Placing the MuJoCo scene of the robot at a platform pose without simulating: the nine actuated
// hinges get q (the scene's hinge `ref` is the home angle, so qpos = q), the platform's freejoint
// (scenes generated with `--platform free`) gets the pose, and the passive joints (U-joint hinges and,
// in the default scene, the platform's ball joint on leg 1) are solved so that every `connect` closure holds
// (Gauss-Newton on the 3-D anchor residuals, continued from the previous configuration in small
// steps so it stays on the assembled branch).
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <vector>

#include "plugin/robot/kinematics.h"

namespace rapr::render {

class RobotPlacer {
 public:
  /// @throws RenderError when the scene lacks the robot file's hinges or the platform's joint
  ///         (freejoint `platform_free` or ball joint `platform_ball`).
  RobotPlacer(const mjModel* m, const robot::RobotKinematics& kin);

  /// Places the scene at (pose, q): d->qpos is set, the passive joints solved, mj_forward called.
  /// Starts from the configuration currently in d (qpos0 after mj_resetData).
  /// @return the largest closure violation afterwards, m (< 1e-6 when the pair is consistent).
  double Place(mjData* d, const robot::Pose& pose, const robot::Vector9d& q_rad) const;
  /// The same by inverse kinematics of the pose. @return false (d untouched) when IK fails.
  bool PlaceByIk(mjData* d, const robot::Pose& pose, double* violation_m = nullptr) const;
  /// The same from joint angles by forward kinematics. @return false when FK fails.
  bool PlaceByFk(mjData* d, const robot::Vector9d& q_rad, double* violation_m = nullptr) const;
  /// Writes a full qpos (e.g. from a run's qpos.csv) and runs mj_forward.
  void SetQpos(mjData* d, const std::vector<double>& qpos) const;

  /// qpos address of the platform's freejoint, -1 when the platform hangs on a ball joint.
  int platform_qposadr() const { return free_qpos_; }

 private:
  void SetActuatedAndPlatform(mjData* d, const robot::Pose& pose, const robot::Vector9d& q) const;
  double Solve(mjData* d, int iterations) const;
  const mjModel* m_;
  const robot::RobotKinematics& kin_;
  std::array<int, 9> hinge_qpos_{};
  int free_qpos_ = -1;
  std::vector<int> passive_qpos_, passive_dof_;  // passive hinges
  std::vector<int> ball_qpos_, ball_dof_;        // ball joints (3 dofs each, quaternion qpos)
  int platform_body_ = -1;
  std::vector<int> connects_;
};

}  // namespace rapr::render
