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

namespace {

// MuJoCo 2.2's mju_mulInertVec and mju_crossForce (engine_util_spatial.c; not exported), the same
// expressions in the same order.
void MulInertVec(mjtNum res[6], const mjtNum i[10], const mjtNum v[6]) noexcept {
  res[0] = i[0] * v[0] + i[3] * v[1] + i[4] * v[2] - i[8] * v[4] + i[7] * v[5];
  res[1] = i[3] * v[0] + i[1] * v[1] + i[5] * v[2] + i[8] * v[3] - i[6] * v[5];
  res[2] = i[4] * v[0] + i[5] * v[1] + i[2] * v[2] - i[7] * v[3] + i[6] * v[4];
  res[3] = i[8] * v[1] - i[7] * v[2] + i[9] * v[3];
  res[4] = i[6] * v[2] - i[8] * v[0] + i[9] * v[4];
  res[5] = i[7] * v[0] - i[6] * v[1] + i[9] * v[5];
}

void CrossForce(mjtNum res[6], const mjtNum vel[6], const mjtNum f[6]) noexcept {
  res[0] = -vel[2] * f[1] + vel[1] * f[2];
  res[1] = vel[2] * f[0] - vel[0] * f[2];
  res[2] = -vel[1] * f[0] + vel[0] * f[1];
  res[3] = -vel[2] * f[4] + vel[1] * f[5];
  res[4] = vel[2] * f[3] - vel[0] * f[5];
  res[5] = -vel[1] * f[3] + vel[0] * f[4];
  res[0] += -vel[5] * f[4] + vel[4] * f[5];
  res[1] += vel[5] * f[3] - vel[3] * f[5];
  res[2] += -vel[4] * f[3] + vel[3] * f[4];
}

// mju_mulDofVec (not exported): res = dof^T vec over n dofs.
void MulDofVec(mjtNum res[6], const mjtNum* dof, const mjtNum* vec, int n) noexcept {
  if (n == 1)
    mju_scl(res, dof, vec[0], 6);
  else if (n <= 0)
    mju_zero(res, 6);
  else
    mju_mulMatTVec(res, dof, vec, n, 6);
}

}  // namespace

bool ChainAcceleration(const mjModel* m, mjData* d, int body, const mjtNum* qvel_step) noexcept {
  if (body < 0 || body >= m->nbody) return false;
  const mjtNum* qvel = qvel_step ? qvel_step : d->qvel;
  // The path world -> body, parents first (a parent's index is below its child's).
  int path[64];
  int n = 0;
  for (int b = body; b > 0 && n < 64; b = m->body_parentid[b]) path[n++] = b;
  if (n == 64) return false;
  mju_zero(d->cacc, 6);
  if (!(m->opt.disableflags & mjDSBL_GRAVITY)) mju_scl3(d->cacc + 3, m->opt.gravity, -1);
  mjtNum tmp[6];
  for (int k = n - 1; k >= 0; --k) {
    const int i = path[k], bda = m->body_dofadr[i];
    // cacc = cacc_parent + cdofdot * qvel + cdof * qacc
    MulDofVec(tmp, d->cdof_dot + 6 * bda, qvel + bda, m->body_dofnum[i]);
    mju_add(d->cacc + 6 * i, d->cacc + 6 * m->body_parentid[i], tmp, 6);
    MulDofVec(tmp, d->cdof + 6 * bda, d->qacc + bda, m->body_dofnum[i]);
    mju_addTo(d->cacc + 6 * i, tmp, 6);
  }
  return true;
}

bool LeafSiteForceTorque(const mjModel* m, mjData* d, int site, mjtNum force[3],
                         mjtNum torque[3]) noexcept {
  mju_zero3(force);
  mju_zero3(torque);
  if (site < 0 || site >= m->nsite) return false;
  const int b = m->site_bodyid[site];
  if (b <= 0) return false;
  for (int c = b + 1; c < m->nbody; ++c)
    if (m->body_parentid[c] == b) return false;
  const mjtNum* com = d->subtree_com + 3 * m->body_rootid[b];
  mjtNum* ext = d->cfrc_ext + 6 * b;
  mjtNum tmp[6], tmp1[6];
  // cfrc_ext: perturbation, contacts, connect / weld forces, in mj_rnePostConstraint's order.
  mju_zero(ext, 6);
  if (!mju_isZero(d->xfrc_applied + 6 * b, 6)) {
    mju_copy3(tmp1, d->xfrc_applied + 6 * b + 3);
    mju_copy3(tmp1 + 3, d->xfrc_applied + 6 * b);
    mju_transformSpatial(tmp, tmp1, 1, com, d->xipos + 3 * b, 0);
    mju_addTo(ext, tmp, 6);
  }
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact* con = d->contact + i;
    const bool is1 = m->geom_bodyid[con->geom1] == b, is2 = m->geom_bodyid[con->geom2] == b;
    if (con->efc_address < 0 || !(is1 || is2)) continue;
    mj_contactForce(m, d, i, tmp);
    mju_rotVecMatT(tmp1, tmp + 3, con->frame);
    mju_rotVecMatT(tmp1 + 3, tmp, con->frame);
    mju_transformSpatial(tmp, tmp1, 1, com, con->pos, 0);
    if (is1) mju_subFrom(ext, tmp, 6);
    if (is2) mju_addTo(ext, tmp, 6);
  }
  for (int i = 0; i < d->ne;) {
    const int id = d->efc_id[i];
    const int type = m->eq_type[id];
    const int rows = type == mjEQ_CONNECT ? 3 : type == mjEQ_WELD ? 6 : 1;
    if (type == mjEQ_CONNECT || type == mjEQ_WELD) {
      const mjtNum* eq_data = m->eq_data + mjNEQDATA * id;
      if (type == mjEQ_CONNECT) {
        mju_zero3(tmp1);
        mju_copy3(tmp1 + 3, d->efc_force + i);
      } else {
        mju_copy3(tmp1, d->efc_force + i + 3);
        mju_copy3(tmp1 + 3, d->efc_force + i);
      }
      mjtNum pos[3];
      if (m->eq_obj1id[id] == b) {
        mju_rotVecMat(pos, eq_data, d->xmat + 9 * b);
        mju_addTo3(pos, d->xpos + 3 * b);
        mju_transformSpatial(tmp, tmp1, 1, com, pos, 0);
        mju_addTo(ext, tmp, 6);
      }
      if (m->eq_obj2id[id] == b) {
        if (type == mjEQ_CONNECT) {
          mju_rotVecMat(pos, eq_data + 3, d->xmat + 9 * b);
          mju_addTo3(pos, d->xpos + 3 * b);
        } else {
          mju_copy3(pos, d->xpos + 3 * b);
        }
        mju_transformSpatial(tmp, tmp1, 1, com, pos, 0);
        mju_subFrom(ext, tmp, 6);
      }
    }
    i += rows;
  }
  // cfrc_int = cinert * cacc + cvel x (cinert * cvel) - cfrc_ext (a leaf: no children to add).
  mjtNum body_frc[6];
  MulInertVec(body_frc, d->cinert + 10 * b, d->cacc + 6 * b);
  MulInertVec(tmp, d->cinert + 10 * b, d->cvel + 6 * b);
  CrossForce(tmp1, d->cvel + 6 * b, tmp);
  mju_addTo(body_frc, tmp1, 6);
  mju_sub(d->cfrc_int + 6 * b, body_frc, ext, 6);
  // The sensors' reading: the interaction force at the site, in the site frame.
  mju_transformSpatial(tmp, d->cfrc_int + 6 * b, 1, d->site_xpos + 3 * site, com,
                       d->site_xmat + 9 * site);
  mju_copy3(force, tmp + 3);
  mju_copy3(torque, tmp);
  return true;
}

}  // namespace rapr::scene
