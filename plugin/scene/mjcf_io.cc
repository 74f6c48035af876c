#include "plugin/scene/mjcf_io.h"

#include <cmath>
#include <cstring>
#include <memory>

namespace rapr::scene {

mjModel* LoadMjcfString(const std::string& xml, const std::string& name, std::string* error) {
  auto vfs = std::make_unique<mjVFS>();  // ~2 MB: not on the stack
  mj_defaultVFS(vfs.get());
  const char* fname = "rapr_scene_in_memory.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), fname, static_cast<int>(xml.size())) != 0) {
    if (error) *error = name + ": cannot create the in-memory file";
    return nullptr;
  }
  int idx = mj_findFileVFS(vfs.get(), fname);
  std::memcpy(vfs->filedata[idx], xml.data(), xml.size());
  char err[1024] = "";
  mjModel* m = mj_loadXML(fname, vfs.get(), err, sizeof err);
  mj_deleteVFS(vfs.get());
  if (!m && error) *error = name + ": " + (err[0] ? err : "MuJoCo could not load the model");
  return m;
}

mjModel* LoadMjcfFile(const std::string& path, std::string* error) {
  char err[1024] = "";
  mjModel* m = mj_loadXML(path.c_str(), nullptr, err, sizeof err);
  if (!m && error) *error = path + ": " + (err[0] ? err : "MuJoCo could not load the model");
  return m;
}

double MaxConnectViolation_m(const mjModel* m, const mjData* d, int* which) noexcept {
  double worst = 0;
  if (which) *which = -1;
  for (int e = 0; e < m->neq; ++e) {
    if (m->eq_type[e] != mjEQ_CONNECT || !m->eq_active[e]) continue;
    const mjtNum* data = m->eq_data + mjNEQDATA * e;
    mjtNum p[2][3];
    const int body[2] = {m->eq_obj1id[e], m->eq_obj2id[e]};
    for (int k = 0; k < 2; ++k) {
      mju_rotVecMat(p[k], data + 3 * k, d->xmat + 9 * body[k]);
      mju_addTo3(p[k], d->xpos + 3 * body[k]);
    }
    mjtNum diff[3];
    mju_sub3(diff, p[0], p[1]);
    const double dist = mju_norm3(diff);
    if (!(dist <= worst)) {  // NaN counts as worst
      worst = dist;
      if (which) *which = e;
      if (std::isnan(dist)) return dist;
    }
  }
  return worst;
}

}  // namespace rapr::scene
