#include "hil/render/markers.h"

#include <Eigen/Geometry>
#include <cmath>

namespace rapr::render {
namespace {

mjvGeom Init(int type, const mjtNum size[3], const mjtNum pos[3], const mjtNum mat[9],
             const Rgba& rgba) {
  mjvGeom g;
  float c[4] = {rgba[0], rgba[1], rgba[2], rgba[3]};
  mjv_initGeom(&g, type, size, pos, mat, c);
  g.category = mjCAT_DECOR;
  g.objtype = mjOBJ_UNKNOWN;
  g.objid = -1;
  g.emission = 0.25f;
  g.specular = 0.3f;
  g.shininess = 0.3f;
  return g;
}

mjvGeom Connector(int type, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double width,
                  const Rgba& rgba) {
  const mjtNum zero[3] = {0, 0, 0};
  mjvGeom g = Init(type, zero, nullptr, nullptr, rgba);
  mjv_makeConnector(&g, type, width, a.x(), a.y(), a.z(), b.x(), b.y(), b.z());
  return g;
}

}  // namespace

mjvGeom SphereMarker(const Eigen::Vector3d& p, double r, const Rgba& rgba) {
  const mjtNum size[3] = {r, r, r}, pos[3] = {p.x(), p.y(), p.z()};
  return Init(mjGEOM_SPHERE, size, pos, nullptr, rgba);
}

mjvGeom BoxMarker(const Eigen::Vector3d& p, const Eigen::Vector3d& h, const Rgba& rgba) {
  const mjtNum size[3] = {h.x(), h.y(), h.z()}, pos[3] = {p.x(), p.y(), p.z()};
  return Init(mjGEOM_BOX, size, pos, nullptr, rgba);
}

mjvGeom ArrowMarker(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double w,
                    const Rgba& rgba) {
  return Connector(mjGEOM_ARROW, a, b, w, rgba);
}

mjvGeom SegmentMarker(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double w,
                      const Rgba& rgba) {
  return Connector(mjGEOM_CAPSULE, a, b, w, rgba);
}

mjvGeom LineMarker(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double w_mm,
                   const Rgba& rgba) {
  // A box along the segment: its z axis from a to b (mjv_makeConnector does not take boxes).
  Eigen::Vector3d d = b - a;
  const double len = d.norm();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  if (len > 1e-12) {
    Eigen::Vector3d z = d / len;
    Eigen::Vector3d x = std::abs(z.z()) < 0.9 ? Eigen::Vector3d::UnitZ().cross(z).normalized()
                                              : Eigen::Vector3d::UnitX().cross(z).normalized();
    R.col(0) = x;
    R.col(1) = z.cross(x);
    R.col(2) = z;
  }
  const double h = 0.0005 * w_mm;
  const Eigen::Vector3d c = 0.5 * (a + b);
  const mjtNum size[3] = {h, h, 0.5 * len}, pos[3] = {c.x(), c.y(), c.z()};
  mjtNum mat[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) mat[3 * i + j] = R(i, j);  // row-major
  return Init(mjGEOM_BOX, size, pos, mat, rgba);
}

mjvGeom VerticalCylinderMarker(double cx, double cy, double r, double z0, double z1,
                               const Rgba& rgba) {
  // MuJoCo draws a cylinder of radius size[0] and half-length size[1] (as a model geom's size).
  const mjtNum size[3] = {r, 0.5 * (z1 - z0), 0}, pos[3] = {cx, cy, 0.5 * (z0 + z1)};
  mjvGeom g = Init(mjGEOM_CYLINDER, size, pos, nullptr, rgba);
  g.emission = 0.1f;
  return g;
}

}  // namespace rapr::render
