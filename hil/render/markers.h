// Decoration geoms (mjvGeom) appended to a rendered scene: spheres, arrows, line segments and
// transparent cylinders, in the base frame.
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <array>

namespace rapr::render {

using Rgba = std::array<float, 4>;

/// A sphere of `radius_m` at `p_W_m`.
mjvGeom SphereMarker(const Eigen::Vector3d& p_W_m, double radius_m, const Rgba& rgba);
/// A box of half-sizes `half_m` at `p_W_m`, world-aligned (voxels).
mjvGeom BoxMarker(const Eigen::Vector3d& p_W_m, const Eigen::Vector3d& half_m, const Rgba& rgba);
/// An arrow from `from` to `to` (shaft width `width_m`).
mjvGeom ArrowMarker(const Eigen::Vector3d& from_W_m, const Eigen::Vector3d& to_W_m, double width_m,
                    const Rgba& rgba);
/// A capsule segment from `a` to `b` of radius `width_m` (path traces).
mjvGeom SegmentMarker(const Eigen::Vector3d& a_W_m, const Eigen::Vector3d& b_W_m, double width_m,
                      const Rgba& rgba);
/// A thin box from `a` to `b`, `width_mm` thick (cheap to draw: for long traces; MuJoCo 2.2's
/// mjGEOM_LINE did not show in the offscreen renders).
mjvGeom LineMarker(const Eigen::Vector3d& a_W_m, const Eigen::Vector3d& b_W_m, double width_mm,
                   const Rgba& rgba);
/// A vertical cylinder (axis z) of `radius_m` from z0 to z1 about (cx, cy).
mjvGeom VerticalCylinderMarker(double cx_m, double cy_m, double radius_m, double z0_m, double z1_m,
                               const Rgba& rgba);

}  // namespace rapr::render
