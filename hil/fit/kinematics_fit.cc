#include "hil/fit/kinematics_fit.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>

namespace rapr::fit {

namespace {

template <typename T>
using V3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using M3 = Eigen::Matrix<T, 3, 3>;

// The constant part of the FK (geometry other than the fitted lengths).
struct FkConstants {
  std::array<std::array<robot::Vector3d, 3>, 3> pivot, c0, axc0;
  std::array<std::array<double, 2>, 3> e;
  std::array<int, 3> mode;
  robot::Matrix3d frame_u_T;
  robot::Vector3d u_bar;
};

template <typename T>
M3<T> TriangleFrameT(const V3<T>& a, const V3<T>& b, const V3<T>& c, const V3<T>& centre) {
  V3<T> z = (b - a).cross(c - a);
  z /= sqrt(z.squaredNorm());
  V3<T> x = a - centre;
  x = x - z * z.dot(x);
  x /= sqrt(x.squaredNorm());
  M3<T> F;
  F.col(0) = x;
  F.col(1) = z.cross(x);
  F.col(2) = z;
  return F;
}

FkConstants Constants(const robot::RobotDescription& d) {
  FkConstants k;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const robot::CrankJoint& cj = d.legs[i].joints[j];
      k.pivot[i][j] = cj.pivot_W_m;
      k.c0[i][j] = cj.crank_at_zero_W_m;
      k.axc0[i][j] = cj.axis_W.cross(cj.crank_at_zero_W_m);
    }
    k.e[i] = d.legs[i].rod_attachment_m;
    k.mode[i] = d.legs[i].fk_assembly_mode_sign;
  }
  const auto& u = d.platform.u_B_m;
  k.u_bar = (u[0] + u[1] + u[2]) / 3.0;
  k.frame_u_T = TriangleFrameT<double>(u[0], u[1], u[2], k.u_bar).transpose();
  return k;
}

// FK (kinematics.cc's LegForwardFromTips and PoseFromCentres) in T: offsets off[9], lengths
// len[9] (per leg l_d, rho_2, rho_3).
template <typename T>
bool Fk(const FkConstants& k, const robot::Vector9d& q_enc, const T* off, const T* len, V3<T>* p,
        M3<T>* R) {
  std::array<V3<T>, 3> s;
  for (int i = 0; i < 3; ++i) {
    V3<T> tip[3];
    for (int j = 0; j < 3; ++j) {
      const T q = T(q_enc[3 * i + j]) + off[3 * i + j];
      tip[j] =
          k.pivot[i][j].cast<T>() + cos(q) * k.c0[i][j].cast<T>() + sin(q) * k.axc0[i][j].cast<T>();
    }
    const V3<T>& B = tip[0];
    V3<T> b[2];
    T h[2];
    for (int j = 0; j < 2; ++j) {
      b[j] = B - tip[j + 1];
      const double e = k.e[i][j];
      const T rho = len[3 * i + 1 + j];
      h[j] = (rho * rho - b[j].squaredNorm() - T(e * e)) / T(2 * e);
    }
    const V3<T> n = b[0].cross(b[1]);
    const T n2 = n.squaredNorm();
    if (!(n2 > T(1e-18))) return false;
    const T g00 = b[0].dot(b[0]), g01 = b[0].dot(b[1]), g11 = b[1].dot(b[1]);
    const T det = g00 * g11 - g01 * g01;
    const T a0 = (g11 * h[0] - g01 * h[1]) / det, a1 = (g00 * h[1] - g01 * h[0]) / det;
    const V3<T> x0 = a0 * b[0] + a1 * b[1];
    const T rem = T(1.0) - x0.squaredNorm();
    if (!(rem > T(0))) return false;
    const T t = T(double(k.mode[i])) * sqrt(rem / n2);
    s[i] = B + len[3 * i] * (x0 + t * n);
  }
  const V3<T> s_bar = (s[0] + s[1] + s[2]) / T(3.0);
  *R = TriangleFrameT<T>(s[0], s[1], s[2], s_bar) * k.frame_u_T.cast<T>();
  *p = s_bar - *R * k.u_bar.cast<T>();
  return true;
}

struct PoseResidual {
  const FkConstants* k;
  robot::Vector9d q;
  robot::Vector3d p_meas;
  robot::Matrix3d R_meas;
  double sp, sr;
  template <typename T>
  bool operator()(const T* off, const T* len, T* r) const {
    V3<T> p;
    M3<T> R;
    if (!Fk(*k, q, off, len, &p, &R)) return false;
    for (int c = 0; c < 3; ++c) r[c] = (p[c] - T(p_meas[c])) / T(sp);
    const M3<T> E = R_meas.transpose().cast<T>() * R;  // column-major
    T aa[3];
    ceres::RotationMatrixToAngleAxis(ceres::ColumnMajorAdapter3x3(E.data()), aa);
    for (int c = 0; c < 3; ++c) r[3 + c] = aa[c] / T(sr);
    return true;
  }
};

}  // namespace

robot::Pose NoisyMeasurement(const robot::Pose& truth, const TrackerNoise& n, uint64_t index) {
  std::mt19937_64 rng(n.seed * 0x9E3779B97F4A7C15ull + index);
  std::normal_distribution<double> g(0.0, 1.0);
  robot::Pose m;
  m.p_WP_W = truth.p_WP_W + n.sigma_position_m * robot::Vector3d(g(rng), g(rng), g(rng));
  const robot::Vector3d w = n.sigma_angle_rad * robot::Vector3d(g(rng), g(rng), g(rng));
  m.R_WB = Eigen::AngleAxisd(
               w.norm(), w.norm() > 0 ? robot::Vector3d(w.normalized()) : robot::Vector3d::UnitZ())
               .toRotationMatrix() *
           truth.R_WB;
  return m;
}

Eigen::VectorXd KinematicParametersOf(const robot::RobotDescription& d) {
  Eigen::VectorXd x(kNumKinematicParameters);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) x[3 * i + j] = d.legs[i].joints[j].encoder_zero_offset_rad;
    x[9 + 3 * i] = d.legs[i].distal_link_length_m;
    x[10 + 3 * i] = d.legs[i].rod_length_m[0];
    x[11 + 3 * i] = d.legs[i].rod_length_m[1];
  }
  return x;
}

robot::RobotDescription WithKinematicParameters(const robot::RobotDescription& d,
                                                const Eigen::VectorXd& x) {
  robot::RobotDescription o = d;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) o.legs[i].joints[j].encoder_zero_offset_rad = x[3 * i + j];
    o.legs[i].distal_link_length_m = x[9 + 3 * i];
    o.legs[i].rod_length_m[0] = x[10 + 3 * i];
    o.legs[i].rod_length_m[1] = x[11 + 3 * i];
  }
  return o;
}

std::vector<std::string> KinematicParameterNames(const robot::RobotDescription& d) {
  std::vector<std::string> n;
  const auto joints = robot::JointNames(d);
  for (const auto& j : joints) n.push_back(j + ".encoder_zero_offset_rad");
  for (int i = 0; i < 3; ++i) {
    n.push_back(d.legs[i].name + ".distal_link_length_m");
    n.push_back(d.legs[i].name + ".rod_length_m[0]");
    n.push_back(d.legs[i].name + ".rod_length_m[1]");
  }
  return n;
}

bool ForwardKinematicsWith(const robot::RobotDescription& d, const Eigen::VectorXd& x,
                           const robot::Vector9d& q, robot::Pose* pose) {
  const FkConstants k = Constants(d);
  return Fk<double>(k, q, x.data(), x.data() + 9, &pose->p_WP_W, &pose->R_WB);
}

PoseErrors PoseErrorsOf(const robot::RobotDescription& d, const std::vector<PoseSample>& s) {
  const FkConstants k = Constants(d);
  const Eigen::VectorXd x = KinematicParametersOf(d);
  PoseErrors e;
  double sp = 0, sa = 0;
  for (const PoseSample& ps : s) {
    robot::Pose p;
    if (!Fk<double>(k, ps.q_encoder_rad, x.data(), x.data() + 9, &p.p_WP_W, &p.R_WB)) continue;
    const double dp = (p.p_WP_W - ps.measured.p_WP_W).norm();
    const double da =
        Eigen::AngleAxisd(robot::Matrix3d(ps.measured.R_WB.transpose() * p.R_WB)).angle();
    sp += dp * dp;
    sa += da * da;
    e.position_max_m = std::max(e.position_max_m, dp);
    e.angle_max_rad = std::max(e.angle_max_rad, std::abs(da));
    ++e.samples;
  }
  if (e.samples) {
    e.position_rms_m = std::sqrt(sp / e.samples);
    e.angle_rms_rad = std::sqrt(sa / e.samples);
  }
  return e;
}

KinematicsFit FitKinematics(const robot::RobotDescription& nominal,
                            const std::vector<PoseSample>& samples, const KinematicsFitOptions& o) {
  if (samples.size() < 4)
    throw std::invalid_argument("kinematic calibration: " + std::to_string(samples.size()) +
                                " poses (at least 4 needed)");
  const FkConstants k = Constants(nominal);
  KinematicsFit f;
  f.names = KinematicParameterNames(nominal);
  f.nominal = KinematicParametersOf(nominal);
  Eigen::VectorXd x = f.nominal;
  const int P = kNumKinematicParameters;
  ceres::Problem problem;
  std::vector<ceres::ResidualBlockId> blocks;
  for (size_t n = 0; n < samples.size(); ++n) {
    auto* cost = new ceres::AutoDiffCostFunction<PoseResidual, 6, 9, 9>(new PoseResidual{
        &k, samples[n].q_encoder_rad, samples[n].measured.p_WP_W, samples[n].measured.R_WB,
        o.noise.sigma_position_m, o.noise.sigma_angle_rad});
    robot::Pose chk;
    if (!Fk<double>(k, samples[n].q_encoder_rad, x.data(), x.data() + 9, &chk.p_WP_W, &chk.R_WB))
      throw std::invalid_argument("kinematic calibration: pose " + std::to_string(n) +
                                  ": the FK has no solution at the nominal parameters");
    blocks.push_back(problem.AddResidualBlock(cost, nullptr, x.data(), x.data() + 9));
  }
  // Identifiability from the whitened Jacobian at the nominal.
  {
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks = {x.data(), x.data() + 9};
    ceres::CRSMatrix crs;
    problem.Evaluate(eo, nullptr, nullptr, nullptr, &crs);
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
    for (int r = 0; r < crs.num_rows; ++r)
      for (int c = crs.rows[r]; c < crs.rows[r + 1]; ++c) J(r, crs.cols[c]) = crs.values[c];
    std::vector<int> priority(P);
    for (int c = 0; c < P; ++c) priority[c] = c;  // offsets first
    if (!o.fit_lengths) J.rightCols(9).setZero();
    f.identifiability = IdentifiableSubset(J, priority, o.identifiability_tolerance);
  }
  f.held.assign(P, true);
  for (int c : f.identifiability.kept) f.held[c] = false;
  std::vector<int> held_off, held_len;
  for (int c = 0; c < 9; ++c)
    if (f.held[c]) held_off.push_back(c);
  for (int c = 9; c < P; ++c)
    if (f.held[c]) held_len.push_back(c - 9);
  if (held_off.size() == 9)
    throw std::invalid_argument("kinematic calibration: no encoder offset is identifiable");
  if (!held_off.empty()) problem.SetManifold(x.data(), new ceres::SubsetManifold(9, held_off));
  if (held_len.size() == 9)
    problem.SetParameterBlockConstant(x.data() + 9);
  else if (!held_len.empty())
    problem.SetManifold(x.data() + 9, new ceres::SubsetManifold(9, held_len));
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = o.max_iterations;
  so.function_tolerance = 1e-14;
  so.parameter_tolerance = 1e-14;
  so.gradient_tolerance = 1e-16;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary sum;
  ceres::Solve(so, &problem, &sum);
  f.termination = TerminationName(sum.termination_type);
  f.message = sum.message;
  f.usable = sum.IsSolutionUsable();
  f.iterations = static_cast<int>(sum.iterations.size());
  f.samples = static_cast<int>(samples.size());
  f.fitted = x;
  const int free = static_cast<int>(f.identifiability.kept.size());
  const int rows = 6 * static_cast<int>(samples.size());
  f.reduced_chi2 = 2 * sum.final_cost / std::max(1, rows - free);
  // Covariance of the free parameters (whitened residuals: no rescaling).
  f.sigma = Eigen::VectorXd::Zero(P);
  f.correlation = Eigen::MatrixXd::Zero(P, P);
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;
  co.min_reciprocal_condition_number = 1e-14;
  ceres::Covariance cov(co);
  std::vector<const double*> pb = {x.data()};
  if (held_len.size() < 9) pb.push_back(x.data() + 9);
  if (cov.Compute(pb, &problem)) {
    Eigen::MatrixXd C = Eigen::MatrixXd::Zero(P, P);
    Eigen::Matrix<double, 9, 9, Eigen::RowMajor> blk;
    for (size_t a = 0; a < pb.size(); ++a)
      for (size_t b = 0; b < pb.size(); ++b) {
        cov.GetCovarianceBlock(pb[a], pb[b], blk.data());
        C.block<9, 9>(9 * a, 9 * b) = blk;
      }
    for (int c = 0; c < P; ++c)
      if (!f.held[c]) f.sigma[c] = std::sqrt(std::max(0.0, C(c, c)));
    for (int a = 0; a < P; ++a)
      for (int b = 0; b < P; ++b)
        if (f.sigma[a] > 0 && f.sigma[b] > 0)
          f.correlation(a, b) = C(a, b) / (f.sigma[a] * f.sigma[b]);
  } else {
    f.sigma.setConstant(std::nan(""));
  }
  return f;
}

}  // namespace rapr::fit
