#include "hil/render/markers.h"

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

mjvGeom VerticalCylinderMarker(double cx, double cy, double r, double z0, double z1,
                               const Rgba& rgba) {
  // MuJoCo draws a cylinder of radius size[0] and half-length size[1] (as a model geom's size).
  const mjtNum size[3] = {r, 0.5 * (z1 - z0), 0}, pos[3] = {cx, cy, 0.5 * (z0 + z1)};
  mjvGeom g = Init(mjGEOM_CYLINDER, size, pos, nullptr, rgba);
  g.emission = 0.1f;
  return g;
}

}  // namespace rapr::render
