#include "hil/render/placement.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "hil/render/image.h"
#include "plugin/scene/mjcf_io.h"

namespace rapr::render {

using robot::Pose;
using robot::Vector9d;

RobotPlacer::RobotPlacer(const mjModel* m, const robot::RobotKinematics& kin) : m_(m), kin_(kin) {
  auto names = robot::JointNames(kin.description());
  for (int k = 0; k < 9; ++k) {
    int j = mj_name2id(m, mjOBJ_JOINT, names[k].c_str());
    if (j < 0 || m->jnt_type[j] != mjJNT_HINGE)
      throw RenderError("the scene has no hinge '" + names[k] + "' of the robot file");
    hinge_qpos_[k] = m->jnt_qposadr[j];
  }
  int f = mj_name2id(m, mjOBJ_JOINT, "platform_free");
  const int b = mj_name2id(m, mjOBJ_JOINT, "platform_ball");
  if (f >= 0 && m->jnt_type[f] == mjJNT_FREE)
    free_qpos_ = m->jnt_qposadr[f];
  else if (b < 0 || m->jnt_type[b] != mjJNT_BALL)
    throw RenderError("the scene has no freejoint 'platform_free' nor ball joint 'platform_ball'");
  platform_body_ = mj_name2id(m, mjOBJ_BODY, "platform");
  if (platform_body_ < 0) throw RenderError("the scene has no body 'platform'");
  for (int j = 0; j < m->njnt; ++j) {
    if (m->jnt_type[j] == mjJNT_BALL) {
      ball_qpos_.push_back(m->jnt_qposadr[j]);
      ball_dof_.push_back(m->jnt_dofadr[j]);
      continue;
    }
    if (m->jnt_type[j] != mjJNT_HINGE) continue;
    if (std::find(hinge_qpos_.begin(), hinge_qpos_.end(), m->jnt_qposadr[j]) != hinge_qpos_.end())
      continue;
    passive_qpos_.push_back(m->jnt_qposadr[j]);
    passive_dof_.push_back(m->jnt_dofadr[j]);
  }
  for (int e = 0; e < m->neq; ++e)
    if (m->eq_type[e] == mjEQ_CONNECT) connects_.push_back(e);
}

void RobotPlacer::SetActuatedAndPlatform(mjData* d, const Pose& pose, const Vector9d& q) const {
  for (int k = 0; k < 9; ++k) d->qpos[hinge_qpos_[k]] = q[k];
  if (free_qpos_ < 0) return;  // ball mount: the closures place the platform
  Eigen::Vector4d qw = pose.quaternion_wxyz();
  for (int i = 0; i < 3; ++i) d->qpos[free_qpos_ + i] = pose.p_WP_W[i];
  for (int i = 0; i < 4; ++i) d->qpos[free_qpos_ + 3 + i] = qw[i];
}

double RobotPlacer::Solve(mjData* d, int iterations) const {
  const int nr = 3 * static_cast<int>(connects_.size());
  // Unknowns: the passive hinges, then each ball joint's three dofs.
  std::vector<int> cols = passive_dof_;
  for (int dof : ball_dof_)
    for (int k = 0; k < 3; ++k) cols.push_back(dof + k);
  const int nh = static_cast<int>(passive_dof_.size());
  const int nx = static_cast<int>(cols.size());
  Eigen::VectorXd r(nr);
  Eigen::MatrixXd J(nr, nx);
  std::vector<mjtNum> jac1(3 * m_->nv), jac2(3 * m_->nv);
  double worst = 0;
  for (int it = 0; it <= iterations; ++it) {
    mj_kinematics(m_, d);
    mj_comPos(m_, d);
    worst = 0;
    for (size_t c = 0; c < connects_.size(); ++c) {
      const int e = connects_[c];
      const mjtNum* data = m_->eq_data + mjNEQDATA * e;
      const int b[2] = {m_->eq_obj1id[e], m_->eq_obj2id[e]};
      mjtNum p[2][3];
      for (int k = 0; k < 2; ++k) {
        mju_rotVecMat(p[k], data + 3 * k, d->xmat + 9 * b[k]);
        mju_addTo3(p[k], d->xpos + 3 * b[k]);
      }
      mj_jac(m_, d, jac1.data(), nullptr, p[0], b[0]);
      mj_jac(m_, d, jac2.data(), nullptr, p[1], b[1]);
      for (int i = 0; i < 3; ++i) {
        r[3 * c + i] = p[0][i] - p[1][i];
        for (int x = 0; x < nx; ++x)
          J(3 * c + i, x) = jac1[i * m_->nv + cols[x]] - jac2[i * m_->nv + cols[x]];
      }
      worst = std::max(worst, Eigen::Vector3d(r.segment<3>(3 * c)).norm());
    }
    if (worst < 1e-10 || it == iterations) break;
    Eigen::MatrixXd A = J.transpose() * J;
    A.diagonal().array() += 1e-9;
    Eigen::VectorXd dx = -A.ldlt().solve(J.transpose() * r);
    for (int x = 0; x < nh; ++x) d->qpos[passive_qpos_[x]] += dx[x];
    for (size_t k = 0; k < ball_qpos_.size(); ++k) {
      // mj_jac's columns of a ball joint are its angular velocity in the child frame.
      mjtNum w[3] = {dx[nh + 3 * k], dx[nh + 3 * k + 1], dx[nh + 3 * k + 2]};
      mju_quatIntegrate(d->qpos + ball_qpos_[k], w, 1.0);
    }
  }
  return worst;
}

double RobotPlacer::Place(mjData* d, const Pose& pose, const Vector9d& q) const {
  // Continuation from the configuration in d: at most ~3 degrees or 5 mm per step.
  Vector9d q0;
  for (int k = 0; k < 9; ++k) q0[k] = d->qpos[hinge_qpos_[k]];
  Pose p0;
  Eigen::Quaterniond a;
  if (free_qpos_ >= 0) {
    p0.p_WP_W = Eigen::Vector3d(d->qpos + free_qpos_);
    a = Eigen::Quaterniond(d->qpos[free_qpos_ + 3], d->qpos[free_qpos_ + 4],
                           d->qpos[free_qpos_ + 5], d->qpos[free_qpos_ + 6]);
  } else {
    mj_kinematics(m_, d);  // the platform's pose follows from the configuration in d
    p0.p_WP_W = Eigen::Vector3d(d->xpos + 3 * platform_body_);
    const mjtNum* xq = d->xquat + 4 * platform_body_;
    a = Eigen::Quaterniond(xq[0], xq[1], xq[2], xq[3]);
  }
  a.normalize();
  Eigen::Quaterniond b(pose.R_WB);
  double span = std::max({(q - q0).cwiseAbs().maxCoeff() / (3 * M_PI / 180),
                          a.angularDistance(b) / (3 * M_PI / 180),
                          (pose.p_WP_W - p0.p_WP_W).norm() / 0.005, 1.0});
  const int steps = std::min(400, static_cast<int>(std::ceil(span)));
  for (int s = 1; s <= steps; ++s) {
    const double t = double(s) / steps;
    Pose ps;
    ps.p_WP_W = p0.p_WP_W + t * (pose.p_WP_W - p0.p_WP_W);
    ps.R_WB = a.slerp(t, b).toRotationMatrix();
    SetActuatedAndPlatform(d, ps, q0 + t * (q - q0));
    Solve(d, s == steps ? 30 : 4);
  }
  mj_forward(m_, d);
  return scene::MaxConnectViolation_m(m_, d);
}

bool RobotPlacer::PlaceByIk(mjData* d, const Pose& pose, double* violation_m) const {
  Vector9d q;
  if (kin_.InverseKinematics(pose, &q) != robot::IkStatus::kOk) return false;
  double v = Place(d, pose, q);
  if (violation_m) *violation_m = v;
  return true;
}

bool RobotPlacer::PlaceByFk(mjData* d, const Vector9d& q, double* violation_m) const {
  Pose pose;
  if (!kin_.ForwardKinematics(q, &pose)) return false;
  double v = Place(d, pose, q);
  if (violation_m) *violation_m = v;
  return true;
}

void RobotPlacer::SetQpos(mjData* d, const std::vector<double>& qpos) const {
  const int n = std::min<int>(m_->nq, static_cast<int>(qpos.size()));
  for (int i = 0; i < n; ++i) d->qpos[i] = qpos[i];
  mj_forward(m_, d);
}

}  // namespace rapr::render
