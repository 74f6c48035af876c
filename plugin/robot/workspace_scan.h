// Workspace scans around a pose: the largest tilt per azimuth, the torsion range and the
// translation reach, each the largest value connected to the start pose along a straight path
// (1-degree or 1-mm marching steps refined by bisection to 0.01 degree / 0.01 mm).
#pragma once

#include <vector>

#include "plugin/robot/workspace.h"

namespace rapr::robot {

struct ScanOptions {
  double azimuth_step_deg = 15;
  double angle_step_deg = 1;
  double max_angle_deg = 180;
  double translation_step_m = 0.001;
  double max_translation_m = 0.6;
};

struct WorkspaceSummary {
  std::vector<double> azimuth_deg;
  std::vector<double> max_tilt_deg;            ///< per azimuth: tilt about (cos a, sin a, 0)
  std::vector<std::string> tilt_limit_reason;  ///< what stopped it
  double min_max_tilt_deg = 0;                 ///< the smallest of max_tilt_deg
  double torsion_min_deg = 0, torsion_max_deg = 0;
  std::string torsion_min_reason, torsion_max_reason;
  double z_min_m = 0, z_max_m = 0;         ///< vertical range (R = start)
  std::vector<double> horizontal_reach_m;  ///< per azimuth, from the start position
  double min_horizontal_reach_m = 0;
};

/// Scans around `start` (normally the home pose).
WorkspaceSummary ScanWorkspace(const WorkspaceAnalyzer& analyzer, const Pose& start,
                               const ScanOptions& options = {});

/// Rotation by `angle_rad` about the unit `axis`.
Matrix3d AxisAngle(const Vector3d& axis, double angle_rad);

}  // namespace rapr::robot
