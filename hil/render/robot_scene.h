// The robot's MuJoCo scene ready to render: the model and data loaded from the MJCF file, the robot
// description it was generated from, its kinematics, the placer and an offscreen renderer.
#pragma once

#include <memory>
#include <string>

#include "hil/render/offscreen.h"
#include "hil/render/placement.h"
#include "plugin/robot/workspace.h"

namespace rapr::render {

class RobotScene {
 public:
  /// Loads `scene_file` (MJCF) and the robot file (`robot_file`, or when empty the scene's custom
  /// text rapr_robot_file, relative to the scene's folder).
  /// @throws RenderError naming the file (missing, malformed, no OSMesa, ...).
  RobotScene(const std::string& scene_file, const std::string& robot_file, int width, int height,
             int samples = 4);
  ~RobotScene();
  RobotScene(const RobotScene&) = delete;
  RobotScene& operator=(const RobotScene&) = delete;

  mjModel* model() { return m_; }
  mjData* data() { return d_; }
  const robot::RobotDescription& description() const { return desc_; }
  const robot::RobotKinematics& kinematics() const { return *kin_; }
  const RobotPlacer& placer() const { return *placer_; }
  Renderer& renderer() { return *renderer_; }
  const std::string& scene_file() const { return scene_file_; }
  const std::string& robot_file() const { return robot_file_; }

  /// Back to qpos0 (the home assembly), mj_forward.
  void Reset();
  /// Reset, then IK-place at `pose`. @throws RenderError when the pose has no IK solution.
  void PlaceAt(const robot::Pose& pose);

 private:
  std::string scene_file_, robot_file_;
  mjModel* m_ = nullptr;
  mjData* d_ = nullptr;
  robot::RobotDescription desc_;
  std::unique_ptr<robot::RobotKinematics> kin_;
  std::unique_ptr<RobotPlacer> placer_;
  std::unique_ptr<Renderer> renderer_;
};

/// A free camera that frames the robot the way the scene's `overview` camera does.
CameraSpec OverviewFreeCamera();

}  // namespace rapr::render
