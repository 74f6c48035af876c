// The workspace in pictures: Fig. 5's four poses, the workspace shell at a fixed orientation
// coloured by the criterion that limits it, and the tilt-per-azimuth boundary as a polar plot.
#pragma once

#include <string>
#include <vector>

#include "hil/render/plot.h"
#include "hil/render/robot_scene.h"
#include "plugin/robot/workspace_scan.h"

namespace rapr::render {

/// What limits the workspace at a boundary point (the first criterion the outside pose violates,
/// from WorkspaceReport::reason).
enum class LimitCategory {
  kIk,              ///< no inverse-kinematics solution
  kJointLimit,      ///< a joint outside limits_rad
  kClearance,       ///< link-link or link-platform distance
  kSphericalJoint,  ///< platform or rod spherical-joint angle
  kUJoint,          ///< U-joint lateral angle
  kSingularity,     ///< K_l singular, transmission sine, 1/cond(J_l J_p)
  kAssembly,        ///< the other assembly mode
  kOther,
};
constexpr int kNumLimitCategories = 8;

LimitCategory ClassifyReason(const std::string& reason);
const char* CategoryName(LimitCategory c);
std::array<float, 4> CategoryColour(LimitCategory c);

struct ShellPoint {
  Eigen::Vector3d p_W_m;  ///< last reachable position along the ray
  LimitCategory category;
  std::string reason;  ///< the WorkspaceReport reason just outside
};

struct ShellOptions {
  int azimuth_steps = 36;    ///< rays per ring
  int elevation_rings = 11;  ///< rings between -75 and +75 deg, plus the two poles
  double step_m = 0.005;     ///< marching step, refined by bisection to step / 64
  double max_m = 0.6;
};

/// Marches rays from `start` (its orientation kept) to the workspace boundary.
std::vector<ShellPoint> ScanShell(const robot::WorkspaceAnalyzer& analyzer,
                                  const robot::Pose& start, const ShellOptions& options = {});

/// Fig. 5's poses as the default scenario commands them: (name, caption, pose).
struct NamedPose {
  std::string name, caption;
  robot::Pose pose;
};
std::vector<NamedPose> Fig5Poses(const robot::Pose& home);

/// The polar plot of the largest tilt per azimuth (radius = tilt in degrees).
Image TiltPolarPlot(Plotter& plotter, const robot::WorkspaceSummary& summary);

/// One image written: file name (in the output folder) and a caption.
struct WrittenImage {
  std::string file, caption;
};

/// Writes the Fig. 5 pose images, the shell images (two views) and the polar plot into `dir`.
/// @throws RenderError (I/O, IK failure of a Fig. 5 pose).
std::vector<WrittenImage> WriteWorkspaceImages(RobotScene& rs, const std::string& dir,
                                               const robot::WorkspaceSummary& summary,
                                               const std::vector<ShellPoint>& shell);

}  // namespace rapr::render
