// Virtual-wall images from a run's log: the cylinder (transparent), the platform's path coloured
// inside / outside, the handle force as arrows scaled by magnitude, the deepest penetration marked,
// top and side views, and the force-vs-penetration plot.
#pragma once

#include <string>
#include <vector>

#include "hil/render/plot.h"
#include "hil/render/robot_scene.h"
#include "hil/render/workspace_images.h"
#include "hil/sim/log_reader.h"

namespace rapr::render {

struct WallGeometry {
  Eigen::Vector2d centre_xy_m = Eigen::Vector2d::Zero();
  double radius_m = 0.1;
};

/// The platform's path against the wall, from the log (p_true_*, ft_f*; rows in time order).
struct WallTrace {
  WallGeometry wall;
  std::vector<double> t_s;
  std::vector<Eigen::Vector3d> p_W_m, force_W_N;
  std::vector<double> penetration_m;  ///< radial distance beyond the cylinder (negative inside)
  size_t deepest = 0;                 ///< row of the largest penetration
  std::vector<size_t> rows;           ///< log row of each sample
};

/// @throws sim::LogReadError when a needed column is missing.
WallTrace WallTraceFromLog(const sim::LogTable& log, const WallGeometry& wall);

/// The markers of the wall images: cylinder, path, arrows every `arrow_every_s`, deepest point.
/// `lift_m` raises the path, arrows and marker above the platform (top views: nothing hides them).
std::vector<mjvGeom> WallMarkers(const WallTrace& trace, double arrow_every_s = 0.25,
                                 double arrow_m_per_N = 0.01, double lift_m = 0);

/// The two cameras of the wall images.
CameraSpec WallTopCamera(const WallGeometry& wall);
CameraSpec WallSideCamera(const WallGeometry& wall);

/// Places the robot at log row `row` (q_true_* by forward kinematics) in `rs`.
/// @return false when FK fails at that row.
bool PlaceFromLogRow(RobotScene& rs, const sim::LogTable& log, size_t row);

/// Writes wall_top.png, wall_side.png and wall_force_penetration.png into `dir`.
std::vector<WrittenImage> WriteWallImages(RobotScene& rs, Plotter& plotter,
                                          const sim::LogTable& log, const WallTrace& trace,
                                          const std::string& dir);

}  // namespace rapr::render
